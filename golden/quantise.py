"""Rounding and saturation primitives of the fixed-point datapath (``docs/numerics.md``).

Every re-quantisation of the golden model is ``sat(rhu(v, s), lo, hi)``: round half up by ``s``
bits (towards +inf, also for negative values), then saturate to the target format. The functions
work on Python integers and on numpy integer arrays alike; :func:`to_fixed` turns real numbers
into the raw integers of a format the same way.
"""

from __future__ import annotations

import math
import operator
from fractions import Fraction

import numpy as np

from .formats import Q

__all__ = ["rhu", "rhu_exact", "sat", "requantise", "to_fixed", "check_raw"]


def _shift(s) -> int:
    if isinstance(s, bool) or not isinstance(s, (int, np.integer)):
        raise TypeError(f"shift s must be a non-negative integer, not {s!r}")
    s = operator.index(s)
    if s < 0:
        raise ValueError(f"shift s must be a non-negative integer, not {s}")
    return s


def rhu(v, s):
    """Round half up by ``s`` bits: ``floor((v + 2^(s-1)) / 2^s)``, and ``v`` for ``s = 0``.

    Half up means towards +inf for negative values too: ``rhu(-3, 1) == -1``,
    ``rhu(-5, 1) == -2``, ``rhu(5, 1) == 3``.

    Parameters
    ----------
    v : int or numpy integer array
        The raw value(s).
    s : int
        Number of fractional bits dropped, ``s >= 0``.

    Returns
    -------
    int or numpy integer array
        Same type as ``v``.
    """
    s = _shift(s)
    if s == 0:
        return v
    if isinstance(v, np.ndarray):
        if v.dtype.kind not in "iuO":
            raise TypeError(f"rhu needs integer values, not an array of {v.dtype}")
        if v.dtype.kind == "u":
            v = v.astype(np.int64)
        return (v + (1 << (s - 1))) >> s
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"rhu needs integer values, not {v!r}")
    return (int(v) + (1 << (s - 1))) >> s


def rhu_exact(v) -> int:
    """Round half up of an exact rational: ``floor(v + 1/2)``.

    The one rounding of the plan's constants (coefficients, weights, breakpoints, MID): ``v``
    is a :class:`fractions.Fraction` or an integer, so no float rounding comes first.
    ``rhu_exact(Fraction(-3, 2)) == -1``, ``rhu_exact(Fraction(5, 2)) == 3``.
    """
    if isinstance(v, bool) or not isinstance(v, (int, Fraction)):
        raise TypeError(f"rhu_exact needs an int or a Fraction, not {v!r}")
    return math.floor(v + Fraction(1, 2))


def sat(v, lo, hi):
    """Saturate: ``min(max(v, lo), hi)`` (element-wise for arrays)."""
    lo, hi = operator.index(lo), operator.index(hi)
    if lo > hi:
        raise ValueError(f"sat needs lo <= hi, not lo={lo}, hi={hi}")
    if isinstance(v, np.ndarray):
        return np.minimum(np.maximum(v, lo), hi)
    return min(max(operator.index(v), lo), hi)


def requantise(v, s, fmt: Q):
    """Round half up by ``s`` bits, then saturate to the integers of ``fmt``."""
    if not isinstance(fmt, Q):
        raise TypeError(f"fmt must be a golden.formats.Q, not {fmt!r}")
    return sat(rhu(v, s), fmt.min_int, fmt.max_int)


def to_fixed(values, fmt: Q) -> np.ndarray:
    """Raw integers of ``fmt`` nearest to real ``values``: round half up, then saturate.

    The scaling by ``2^frac_bits`` is exact in float64 and the rounding is done on the exact
    scaled value, so ``to_fixed`` never rounds twice.

    Parameters
    ----------
    values : array_like of float
        Finite real numbers.
    fmt : Q
        Target format; ``fmt.width`` at most 63 bits.

    Returns
    -------
    numpy.ndarray of int64
        Same shape as ``values``.
    """
    if not isinstance(fmt, Q):
        raise TypeError(f"fmt must be a golden.formats.Q, not {fmt!r}")
    if fmt.width > 63:
        raise ValueError(f"fmt must be at most 63 bits wide for int64 results, not {fmt.width}")
    x = np.asarray(values, dtype=np.float64)
    if not np.all(np.isfinite(x)):
        raise ValueError("values must be finite (no NaN or infinity)")
    # exact: a power-of-two scaling; a value beyond float64 after it (|x| near 1e308) becomes
    # +-inf, which the clip below saturates like any value outside the format
    with np.errstate(over="ignore"):
        scaled = np.ldexp(x, fmt.frac_bits)
    # clip first so that the conversion to int64 cannot overflow; the clip bounds are
    # integers outside the format, so values that clip still saturate the same way
    scaled = np.clip(scaled, float(fmt.min_int) - 1.0, float(fmt.max_int) + 1.0)
    low = np.floor(scaled)
    k = low.astype(np.int64) + (scaled - low >= 0.5)  # scaled - low is exact
    return np.minimum(np.maximum(k, fmt.min_int), fmt.max_int).astype(np.int64)


def check_raw(name: str, values, fmt: Q) -> np.ndarray:
    """``values`` as an int64 array, or a ValueError/TypeError naming ``name`` and ``fmt``'s range."""
    arr = np.asarray(values)
    if arr.size == 0:
        return arr.astype(np.int64)        # e.g. [] (float64 by default): nothing to check
    if arr.dtype == object:
        try:
            arr = arr.astype(np.int64)
        except (TypeError, OverflowError, ValueError):
            raise TypeError(f"{name} must hold integers of {fmt} in [{fmt.min_int}, "
                            f"{fmt.max_int}]") from None
    if arr.dtype.kind == "b" or arr.dtype.kind not in "iu":
        raise TypeError(f"{name} must be raw integers of {fmt} in [{fmt.min_int}, "
                        f"{fmt.max_int}], not an array of {arr.dtype}")
    arr = arr.astype(np.int64)
    if arr.size and (arr.min() < fmt.min_int or arr.max() > fmt.max_int):
        bad = arr[(arr < fmt.min_int) | (arr > fmt.max_int)].flat[0]
        raise ValueError(f"{name} must be in [{fmt.min_int}, {fmt.max_int}] (raw {fmt}), "
                         f"not {bad}")
    return arr
