"""IEEE-754 binary32 units of the output stage, on bit patterns, with integer arithmetic only.

The TS-FIM divides the fixed-point numerator by the denominator in binary32 (paper §4.2.3,
``docs/numerics.md`` §OFM): FP2F converts each integer to binary32 (round to nearest, ties to
even), the divider computes the correctly rounded binary32 quotient (RNE), and F2FP converts the
quotient back to ``[sV.N]`` (round half up, saturate). Each function here takes and returns
``uint32`` bit patterns (sign, 8-bit biased exponent, 23-bit fraction) so it can be checked on its
own against numpy's float32; none of them uses floating-point arithmetic.

All functions are vectorised over numpy arrays (int64 internally: 24-bit significands and the
50-bit partial quotient fit).
"""

from __future__ import annotations

import operator

import numpy as np

from .formats import Q

__all__ = ["EXP_BIAS", "FRAC_BITS", "QNAN", "POS_INF", "NEG_INF", "bit_length",
           "decode", "fp2f", "fdiv", "f2fp", "bits_to_float"]

#: Exponent bias of binary32.
EXP_BIAS = 127
#: Stored fraction bits of binary32 (the significand has one more, implicit).
FRAC_BITS = 23
#: The quiet NaN this module returns for invalid operations (0/0, inf/inf, NaN operands).
QNAN = 0x7FC00000
POS_INF = 0x7F800000
NEG_INF = 0xFF800000

_FRAC_MASK = (1 << FRAC_BITS) - 1
_HIDDEN = 1 << FRAC_BITS
_EMIN = 1 - EXP_BIAS                 # exponent of the smallest normal number, -126
_SUB_LSB = _EMIN - FRAC_BITS         # exponent of the subnormal LSB, -149


def bit_length(v: np.ndarray) -> np.ndarray:
    """Element-wise ``int.bit_length`` of non-negative int64 values (0 for 0)."""
    v = np.asarray(v, dtype=np.int64)
    if v.size and v.min() < 0:
        raise ValueError("bit_length needs non-negative values")
    n = np.zeros(v.shape, dtype=np.int64)
    for step in (32, 16, 8, 4, 2, 1):
        big = (v >> step) > 0
        n = np.where(big, n + step, n)
        v = np.where(big, v >> step, v)
    return n + (v > 0)


def _as_bits(name, bits) -> np.ndarray:
    arr = np.asarray(bits)
    if arr.dtype == np.float32 or arr.dtype.kind == "f" or arr.dtype.kind not in "iu":
        raise TypeError(f"{name} must be binary32 bit patterns (integers 0..2^32-1), "
                        f"not an array of {arr.dtype}")
    arr = arr.astype(np.int64)
    if arr.size and (arr.min() < 0 or arr.max() > 0xFFFFFFFF):
        raise ValueError(f"{name} must be binary32 bit patterns in [0, 2^32 - 1]")
    return arr


def decode(bits):
    """Split bit patterns into ``(sign, biased_exponent, fraction)`` int64 arrays."""
    b = _as_bits("bits", bits)
    return (b >> 31) & 1, (b >> FRAC_BITS) & 0xFF, b & _FRAC_MASK


def _round_rne(sig, shift, sticky):
    """``sig >> shift`` rounded to nearest, ties to even; ``sticky`` marks dropped nonzero bits.

    ``shift`` is an int64 array in [1, 62].
    """
    kept = sig >> shift
    rem = sig & ((np.int64(1) << shift) - 1)
    half = np.int64(1) << (shift - 1)
    up = (rem > half) | ((rem == half) & (sticky | ((kept & 1) == 1)))
    return kept + up


