"""Fixed-point formats, declared once for the generator and the golden model.

A format describes how an integer stands for a real number; it holds no arithmetic. The
golden model (``golden.general.model`` and friends) and the Amaranth components (``hdl_gen``) both read
their formats from the width plan (``golden.plan``), which builds them with this module.

Notation of the paper: ``[sT.W]`` / ``[uT.W]`` is a signed / unsigned number of T bits in all,
W of them fractional. Here the same format is ``Q(int_bits=T - W, frac_bits=W, signed=...)``:
``int_bits`` counts the sign bit of a signed format.

:meth:`Q.shape` gives the Amaranth shape of a format, for ``hdl_gen``. Amaranth is imported
inside that method only: the golden model never calls it, so ``golden`` imports and runs
without the hardware side.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

__all__ = ["Q", "bits_for_range"]


def bits_for_range(lo: int, hi: int, *, signed: bool) -> int:
    """Smallest width of a two's-complement (or unsigned) integer holding ``lo..hi``.

    >>> bits_for_range(-4, 3, signed=True)
    3
    >>> bits_for_range(0, 16, signed=False)
    5
    """
    lo, hi = operator.index(lo), operator.index(hi)
    if lo > hi:
        raise ValueError(f"empty range: lo={lo} > hi={hi}")
    if not signed:
        if lo < 0:
            raise ValueError(f"unsigned range cannot hold {lo}")
        return max(1, hi.bit_length())
    width = 1
    while not (-(1 << (width - 1)) <= lo and hi <= (1 << (width - 1)) - 1):
        width += 1
    return width


@dataclass(frozen=True)
class Q:
    """A fixed-point format: ``int_bits`` integer bits (sign included) and ``frac_bits``.

    The integer ``k`` stands for the real number ``k * 2**-frac_bits``.

    Attributes
    ----------
    int_bits : int
        Integer bits, including the sign bit when ``signed``. May be negative or zero for a
        format whose values all lie well inside (-1, 1).
    frac_bits : int
        Fractional bits (may be negative for a coarse format).
    signed : bool
        Two's complement when true.
    """

    int_bits: int
    frac_bits: int
    signed: bool = True

    def __post_init__(self):
        for name in ("int_bits", "frac_bits"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool):
                raise TypeError(f"Q.{name} must be an int, not {value!r}")
        if not isinstance(self.signed, bool):
            raise TypeError(f"Q.signed must be a bool, not {self.signed!r}")
        if self.width < 1:
            raise ValueError(f"Q width must be at least 1 bit, not {self.width} ({self!r})")

    @classmethod
    def for_range(cls, lo: int, hi: int, frac_bits: int, *, signed: bool | None = None) -> "Q":
        """The narrowest format with ``frac_bits`` that holds the integers ``lo..hi``.

        ``signed`` defaults to ``lo < 0``.
        """
        if signed is None:
            signed = lo < 0
        width = bits_for_range(lo, hi, signed=signed)
        return cls(width - frac_bits, frac_bits, signed)

    @property
    def width(self) -> int:
        """Total number of bits."""
        return self.int_bits + self.frac_bits

    @property
    def min_int(self) -> int:
        """Smallest integer the format holds."""
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def max_int(self) -> int:
        """Largest integer the format holds."""
        return (1 << (self.width - 1)) - 1 if self.signed else (1 << self.width) - 1

    @property
    def lsb(self) -> float:
        """Value of one least significant bit."""
        return 2.0 ** -self.frac_bits

    @property
    def min_value(self) -> float:
        return self.min_int * self.lsb

    @property
    def max_value(self) -> float:
        return self.max_int * self.lsb

    def shape(self):
        """The Amaranth shape of the raw integer: ``signed(width)`` or ``unsigned(width)``.

        For the hardware generator; imports ``amaranth`` lazily (``golden`` does not need it).
        """
        from amaranth.hdl import signed, unsigned

        return signed(self.width) if self.signed else unsigned(self.width)

    def holds(self, k: int) -> bool:
        """True when the integer ``k`` is representable."""
        return self.min_int <= k <= self.max_int

    @property
    def paper_name(self) -> str:
        """The paper's notation, e.g. ``[s9.8]``."""
        return f"[{'s' if self.signed else 'u'}{self.width}.{self.frac_bits}]"

    def __str__(self) -> str:
        return self.paper_name

    def to_dict(self) -> dict:
        return {"width": self.width, "frac_bits": self.frac_bits, "signed": self.signed,
                "format": self.paper_name}
