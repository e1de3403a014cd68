"""The ``suspopt`` command line: :mod:`.app` parses and dispatches, :mod:`.commands` holds
one module per subcommand."""

from .app import COMMANDS, HALF_CAR_COMMANDS, main

__all__ = ["main", "COMMANDS", "HALF_CAR_COMMANDS"]
