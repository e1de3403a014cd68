"""The ``suspopt`` command line: :mod:`.main` parses and dispatches, :mod:`.commands` holds
one module per subcommand."""

from .main import COMMANDS, HALF_CAR_COMMANDS, main

__all__ = ["main", "COMMANDS", "HALF_CAR_COMMANDS"]
