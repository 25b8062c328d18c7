"""The quotient of the TS-FIM output, ``VD = A / B`` in ``[sV.N]``, for each divider.

``docs/numerics.md`` ("The quotient: binary32 or fixed") defines two dividers:

- ``binary32`` (the paper's): ``VD = F2FP(fl32(fl32(A·2^-(N+zf)) / fl32(B·2^-N)))``
  (:mod:`golden.float32`);
- ``fixed``: the correctly rounded quotient of the exact rational,
  ``VD = sat(rhu(A·2^N / (B·2^zf)), −2^N, 2^N − 1)``, computed here in exact integer
  arithmetic (``floor((2·A·2^N + B·2^zf) / (2·B·2^zf))``).

Both give ``VD = 0`` where ``B = 0``.
"""

from __future__ import annotations

import numpy as np

from .float32 import f2fp, fdiv, fp2f

__all__ = ["DIVIDERS", "check_divider", "fixed_quotient", "fixed_rounding", "binary32_quotient",
           "fixed_quotient_int"]

#: The dividers, the paper's first.
DIVIDERS = ("binary32", "fixed")


def check_divider(divider) -> str:
    """``divider`` if it is one of :data:`DIVIDERS`, else ValueError naming the choices."""
    if not isinstance(divider, str) or divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(DIVIDERS)}, not {divider!r}")
    return divider


def fixed_rounding(num, den, *, n: int, zf: int):
    """``(top, bottom)`` of the fixed divider's rounded quotient, ``rhu(num·2^N / (den·2^zf))
    = floor(top / bottom)``: ``top = 2·num·2^N + den·2^zf``, ``bottom = 2·den·2^zf`` (Python
    integers, or object arrays of them). ``top`` a multiple of ``bottom``: the quotient is an
    exact half before its rounding."""
    return 2 * num * (1 << n) + den * (1 << zf), 2 * den * (1 << zf)


def fixed_quotient_int(num: int, den: int, *, n: int, zf: int) -> int:
    """The fixed divider on Python integers: ``sat(rhu(num·2^N / (den·2^zf)))``, 0 if den = 0."""
    if den == 0:
        return 0
    top, bottom = fixed_rounding(num, den, n=n, zf=zf)
    q = top // bottom                       # floor, also for negative num: round half up
    lo, hi = -(1 << n), (1 << n) - 1
    return lo if q < lo else hi if q > hi else q


def fixed_quotient(num, den, *, n: int, zf: int) -> np.ndarray:
    """Vectorised :func:`fixed_quotient_int` (int64 where the intermediates fit, else exact
    Python integers)."""
    num = np.asarray(num, dtype=np.int64)
    den = np.asarray(den, dtype=np.int64)
    # cancel the common power of two of 2^(N+1) and 2^(zf+1): top / bottom with
    #   s = N - zf >= 0: (num·2^(s+1) + den) / (2·den)
    #   s < 0:           (2·num + den·2^-s) / (den·2^(1-s))
    s = n - zf
    big = int(max(np.abs(num).max(initial=0), den.max(initial=0))).bit_length() + abs(s) + 3
    if big > 62:
        out = [fixed_quotient_int(int(a), int(b), n=n, zf=zf) for a, b in
               zip(num.reshape(-1).tolist(), den.reshape(-1).tolist())]
        return np.array(out, dtype=np.int64).reshape(num.shape)
    safe = np.where(den == 0, 1, den)
    if s >= 0:
        top = (num << (s + 1)) + safe
        bottom = 2 * safe
    else:
        top = 2 * num + (safe << -s)
        bottom = safe << (1 - s)
    q = np.floor_divide(top, bottom)
    q = np.clip(q, -(1 << n), (1 << n) - 1)
    return np.where(den == 0, 0, q).astype(np.int64)


def binary32_quotient(num, den, *, n: int, zf: int, vd_q, den_frac: int | None = None) -> dict:
    """The paper's path; returns ``a_f32``, ``b_f32``, ``q_f32`` and ``vd``.

    ``den_frac`` is the fractional bits M of the denominator (the membership degrees' format,
    N plus their guard bits; default N); the numerator has M + zf.
    """
    m = n if den_frac is None else den_frac
    a_f32 = fp2f(num, m + zf)
    b_f32 = fp2f(den, m)
    q_f32 = fdiv(a_f32, b_f32)
    vd = np.where(np.asarray(den) == 0, 0, f2fp(q_f32, n, vd_q)).astype(np.int64)
    return {"a_f32": a_f32, "b_f32": b_f32, "q_f32": q_f32, "vd": vd}
