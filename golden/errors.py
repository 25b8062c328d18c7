"""The user error of the ``python -m golden`` command line (:mod:`golden.cli`)."""

from __future__ import annotations

__all__ = ["CLIError"]


class CLIError(Exception):
    """A user error: printed without a traceback, exit status 2."""