def fp2f(value, frac_bits):
    """binary32 bits of ``value * 2^-frac_bits``, rounded to nearest, ties to even.

    Parameters
    ----------
    value : int or array of int
        Raw fixed-point integers, ``|value| < 2^63``; or a numpy object array of Python
        integers of any size (the general model's wide numerators, :func:`_narrow`).
    frac_bits : int
        Fractional bits of ``value``'s format, 0..100 (so every nonzero result is a normal
        number).

    Returns
    -------
    numpy.ndarray of uint32
        Bit patterns; 0 gives +0.
    """
    if isinstance(frac_bits, bool) or not isinstance(frac_bits, (int, np.integer)):
        raise TypeError(f"frac_bits must be an integer in [0, 100], not {frac_bits!r}")
    frac_bits = operator.index(frac_bits)
    if not 0 <= frac_bits <= 100:
        raise ValueError(f"frac_bits must be in [0, 100], not {frac_bits}")
    v = np.asarray(value)
    shift = 0
    if v.dtype == object:
        v, shift = _narrow(v)
    elif v.dtype.kind not in "iu":
        raise TypeError(f"value must be integers, not an array of {v.dtype}")
    v = v.astype(np.int64)
    if v.size and v.min() == np.iinfo(np.int64).min:
        raise ValueError("value must satisfy |value| < 2^63")
    sign = (v < 0).astype(np.int64)
    mag = np.abs(v)
    length = bit_length(mag)
    # 24-bit significand: shift left when short, round RNE when long
    over = np.maximum(length - (FRAC_BITS + 1), 0)
    short = np.maximum((FRAC_BITS + 1) - length, 0)
    sig = np.where(over > 0,
                   _round_rne(mag, np.maximum(over, 1), np.zeros(mag.shape, dtype=bool)),
                   mag << short)
    carry = sig >> (FRAC_BITS + 1)          # rounding reached 2^24
    sig = sig >> carry
    exp = length - 1 - (frac_bits - shift) + carry + EXP_BIAS
    bits = (sign << 31) | (exp << FRAC_BITS) | (sig & _FRAC_MASK)
    return np.where(mag == 0, 0, bits).astype(np.uint32)


def _narrow(values):
    """Wide integers (an object array of Python ints) as int64 values with the same binary32
    rounding: each ``|v| >= 2^62`` shifted right by ``s`` with the dropped bits ORed into the
    new lowest bit (a sticky bit, below the guard bit of the 24-bit significand); returns
    ``(values, s)`` (int64 arrays of the shape of ``values``)."""
    flat = values.reshape(-1).tolist()
    out, shifts = [], []
    for x in flat:
        if not isinstance(x, (int, np.integer)) or isinstance(x, bool):
            raise TypeError(f"value must be integers, not {x!r}")
        x = int(x)
        mag = abs(x)
        s = max(0, mag.bit_length() - 62)
        if s:
            mag = (mag >> s) | int(mag & ((1 << s) - 1) != 0)
        out.append(-mag if x < 0 else mag)
        shifts.append(s)
    return (np.array(out, dtype=np.int64).reshape(values.shape),
            np.array(shifts, dtype=np.int64).reshape(values.shape))


def fdiv(a_bits, b_bits):
    """IEEE-754 binary32 quotient ``a / b``, round to nearest, ties to even, on bit patterns.

    Complete over binary32: normal and subnormal operands and results, signed zeros,
    infinities (``x/0 = ±inf`` for ``x != 0``, ``x/inf = ±0``) and NaN (``0/0``, ``inf/inf``
    and NaN operands give :data:`QNAN`). Results that overflow give ±inf.

    Parameters
    ----------
    a_bits, b_bits : int or array of int
        Bit patterns (broadcast against each other).

    Returns
    -------
    numpy.ndarray of uint32
    """
    a = _as_bits("a_bits", a_bits)
    b = _as_bits("b_bits", b_bits)
    a, b = np.broadcast_arrays(a, b)
    sa, ea, fa = (a >> 31) & 1, (a >> FRAC_BITS) & 0xFF, a & _FRAC_MASK
    sb, eb, fb = (b >> 31) & 1, (b >> FRAC_BITS) & 0xFF, b & _FRAC_MASK
    sign = sa ^ sb
    a_nan = (ea == 0xFF) & (fa != 0)
    b_nan = (eb == 0xFF) & (fb != 0)
    a_inf = (ea == 0xFF) & (fa == 0)
    b_inf = (eb == 0xFF) & (fb == 0)
    a_zero = (ea == 0) & (fa == 0)
    b_zero = (eb == 0) & (fb == 0)

    def significand(e, f):
        # value = m * 2^x with m in [2^23, 2^24) (subnormals normalised)
        m = np.where(e == 0, f, f | _HIDDEN)
        x = np.where(e == 0, _SUB_LSB, e - EXP_BIAS - FRAC_BITS)
        m = np.maximum(m, 1)                 # zeros/specials are patched below
        lz = (FRAC_BITS + 1) - bit_length(m)
        return m << lz, x - lz

    ma, xa = significand(ea, fa)
    mb, xb = significand(eb, fb)
    # ma/mb in (1/2, 2): 26 extra quotient bits leave >= 2 bits below the 24 kept
    quo = (ma << 26) // mb
    sticky = (ma << 26) - quo * mb != 0
    x = xa - xb - 26                         # exact quotient = (quo + rem/mb) * 2^x
    length = bit_length(quo)                 # 26 or 27
    e_unb = length - 1 + x                   # floor(log2 |a/b|)
    # normal results keep 24 bits; subnormal ones keep the bits down to 2^-149
    shift_normal = length - (FRAC_BITS + 1)
    shift_sub = _SUB_LSB - x
    shift = np.where(e_unb >= _EMIN, shift_normal, shift_sub)
    big = shift > 60                         # everything is below half the subnormal LSB
    shift_c = np.clip(shift, 1, 60)
    sig = _round_rne(quo, shift_c, sticky)
    sig = np.where(big, 0, sig)
    normal = e_unb >= _EMIN
    carry = normal & ((sig >> (FRAC_BITS + 1)) > 0)
    sig = np.where(carry, sig >> 1, sig)
    e_unb = e_unb + carry
    exp_field = e_unb + EXP_BIAS
    normal_bits = (exp_field << FRAC_BITS) | (sig & _FRAC_MASK)
    # a subnormal significand that rounds up to 2^23 encodes the smallest normal number
    sub_bits = sig
    mag_bits = np.where(normal, normal_bits, sub_bits)
    mag_bits = np.where(normal & (exp_field >= 0xFF), POS_INF, mag_bits)
    out = (sign << 31) | mag_bits
    # special operands
    inf_out = (a_inf & ~b_inf & ~b_nan) | (b_zero & ~a_zero & ~a_nan)
    zero_out = (a_zero & ~b_zero & ~b_nan) | (b_inf & ~a_inf & ~a_nan)
    nan_out = a_nan | b_nan | (a_zero & b_zero) | (a_inf & b_inf)
    out = np.where(inf_out, (sign << 31) | POS_INF, out)
    out = np.where(zero_out, sign << 31, out)
    out = np.where(nan_out, QNAN, out)
    return out.astype(np.uint32)


