"""``python -m suspopt.cli``: the ``suspopt`` command."""

import sys

from .main import main

sys.exit(main())
