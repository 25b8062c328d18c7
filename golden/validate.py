"""Parameter checks shared by every constructor of the project.

Each check names the parameter and the allowed range in its message, so that bad input gives a
clear error instead of a traceback from deep inside numpy or Amaranth.
"""

from __future__ import annotations

import math
import operator

import numpy as np

__all__ = ["is_number", "check_int", "check_real"]


def is_number(v) -> bool:
    """True for an int or float (numpy's included), False for bool and anything else."""
    return not isinstance(v, (bool, np.bool_)) and isinstance(v, (int, float, np.integer,
                                                                  np.floating))


def check_int(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an ``int`` in ``[lo, hi]`` (either bound may be None); bool and float refused."""
    if lo is not None and hi is not None:
        wanted = f"an integer in [{lo}, {hi}]"
    elif lo is not None:
        wanted = f"an integer >= {lo}"
    elif hi is not None:
        wanted = f"an integer <= {hi}"
    else:
        wanted = "an integer"
    if isinstance(value, (bool, np.bool_)) or value is None:
        raise TypeError(f"{name} must be {wanted}, not {value!r}")
    try:
        value = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be {wanted}, not {value!r}") from None
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ValueError(f"{name} must be in [{'-inf' if lo is None else lo}, "
                         f"{'inf' if hi is None else hi}], not {value}")
    return value


def check_real(name: str, value, lo: float | None = None, hi: float | None = None, *,
               lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a finite ``float`` in the interval given by ``lo``, ``hi`` (open or closed)."""
    if not is_number(value):
        raise TypeError(f"{name} must be a real number, not {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, not {value}")
    lo_bad = lo is not None and (value <= lo if lo_open else value < lo)
    hi_bad = hi is not None and (value >= hi if hi_open else value > hi)
    if lo_bad or hi_bad:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must be in {lb}{lo if lo is not None else '-inf'}, "
                         f"{hi if hi is not None else 'inf'}{rb}, not {value}")
    return value
