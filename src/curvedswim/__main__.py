"""The ``python -m curvedswim`` entry point: the command line of :mod:`curvedswim.cli`."""

import sys

from .cli import main

sys.exit(main())
