"""``python -m golden``: the golden model's command line (see :mod:`golden.cli`)."""

import sys

from .cli import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
