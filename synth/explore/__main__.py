"""``python -m synth.explore``: see :mod:`synth.explore.cli`."""

import sys

from .cli import main

__all__ = []

if __name__ == "__main__":
    sys.exit(main())
