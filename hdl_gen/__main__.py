"""``python -m hdl_gen``: see :mod:`hdl_gen.cli`."""

import sys

from .cli import main

__all__ = []

if __name__ == "__main__":
    sys.exit(main())
