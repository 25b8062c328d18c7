"""Progress lines on stderr for the long phases of a generation (planning, elaboration and
Verilog conversion, writing the files), for the command line.

Only large designs report (a general system of at least :data:`LARGE_RULES` rules; they take
seconds to minutes), so small ones keep a quiet stderr whatever the machine's load:

- a phase of a large design that is still running after :data:`AFTER` seconds prints
  ``PROG: WHAT ...``, and when it ends after that long ``PROG: WHAT: S s``;
- the planning phase, before the size is known, prints only its closing line, and only when
  it took :data:`PLAN_AFTER` seconds or more (a small system plans in well under a second).

Nothing is printed unless :func:`enable` was called (the ``generate`` and ``lint`` commands
do). The environment variable ``HDL_GEN_PROGRESS_AFTER`` (seconds, e.g. ``0``) makes every
phase of every design report once it runs that long; a value that is not a number >= 0 is
ignored.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading
import time

__all__ = ["AFTER", "PLAN_AFTER", "LARGE_RULES", "enable", "disable", "phase", "large"]

#: Seconds after which a running phase of a large design announces itself.
AFTER = 3.0
#: Seconds the planning phase (size not known yet) must take to print its line.
PLAN_AFTER = 10.0
#: Rules from which a general system reports its phases.
LARGE_RULES = 128

_state = {"prog": None, "stream": None, "forced": None}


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
        Report every phase of every design that runs this many seconds (default:
        ``HDL_GEN_PROGRESS_AFTER`` if set, else only large designs, see the module).
    """
    if after is None:
        after = _env_after()
    _state.update(prog=prog, stream=stream, forced=None if after is None else float(after))


def disable() -> None:
    """Print no progress lines (the default)."""
    _state.update(prog=None, stream=None, forced=None)


def large(rules) -> bool:
    """Whether a design of ``rules`` rules (None: not a general system) reports its phases."""
    return isinstance(rules, int) and rules >= LARGE_RULES


def _print(text: str) -> None:
    print(f"{_state['prog']}: {text}", file=_state["stream"] or sys.stderr, flush=True)


@contextlib.contextmanager
def phase(what: str, *, size_known: bool = True, is_large: bool = False):
    """Time the block as the phase ``what``.

    Parameters
    ----------
    what : str
        The phase, as the lines name it (e.g. ``"Verilog conversion (6,561 rules)"``).
    size_known : bool
        False for the planning phase: no announcement, a closing line only after
        :data:`PLAN_AFTER` seconds.
    is_large : bool
        With ``size_known``: whether the design is large (:func:`large`); a small design's
        phase prints nothing.
    """
    forced = _state["forced"]
    if _state["prog"] is None or (forced is None and size_known and not is_large):
        yield
        return
    if forced is not None:
        after, announce_at = forced, forced
    elif size_known:
        after, announce_at = AFTER, AFTER
    else:
        after, announce_at = PLAN_AFTER, None
    lock = threading.Lock()
    shown = [False]
    done = [False]

    def announce():
        with lock:
            if not done[0]:
                shown[0] = True
                _print(f"{what} ...")

    timer = None
    if announce_at is not None:
        timer = threading.Timer(announce_at, announce)
        timer.daemon = True
    start = time.perf_counter()
    if timer is not None:
        timer.start()
    try:
        yield
    finally:
        if timer is not None:
            timer.cancel()
        elapsed = time.perf_counter() - start
        with lock:
            done[0] = True
            if shown[0] or elapsed >= after:
                _print(f"{what}: {elapsed:.1f} s")
