"""Constant multiplication as shift-add, and rounding by a constant shift.

A product by a constant that the generator knows (a slope constant ``k`` of a membership
function, a rule coefficient ``Aq`` or ``Bq``) is built from shifted copies of the operand,
added or subtracted according to the canonical signed-digit (CSD, non-adjacent form) digits
of the constant. A power of two is pure wiring; any other constant costs one adder per extra
non-zero digit, and no synthesis tool is tempted to spend a hard multiplier on it.

The rounding operator of ``docs/numerics.md`` is here too: ``rhu(v, s) = floor((v + 2^(s-1)) /
2^s)``, an addition of a constant and a slice.
"""

from __future__ import annotations

import operator

from amaranth.hdl import Cat, Const, Value, signed

__all__ = ["csd_digits", "adder_count", "const_mul", "rhu", "as_signed"]


def csd_digits(k: int) -> tuple:
    """Canonical signed-digit form of ``k``: ``((shift, sign), ...)`` with sign ±1.

    ``k == sum(sign << shift)``; no two shifts are adjacent, so the number of non-zero digits
    is minimal. ``csd_digits(0) == ()``.

    >>> csd_digits(7)
    ((0, -1), (3, 1))
    >>> csd_digits(-6)
    ((1, 1), (3, -1))
    """
    k = operator.index(k)
    digits = []
    shift = 0
    while k != 0:
        if k & 1:
            d = 2 - (k & 3)          # +1 when k = 1 mod 4, -1 when k = 3 mod 4
            digits.append((shift, d))
            k -= d
        k >>= 1
        shift += 1
    return tuple(digits)


def adder_count(k: int) -> int:
    """Adders (or subtractors) the shift-add product by ``k`` costs: non-zero digits − 1."""
    return max(0, len(csd_digits(k)) - 1)


def as_signed(value) -> Value:
    """``value`` as a signed value of the same numerical value (one more bit if unsigned)."""
    value = Value.cast(value)
    if value.shape().signed:
        return value
    return Cat(value, Const(0, 1)).as_signed()


def const_mul(value, k: int) -> Value:
    """``value * k`` for an integer constant ``k``, as a sum of shifted copies of ``value``.

    ``value`` must be signed (the result is signed). Zero gives a one-bit zero constant.
    """
    value = Value.cast(value)
    if not value.shape().signed:
        raise TypeError(f"const_mul needs a signed operand, not {value.shape()!r}")
    digits = csd_digits(k)
    if not digits:
        return Const(0, signed(1))
    # put a positive digit first so the expression starts with an addition of copies
    digits = sorted(digits, key=lambda d: (d[1] < 0, d[0]))
    shift, sign = digits[0]
    total = value << shift if sign > 0 else -(value << shift)
    for shift, sign in digits[1:]:
        total = total + (value << shift) if sign > 0 else total - (value << shift)
    return total


def rhu(value, s: int) -> Value:
    """Round half up by ``s`` bits: ``floor((v + 2^(s-1)) / 2^s)`` (``v`` for s = 0).

    ``value`` must be signed; the result is signed, with the bits the sum can need.
    """
    value = Value.cast(value)
    s = operator.index(s)
    if not value.shape().signed:
        raise TypeError(f"rhu needs a signed operand, not {value.shape()!r}")
    if s < 0:
        raise ValueError(f"rhu shift must be >= 0, not {s}")
    if s == 0:
        return value
    total = value + Const(1 << (s - 1), s)
    return total[s:].as_signed()
