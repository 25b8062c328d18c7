"""Progress lines on stderr for the long phases of a generation (planning, Verilog conversion,
writing the testbench), for the command line.

A phase that is still running after :data:`AFTER` seconds prints ``PROG: WHAT ...``; when it
ends after that long it prints ``PROG: WHAT: S s``. Shorter phases print nothing, so small
designs keep a quiet stderr. Nothing is printed unless :func:`enable` was called (the
``generate`` and ``lint`` commands do); :func:`phase` is a no-op otherwise. The environment
variable ``HDL_GEN_PROGRESS_AFTER`` (seconds, e.g. ``0``: every phase) overrides the threshold
of the commands; a value that is not a number >= 0 is ignored.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading
import time

__all__ = ["AFTER", "enable", "disable", "phase"]

#: Seconds after which a running phase announces itself.
AFTER = 3.0

_state = {"prog": None, "stream": None, "after": AFTER}


def _env_after():
    try:
        v = float(os.environ.get("HDL_GEN_PROGRESS_AFTER", ""))
    except ValueError:
        return None
    return v if math.isfinite(v) and v >= 0 else None


def enable(prog: str, *, stream=None, after: float | None = None) -> None:
    """Print progress lines prefixed ``prog: `` (on ``stream``, default ``sys.stderr``).

    Parameters
    ----------
    prog : str
        The prefix (the command's name).
    stream : file, optional
        Where to print (default: ``sys.stderr`` at the time of printing).
    after : float, optional
        Seconds after which a running phase announces itself (default:
        ``HDL_GEN_PROGRESS_AFTER`` if set, else :data:`AFTER`).
    """
    if after is None:
        after = _env_after()
    _state.update(prog=prog, stream=stream, after=AFTER if after is None else float(after))


def disable() -> None:
    """Print no progress lines (the default)."""
    _state.update(prog=None, stream=None, after=AFTER)


def _print(text: str) -> None:
    print(f"{_state['prog']}: {text}", file=_state["stream"] or sys.stderr, flush=True)


@contextlib.contextmanager
def phase(what: str):
    """Time the block as the phase ``what`` (one line when it starts to take long, one with
    its elapsed time when it ends).

    Parameters
    ----------
    what : str
        The phase, as the lines name it (e.g. ``"Verilog conversion (6,561 rules)"``).
    """
    if _state["prog"] is None:
        yield
        return
    after = _state["after"]
    lock = threading.Lock()
    shown = [False]
    done = [False]

    def announce():
        with lock:
            if not done[0]:
                shown[0] = True
                _print(f"{what} ...")

    timer = threading.Timer(after, announce)
    timer.daemon = True
    start = time.perf_counter()
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        elapsed = time.perf_counter() - start
        with lock:
            done[0] = True
            if shown[0] or elapsed >= after:
                _print(f"{what}: {elapsed:.1f} s")
