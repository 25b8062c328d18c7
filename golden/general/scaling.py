"""Physical units <-> the raw integers on the ports (docs/numerics.md §1).

Every input and output port of a general system is a signed integer R of N + 1 bits,
R in [-2^N, 2^N - 1], standing for u = R·2^-N in [-1, 1); the physical value is

    x = c + s·u        (s = 2^e, a power of two)

:class:`Scale` holds (c, s) and maps both ways; :func:`input_scale` and :func:`output_scales`
choose (c, s) by the rule of docs/numerics.md §1:

- s = 2^e, e = ceil(log2((hi - lo)/2));
- c: among the points of [hi - s, lo + s], a multiple of the coarsest power of two 2^j (j <= e)
  that has a multiple there, the one nearest the midpoint (the lower one on a tie);
- an output's range is the hull of its declared range and of every value the system can
  produce over the declared input box (:func:`output_interval`); the values it can produce
  must fit strictly (hi <= c + s·(1 - 2^-N)), the declared range as an input's (hi <= c + s),
  and c must be a multiple of s·2^-N, else e grows by one until all hold;
- the consequents must not reach so far beyond an output's declared range that N bits
  cannot resolve it: the hull of the declared range and of every rule's consequent interval,
  of width W, needs s >= W/2; a ValueError (naming the consequent that reaches farthest) when
  that s's LSB, 2^(ceil(log2(W/2)) - N), exceeds hi - lo.

All of this is exact rational arithmetic (:class:`fractions.Fraction`) on the float64 values of
the declaration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .system import FuzzySystem, Input, Output

__all__ = ["Scale", "scale_rule", "input_scale", "output_interval", "output_range",
           "output_scales", "rule_interval", "max_output_exponent"]


def _frac(v) -> Fraction:
    return Fraction(float(v))


def _ceil_log2(h: Fraction) -> int:
    """The smallest integer e with 2^e >= h (h > 0)."""
    e = h.numerator.bit_length() - h.denominator.bit_length()
    while Fraction(2) ** e < h:
        e += 1
    while Fraction(2) ** (e - 1) >= h:
        e -= 1
    return e


def _pow2(e: int) -> Fraction:
    return Fraction(2) ** e


def _float(c: Fraction) -> float:
    v = float(c)
    if Fraction(v) != c:
        raise ValueError(f"the scaling rule's centre {c} is not a float64; give the range's "
                         f"center explicitly")
    return v


def _is_pow2(v: float) -> bool:
    m, _ = math.frexp(v)
    return v > 0 and m == 0.5


@dataclass(frozen=True)
class Scale:
    """The mapping x = center + scale·R·2^-N of one port (scale a power of two).

    ``to_raw`` rounds half up the exact rational (x - center)/scale·2^N and saturates it to
    [-2^N, 2^N - 1]; clamping x to a declared range first is the caller's business.
    ``to_phys`` is the float64 value of a raw integer.
    """

    center: float
    scale: float

    def __post_init__(self):
        c, s = float(self.center), float(self.scale)
        if not math.isfinite(c):
            raise ValueError(f"Scale center must be finite, not {self.center!r}")
        if not (math.isfinite(s) and _is_pow2(s)):
            raise ValueError(f"Scale scale must be a positive power of two, not {self.scale!r}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "scale", s)

    @property
    def exponent(self) -> int:
        """e with scale = 2^e."""
        return math.frexp(self.scale)[1] - 1

    def units(self, x, frac_bits: int) -> Fraction:
        """The exact rational (x - center)/scale·2^frac_bits of one physical value."""
        return (_frac(x) - _frac(self.center)) * _pow2(frac_bits - self.exponent)

    def to_raw(self, x, n: int) -> np.ndarray:
        """Raw port integers (int64, the shape of ``x``):
        sat(rhu_exact((x - c)/s·2^N), -2^N, 2^N - 1), exact for every float64 x."""
        x = np.asarray(x, dtype=np.float64)
        if not np.all(np.isfinite(x)):
            raise ValueError("to_raw: physical values must be finite (no NaN or infinity)")
        lo, hi = -(1 << n), (1 << n) - 1
        sh = n - self.exponent
        cc = math.ldexp(self.center, sh)                  # C' = c·2^(N-e), exact
        if not abs(cc) < 2.0 ** 60:
            raise ValueError(f"to_raw: center {self.center} is too far from 0 for scale "
                             f"{self.scale} at N = {n}")
        ci = math.floor(cc)
        cf = cc - ci                                      # in [0, 1), exact
        # X' = x·2^(N-e) is exact; clip far beyond the saturation so that int64 holds it
        bound = float(2 ** (n + 2)) + abs(float(ci))
        xs = np.clip(np.ldexp(x, sh), -bound, bound)
        xi = np.floor(xs)
        xf = xs - xi                                      # in [0, 1), exact
        # rhu(X' - C') = xi - ci + floor(xf - cf + 1/2), the last term in {-1, 0, 1}:
        #   1 if xf - 1/2 >= cf, 0 if xf >= cf - 1/2, else -1 (each comparison exact)
        up = (xf >= 0.5) & ((xf - 0.5) >= cf)
        stay = (cf < 0.5) | (xf >= cf - 0.5)
        r = xi.astype(np.int64) - ci + np.where(up, 1, np.where(stay, 0, -1))
        return np.clip(r, lo, hi).astype(np.int64)

    def to_phys(self, raw, n: int) -> np.ndarray:
        """Physical values (float64) of raw port integers: c + s·R·2^-N."""
        raw = np.asarray(raw)
        return self.center + self.scale * np.ldexp(raw.astype(np.float64), -n)

    def to_dict(self) -> dict:
        return {"center": self.center, "scale": self.scale}


def scale_rule(lo, hi, *, e: int | None = None) -> Scale:
    """(c, s) of the range [lo, hi] by the rule of docs/numerics.md §1 (``e`` forces s = 2^e;
    it must be at least the rule's)."""
    lo, hi = _frac(lo), _frac(hi)
    if not lo < hi:
        raise ValueError(f"scale rule: the range must have lo < hi, not [{lo}, {hi}]")
    e_min = _ceil_log2((hi - lo) / 2)
    if e is None:
        e = e_min
    elif e < e_min:
        raise ValueError(f"scale 2^{e} cannot hold the range [{float(lo)}, {float(hi)}] "
                         f"(it needs at least 2^{e_min})")
    return Scale(_float(_center(lo, hi, e)), math.ldexp(1.0, e))


def _center(lo: Fraction, hi: Fraction, e: int, *, finest: int | None = None):
    """The centre of the rule: a multiple of the coarsest 2^j (finest <= j <= e) in
    [hi - 2^e, lo + 2^e], nearest the midpoint, lower on a tie; None when there is none."""
    s = _pow2(e)
    a, b = hi - s, lo + s
    mid = (lo + hi) / 2
    j = e
    while finest is None or j >= finest:
        q = _pow2(j)
        m_lo, m_hi = math.ceil(a / q), math.floor(b / q)
        if m_lo <= m_hi:
            m0 = math.floor(mid / q)
            best = None
            for m in (m0, m0 + 1):
                m = min(max(m, m_lo), m_hi)
                d = abs(m * q - mid)
                if best is None or d < best[0] or (d == best[0] and m * q < best[1]):
                    best = (d, m * q)
            return best[1]
        j -= 1
    return None


def input_scale(inp: Input, n: int) -> Scale:
    """The scale of an input: its ``center``/``scale`` if given (validated: scale a power of
    two, [lo, hi] inside [c - s, c + s]), else the rule of docs/numerics.md §1 on [lo, hi]."""
    if not isinstance(inp, Input):
        raise TypeError(f"input_scale needs an Input, not {inp!r}")
    lo, hi = _frac(inp.lo), _frac(inp.hi)
    e = None
    if inp.scale is not None:
        s = float(inp.scale)
        if not (math.isfinite(s) and _is_pow2(s)):
            raise ValueError(f"input {inp.name!r}: scale must be a positive power of two, not "
                             f"{inp.scale!r}")
        e = math.frexp(s)[1] - 1
    if inp.center is None:
        try:
            return scale_rule(lo, hi, e=e)
        except ValueError:
            raise ValueError(f"input {inp.name!r}: scale {inp.scale!r} cannot hold the range "
                             f"[{inp.lo}, {inp.hi}] (half width {float((hi - lo) / 2)})") \
                from None
    c = float(inp.center)
    if not math.isfinite(c):
        raise ValueError(f"input {inp.name!r}: center must be finite, not {inp.center!r}")
    cf = _frac(c)
    if e is None:                          # the rule's s, grown until [c - s, c + s] holds it
        e = _ceil_log2((hi - lo) / 2)
        while not (cf - _pow2(e) <= lo and hi <= cf + _pow2(e)):
            e += 1
    elif not (cf - _pow2(e) <= lo and hi <= cf + _pow2(e)):
        raise ValueError(f"input {inp.name!r}: the range [{inp.lo}, {inp.hi}] must lie in "
                         f"[center - scale, center + scale] = [{float(cf - _pow2(e))}, "
                         f"{float(cf + _pow2(e))}]")
    return Scale(c, math.ldexp(1.0, e))


def rule_interval(system: FuzzySystem, rule: int, output: int):
    """Exact interval (lo, hi) of rule ``rule``'s consequent for ``output`` over the declared
    input box (interval arithmetic), or None when the rule does not drive that output."""
    cons = system.rules[rule].consequents[output]
    if cons is None:
        return None
    # exact dyadic arithmetic on integers (n, e) = n·2^-e: a Fraction only at the end
    lo_terms = [_dyadic(cons[-1])]
    hi_terms = list(lo_terms)
    for a, inp in zip(cons[:-1], system.inputs):
        if a == 0.0:
            continue
        na, ea = _dyadic(a)
        (nl, el), (nh, eh) = _dyadic(inp.lo), _dyadic(inp.hi)
        p, q = (na * nl, ea + el), (na * nh, ea + eh)
        e = max(p[1], q[1])
        if p[0] << (e - p[1]) > q[0] << (e - q[1]):
            p, q = q, p
        lo_terms.append(p)
        hi_terms.append(q)
    return _dyadic_sum(lo_terms), _dyadic_sum(hi_terms)


def _dyadic(v) -> tuple:
    """(n, e) with float(v) = n·2^-e exactly, e >= 0."""
    n, d = float(v).as_integer_ratio()
    return n, d.bit_length() - 1


def _dyadic_sum(terms) -> Fraction:
    e = max(t[1] for t in terms)
    return Fraction(sum(n << (e - k) for n, k in terms), 1 << e)


def output_interval(system: FuzzySystem, output: int):
    """Exact interval of every value output ``output`` can take over the declared input box
    (None when no rule drives it): for ``wtaver`` the hull of the rules' intervals, for
    ``wtsum`` the sum over the rules of [min(0, w·zlo), max(0, w·zhi)]."""
    ivs = [(j, rule_interval(system, j, output)) for j in system.rules_of(output)]
    if not ivs:
        return None
    if system.defuzz == "wtaver":
        return min(iv[0] for _, iv in ivs), max(iv[1] for _, iv in ivs)
    lo = hi = Fraction(0)
    for j, (zlo, zhi) in ivs:
        w = _frac(system.rules[j].weight)
        lo += min(Fraction(0), w * zlo)
        hi += max(Fraction(0), w * zhi)
    return lo, hi


def output_range(system: FuzzySystem, output: int):
    """The exact range an output's scale must hold: the hull of the declared range and
    :func:`output_interval`."""
    out: Output = system.outputs[output]
    lo, hi = _frac(out.lo), _frac(out.hi)
    iv = output_interval(system, output)
    if iv is not None:
        lo, hi = min(lo, iv[0]), max(hi, iv[1])
    return lo, hi


def _output_scale(declared, produced, n: int) -> Scale:
    lo, hi = declared
    if produced is not None:
        lo, hi = min(lo, produced[0]), max(hi, produced[1])
    e = _ceil_log2((hi - lo) / 2)
    while True:
        c = _center(lo, hi, e)
        s = _pow2(e)
        lsb = _pow2(e - n)
        # every value the system can produce fits strictly; the declared range like an
        # input's (its hi may map to u = 1, one LSB above the top raw value)
        if (c is not None and (c / lsb).denominator == 1 and declared[1] <= c + s
                and (produced is None or produced[1] <= c + s - lsb)):
            return Scale(_float(c), math.ldexp(1.0, e))
        e += 1


def _fixed_output_scale(out: Output, declared, n: int) -> Scale:
    """The scale an output declares (``center``, ``scale``): the declared range must fit in
    [c - s, c + s] and c be a multiple of s·2^-N; the values beyond saturate."""
    s = _frac(out.scale)
    if not _is_pow2(out.scale):
        raise ValueError(f"output {out.name!r}: scale must be a positive power of two, not "
                         f"{out.scale!r}")
    e = s.numerator.bit_length() - s.denominator.bit_length()
    c = _center(*declared, e) if out.center is None else _frac(out.center)
    if c is None or not (c - s <= declared[0] and declared[1] <= c + s) or \
            (c / _pow2(e - n)).denominator != 1:
        raise ValueError(f"output {out.name!r}: center {out.center!r} and scale {out.scale!r} "
                         f"must cover its range [{out.lo}, {out.hi}] with the center a "
                         f"multiple of scale·2^-N")
    return Scale(_float(c), float(out.scale))


def output_scales(system: FuzzySystem) -> tuple:
    """The :class:`Scale` of every output (docs/numerics.md §1): the rule on
    :func:`output_range`, e grown until the values the system can produce fit strictly
    (hi <= c + s·(1 - 2^-N)), the declared range fits (hi <= c + s) and c is a multiple of
    s·2^-N."""
    if not isinstance(system, FuzzySystem):
        raise TypeError(f"output_scales needs a FuzzySystem, not {system!r}")
    scales = []
    for o, out in enumerate(system.outputs):
        declared = (_frac(out.lo), _frac(out.hi))
        if out.scale is not None:
            scale = _fixed_output_scale(out, declared, system.n)
        else:
            scale = _output_scale(declared, output_interval(system, o), system.n)
        _check_resolution(system, o, scale)
        scales.append(scale)
    return tuple(scales)


def max_output_exponent(out: Output, n: int) -> int:
    """The largest e at which a scale 2^e resolves an output's declared range [lo, hi] at N
    bits: its LSB 2^(e - N) is at most hi - lo (docs/numerics.md §1)."""
    width = _frac(out.hi) - _frac(out.lo)
    e = _ceil_log2(width)                  # 2^e >= width
    if _pow2(e) > width:
        e -= 1                             # 2^e <= width
    return e + n


def _check_resolution(system: FuzzySystem, o: int, scale: Scale) -> None:
    """A one-line ValueError when the consequents of output ``o`` reach so far beyond its
    declared range that N bits cannot resolve it: the hull of the declared range and of every
    rule's consequent interval over the input box needs a scale 2^e (e = ceil(log2(width/2)))
    whose LSB 2^(e - N) exceeds hi - lo (:func:`max_output_exponent`). Names the rule whose
    consequent reaches farthest. (``wtsum`` sums of several rules may still widen the scale:
    they are values the system computes, not consequents out of proportion.)"""
    out = system.outputs[o]
    n = system.n
    e_max = max_output_exponent(out, n)
    if scale.exponent <= e_max:
        return
    lo, hi = _frac(out.lo), _frac(out.hi)
    worst = None
    hull_lo, hull_hi = lo, hi
    for r in system.rules_of(o):
        zlo, zhi = rule_interval(system, r, o)
        hull_lo, hull_hi = min(hull_lo, zlo), max(hull_hi, zhi)
        for v in (zlo, zhi):
            beyond = max(lo - v, v - hi)
            if worst is None or beyond > worst[0]:
                worst = (beyond, r, v)
    e_need = _ceil_log2((hull_hi - hull_lo) / 2)
    if e_need <= e_max:
        return
    _, r, v = worst
    cons = system.rules[r].consequents[o]
    text = (f"{cons[-1]:g}" if not any(cons[:-1])
            else "[" + ", ".join(f"{c:g}" for c in cons) + "]")
    raise ValueError(
        f"output {out.name!r}: rule {r + 1}'s consequent {text} reaches {float(v):.6g} over "
        f"the input box; a scale holding it is at least 2^{e_need} (LSB "
        f"{math.ldexp(1.0, e_need - n):.3g} at N = {n}), too coarse for the declared range "
        f"[{out.lo:g}, {out.hi:g}]: the LSB may be at most its width, the scale at most "
        f"2^{e_max}; correct the consequent or widen the range")