def f2fp(bits, n, fmt: Q | None = None):
    """Raw ``[sV.N]`` integer of a binary32 value: ``sat(floor(q * 2^n + 1/2))``.

    Round half up (towards +inf, so ``q * 2^n = -2.5`` gives -2), then saturate to ``fmt``.
    Infinities saturate; NaN gives 0 (the TS-FIM never produces one: for ``B = 0`` it outputs
    0 by ``docs/numerics.md``).

    Parameters
    ----------
    bits : int or array of int
        binary32 bit patterns.
    n : int
        Fractional bits of the result, 1..62.
    fmt : Q, optional
        Saturation format; default ``Q(1, n)``, i.e. ``[s(n+1).n]``.

    Returns
    -------
    numpy.ndarray of int64
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n must be an integer in [1, 62], not {n!r}")
    n = operator.index(n)
    if not 1 <= n <= 62:
        raise ValueError(f"n must be in [1, 62], not {n}")
    if fmt is None:
        fmt = Q(1, n, True)
    if not isinstance(fmt, Q):
        raise TypeError(f"fmt must be a golden.formats.Q, not {fmt!r}")
    if fmt.width > 63:
        raise ValueError(f"fmt must be at most 63 bits wide, not {fmt.width}")
    s, e, f = decode(bits)
    m = np.where(e == 0, f, f | _HIDDEN)
    x = np.where(e == 0, _SUB_LSB, e - EXP_BIAS - FRAC_BITS) + n   # q * 2^n = ±m * 2^x
    sm = np.where(s == 1, -m, m)
    # x > 38 means |q 2^n| >= 2^38 (or 0): saturated anyway; x < -40: rounds to 0 (|m| < 2^24)
    left = np.clip(x, 0, 38)
    right = np.clip(-x, 0, 40)
    up = np.where(right > 0, (sm + ((np.int64(1) << right) >> 1)) >> right, sm << left)
    up = np.where((x > 38) & (m != 0), np.where(s == 1, fmt.min_int, fmt.max_int), up)
    special = e == 0xFF
    up = np.where(special & (f == 0), np.where(s == 1, fmt.min_int, fmt.max_int), up)
    up = np.where(special & (f != 0), 0, up)
    return np.minimum(np.maximum(up, fmt.min_int), fmt.max_int).astype(np.int64)


def bits_to_float(bits) -> np.ndarray:
    """Reinterpret bit patterns as numpy float32 (for display and tests; no arithmetic)."""
    return _as_bits("bits", bits).astype(np.uint32).view(np.float32)
