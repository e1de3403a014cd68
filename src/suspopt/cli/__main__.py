"""``python -m suspopt.cli``: the ``suspopt`` command."""

import sys

from .app import main

sys.exit(main())
