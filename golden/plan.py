"""The shared pieces of the width plan: guard-bit bounds, ramp constants, adder trees, the IPM
and IM of a Fuzzy-PI controller and its whole plan.

The plan of a system's TS-FIM is :func:`golden.general.plan.make_general_plan` (every
controller, a v1 spec through :func:`golden.general.convert.controller_plan`); a Fuzzy-PI
controller's is :func:`golden.general.plan.make_system_plan`, a
:class:`GeneralControllerPlan` of that plan, :func:`ipm_plan` and :func:`im_plan`. Both are
derived by interval analysis over the actual constants (docs/numerics.md), so no intermediate
can overflow, and they are the one contract shared by the golden model (``golden.general.model``,
``golden.fuzzypi``) and the Amaranth generator (``hdl_gen``): both read the formats and the
quantised constants from here, and each does its own arithmetic, as written in
``docs/numerics.md``.

Kept here: the guard-bit bounds (:data:`COEF_GUARD_BITS`, :data:`MU_GUARD_BITS`,
:data:`Z_GUARD_BITS`, :data:`GUARD_RANGE`), the ramp constants k and g of one MF side
(:class:`RampPlan`, ``_ramp``, ``_ramp_exact``), the NM and DM adder trees
(:class:`AdderTreePlan`, :func:`adder_tree_plan`), the IPM gains (:class:`SatConstProduct`,
:class:`IPMPlan`, :func:`ipm_plan`) and the IM (:class:`IMPlan`, :func:`im_plan`).
``hdl_gen`` turns a format into a shape with :meth:`golden.formats.Q.shape`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fractions import Fraction

from .formats import Q, bits_for_range
from .quantise import rhu, rhu_exact

__all__ = ["Z_GUARD_BITS", "COEF_GUARD_BITS", "MU_GUARD_BITS", "GUARD_RANGE", "RampPlan",
           "IPMPlan", "IMPlan", "ChannelIMPlan", "GeneralControllerPlan", "AdderTreePlan", "SatConstProduct",
           "adder_tree_plan", "ipm_plan", "im_plan", "channel_im_plan", "quantise_coefficient",
           "gain_constant"]

#: Guard bits kept below the N fractional bits of the consequent z when its exact value needs
#: more than N + Z_GUARD_BITS fractional bits (coefficients that are not short binary fractions).
Z_GUARD_BITS = 8

#: Most guard bits the rule coefficients A, B, C get beyond N fractional bits. The rule
#: (docs/numerics.md, "Guard bits"): the coefficients take the fewest fractional bits cf >= N at
#: which every one of them is exact, at most N + COEF_GUARD_BITS (then they are rounded half up).
#: Coefficients exact at N bits (the paper's A = B = 1/16, C = (c_l + c_k)/2) get none.
COEF_GUARD_BITS = 6

#: Most guard bits the membership degrees get beyond N fractional bits. The rule: mu takes the
#: fewest fractional bits fm >= N at which every ramp value of every input is exact, at most
#: N + MU_GUARD_BITS (then the ramps are rounded half up). Ramps of power-of-two width on the
#: N-bit grid (the paper's) are exact at N bits and get none.
MU_GUARD_BITS = 4


def quantise_coefficient(value: float, frac_bits: int, fmt: Q) -> int:
    """Round half up a real constant to ``frac_bits`` and saturate it to ``fmt`` (exact).

    Plan constants only: the float is turned into an exact rational first.
    """
    num, den = float(value).as_integer_ratio()
    k = rhu_exact(Fraction(num << frac_bits, den))
    return max(fmt.min_int, min(fmt.max_int, k))


@dataclass(frozen=True)
class RampPlan:
    """One linear side of a membership function, see ``docs/numerics.md`` §MFM.

    ``direction == "fall"``: delta = HI * 2^(F-T) - X * 2^(F-N)   (d - x, μRT)
    ``direction == "rise"``: delta = X * 2^(F-N) - LO * 2^(F-T)   (x - e, μLT)

    mu = sat(rhu(delta * k, g), 0, 2^M), where M = ``mu.frac_bits`` (N plus the guard bits of
    the plan), ``k = ceil(2^(M + T - F + g) / (HI - LO))`` and ``g = F - T + 2 * bitlen(HI - LO)
    + 1``: mu is then the exact rational ramp rounded half up to M bits.
    """

    direction: str
    lo: int          #: breakpoint c (fall) or e (rise), units 2^-T
    hi: int          #: breakpoint d (fall) or f (rise), units 2^-T
    k: int           #: quantised slope constant
    g: int           #: right shift after the slope multiply
    delta: Q         #: format of delta (frac_bits = F)
    product: Q       #: format of delta * k (frac_bits = M + g: mu = rhu(product, g))
    mu: Q            #: format of the ramp value, [u(M+1).M], 1.0 = 2^M
    rounded: Q       #: format of rhu(delta * k, g) before the saturation (frac_bits = M)

    @property
    def exact(self) -> bool:
        """True when k is the exact slope (a power of two divides it out)."""
        w = self.hi - self.lo
        e = self.k * w
        return e & (e - 1) == 0


@dataclass(frozen=True)
class IPMPlan:
    """Input processing module: e = ysp - y, ed = e - e(n-1), x0 = sat(Kp ed), x1 = sat(Ki e)."""

    n: int
    m: int           #: width of y and ysp, M = N + ceil(log2(ceil(ymax))) + 1
    y: Q             #: y, ysp [sM.N]
    e: Q             #: e [s(M+1).N]
    ed: Q            #: ed [s(M+2).N]
    kp_q: int        #: Kp, units 2^-N
    ki_q: int        #: Ki, units 2^-N
    kp: Q
    ki: Q
    x: Q             #: x0, x1 [sV.N]
    x0_gain: "SatConstProduct"  #: x0 = sat(rhu(kp_q ed, N)): thresholds, band and product
    x1_gain: "SatConstProduct"  #: x1 = sat(rhu(ki_q e, N))


@dataclass(frozen=True)
class IMPlan:
    """Integration module: u = (vd << u_shift) + u_offset, v = u + r(n-1), r = sat(v, vmin,
    vmax).

    ``u`` is the TS-FIM output in physical units on r's grid (docs/fuzzypi.md, "A general
    system"): the identity (``u_shift = u_offset = 0``, ``u = vd``) for the paper's machine,
    whose output has centre 0 and scale 1.
    """

    n: int
    g_bits: int      #: G = Fr + ceil(log2(ceil(vmax - vmin))) + 1, at least Fr + 1
    vmin_q: int      #: units 2^-Fr (Fr = r.frac_bits, N for the paper's machine)
    vmax_q: int
    vd: Q
    v: Q             #: v = u + r(n-1)
    r: Q             #: r [sG.Fr]
    u_shift: int = 0     #: u = (vd << u_shift) + u_offset, units 2^-Fr
    u_offset: int = 0

    @property
    def u(self) -> Q:
        """Format of u (``vd`` itself for the identity)."""
        if not (self.u_shift or self.u_offset):
            return self.vd
        return Q.for_range((self.vd.min_int << self.u_shift) + self.u_offset,
                           (self.vd.max_int << self.u_shift) + self.u_offset,
                           self.r.frac_bits, signed=True)


@dataclass(frozen=True)
class ChannelIMPlan:
    """The IM of C time-multiplexed controllers (``--channels C``), each with its own
    saturation limits (``[[fuzzypi.channels]]``, docs/fuzzypi.md): one IM in formats that hold
    every channel's, and the table of the channels' limits, quantised as each channel's own
    :class:`IMPlan` quantises them (:func:`im_plan`).

    ``im`` is the one channel's :class:`IMPlan` itself when every channel has the same limits
    (``uniform``: no table in the hardware); otherwise its ``r`` and ``v`` hold every channel's
    and its ``vmin_q``, ``vmax_q`` are the lowest and highest of the table.
    """

    im: IMPlan
    vmin_q: tuple    #: per channel, units 2^-Fr
    vmax_q: tuple

    @property
    def channels(self) -> int:
        return len(self.vmin_q)

    @property
    def uniform(self) -> bool:
        """Every channel has the same limits (the hardware then has constants, no table)."""
        return len(set(zip(self.vmin_q, self.vmax_q))) == 1


def channel_im_plan(ims) -> ChannelIMPlan:
    """The :class:`ChannelIMPlan` of the channels' own :class:`IMPlan` ``ims`` (channel 0
    first). They must differ in their limits (and the widths these need) only: ValueError
    otherwise."""
    ims = tuple(ims)
    if not ims or not all(isinstance(p, IMPlan) for p in ims):
        raise TypeError(f"ims must be a non-empty sequence of IMPlan, not {ims!r}")
    first = ims[0]
    for c, p in enumerate(ims):
        same = (p.n, p.vd, p.u_shift, p.u_offset, p.r.frac_bits, p.r.signed)
        if same != (first.n, first.vd, first.u_shift, first.u_offset, first.r.frac_bits,
                    first.r.signed):
            raise ValueError(f"channel {c}: its IM differs from channel 0's in more than its "
                             f"limits (n, vd, u or r's fraction)")
    vmin = tuple(p.vmin_q for p in ims)
    vmax = tuple(p.vmax_q for p in ims)
    if all(p == first for p in ims):
        return ChannelIMPlan(im=first, vmin_q=vmin, vmax_q=vmax)
    fr = first.r.frac_bits
    r = Q.for_range(min(p.r.min_int for p in ims), max(p.r.max_int for p in ims), fr,
                    signed=True)
    v = Q.for_range(min(p.v.min_int for p in ims), max(p.v.max_int for p in ims), fr,
                    signed=True)
    im = IMPlan(n=first.n, g_bits=r.width, vmin_q=min(vmin), vmax_q=max(vmax), vd=first.vd,
                v=v, r=r, u_shift=first.u_shift, u_offset=first.u_offset)
    return ChannelIMPlan(im=im, vmin_q=vmin, vmax_q=vmax)


@dataclass(frozen=True)
class GeneralControllerPlan:
    """The plan of a Fuzzy-PI controller around a general system with two inputs and one
    output (docs/fuzzypi.md, "A general system"): the system's plan and the IPM and IM.

    Built by :func:`golden.general.plan.make_system_plan`; ``ipm`` and ``im`` are the paper's modules with the
    inputs' scales in the gains' shifts and the output's scale in ``im.u_shift``,
    ``im.u_offset``.
    """

    system: object = field(repr=False)     #: the golden.general.system.FuzzySystem
    tsfim: object                          #: its golden.general.plan.GeneralPlan
    ipm: IPMPlan
    im: IMPlan

    @property
    def n(self):
        return self.system.n

    @property
    def t(self):
        return self.system.t

    def summary(self) -> dict:
        """Formats of the IPM and IM signals, for reports and generated-file headers."""
        return {"y": str(self.ipm.y), "e": str(self.ipm.e), "ed": str(self.ipm.ed),
                "kp_q": self.ipm.kp_q, "ki_q": self.ipm.ki_q,
                "x0_shift": self.ipm.x0_gain.shift, "x1_shift": self.ipm.x1_gain.shift,
                "r": str(self.im.r), "vmin_q": self.im.vmin_q, "vmax_q": self.im.vmax_q,
                "u_shift": self.im.u_shift, "u_offset": self.im.u_offset}


@dataclass(frozen=True)
class AdderTreePlan:
    """A balanced adder tree ``total = sum_j term_j`` (the NM and DM trees), node by node.

    Terms are added pairwise, level by level (an odd term is carried to the next level); every
    node has the narrowest format holding the exact range of the terms below it, signed when
    any term is signed.
    """

    bounds: tuple    #: exact integer range (lo, hi) of each term
    terms: tuple     #: format of each term (signed when its lo < 0)
    levels: tuple    #: per level, the formats of the nodes built there, left to right
    total: Q         #: format of the sum

    @property
    def depth(self) -> int:
        """Adder levels, ceil(log2 terms)."""
        return len(self.levels)


def adder_tree_plan(bounds, *, frac_bits: int = 0) -> AdderTreePlan:
    """The :class:`AdderTreePlan` of terms with integer ranges ``bounds`` (units 2^-frac_bits)."""
    checked = []
    for j, pair in enumerate(bounds):
        try:
            lo, hi = (int(v) for v in pair)
        except (TypeError, ValueError):
            raise TypeError(f"bounds[{j}] must be a pair of integers, not {pair!r}") from None
        if lo > hi:
            raise ValueError(f"bounds[{j}] must have lo <= hi, not {pair!r}")
        checked.append((lo, hi))
    if not checked:
        raise ValueError("bounds must hold at least one term")
    signed = any(lo < 0 for lo, _ in checked)
    terms = tuple(Q.for_range(lo, hi, frac_bits) for lo, hi in checked)
    level, levels = list(checked), []
    while len(level) > 1:
        nxt = [(a[0] + b[0], a[1] + b[1]) for a, b in zip(level[0::2], level[1::2])]
        levels.append(tuple(Q.for_range(lo, hi, frac_bits, signed=signed) for lo, hi in nxt))
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    total = Q.for_range(sum(b[0] for b in checked), sum(b[1] for b in checked), frac_bits,
                        signed=signed)
    return AdderTreePlan(tuple(checked), terms, tuple(levels), total)


@dataclass(frozen=True, kw_only=True)
class SatConstProduct:
    """Plan of ``sat(rhu(k·v, s), lo, hi)`` for an integer ``v`` in ``[v_min, v_max]`` (the IPM
    gains, docs/numerics.md §IPM, built by ``hdl_gen.ipm`` from comparisons and shift-add).

    The result is monotone in ``v`` (``k >= 0``), so it equals ``hi`` from ``v_hi`` up and ``lo``
    from ``v_lo`` down; only the band ``v_lo < v < v_hi`` needs the product, and the band fits
    in ``band_width`` bits. ``v_hi`` / ``v_lo`` are ``None`` when the bound is never reached.

    Parameters
    ----------
    k : int
        Constant factor, ``k >= 0``.
    shift : int
        Round-half-up shift ``s >= 0``.
    v_min, v_max : int
        Range of the variable factor; must contain 0.
    lo, hi : int
        Saturation bounds, ``lo < 0 < hi``.

    Attributes
    ----------
    v_lo, v_hi : int or None
        Thresholds: the result is ``lo`` for ``v <= v_lo`` and ``hi`` for ``v >= v_hi``.
    band_min, band_max, band_width : int
        The unsaturated inputs and the signed width that holds them.
    tz : int
        Trailing zero bits of ``k`` (a shift of the product, no logic).
    band : Q
        Format of the band input, ``[s(band_width).0]`` (raw integer).
    product : Q
        Format of ``(k >> tz) * band``, raw integer (the shift-add network's output).
    """

    k: int
    shift: int
    v_min: int
    v_max: int
    lo: int
    hi: int
    v_lo: int | None = field(init=False)
    v_hi: int | None = field(init=False)
    band_min: int = field(init=False)
    band_max: int = field(init=False)
    band_width: int = field(init=False)
    tz: int = field(init=False)
    band: Q = field(init=False)
    product: Q = field(init=False)

    def __post_init__(self):
        for name in ("k", "shift", "v_min", "v_max", "lo", "hi"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"{name} must be an int, not {value!r}")
        k, shift, v_min, v_max, lo, hi = self.k, self.shift, self.v_min, self.v_max, self.lo, \
            self.hi
        if k < 0:
            raise ValueError(f"k must be non-negative, not {k}")
        if shift < 0:
            raise ValueError(f"shift must be non-negative, not {shift}")
        if not v_min <= 0 <= v_max:
            raise ValueError(f"the range [v_min, v_max] must contain 0, not [{v_min}, {v_max}]")
        if not lo < 0 < hi:
            raise ValueError(f"the bounds must satisfy lo < 0 < hi, not lo={lo}, hi={hi}")
        half = (1 << (shift - 1)) if shift > 0 else 0
        v_hi = v_lo = None
        if k:
            # rhu(k v, s) >= hi  <=>  k v + half >= hi 2^s
            cand = -(-((hi << shift) - half) // k)
            if cand <= v_max:
                v_hi = max(cand, v_min)
            # rhu(k v, s) <= lo  <=>  k v <= (lo + 1) 2^s - half - 1
            cand = (((lo + 1) << shift) - half - 1) // k
            if cand >= v_min:
                v_lo = min(cand, v_max)
        band_min = v_min if v_lo is None else v_lo + 1
        band_max = v_max if v_hi is None else v_hi - 1
        for v in {band_min, band_max, 0}:
            assert lo < rhu(k * v, shift) < hi, (k, shift, v)
        assert v_hi is None or rhu(k * v_hi, shift) >= hi
        assert v_lo is None or rhu(k * v_lo, shift) <= lo
        set_ = lambda name, value: object.__setattr__(self, name, value)
        set_("v_lo", v_lo)
        set_("v_hi", v_hi)
        set_("band_min", band_min)
        set_("band_max", band_max)
        set_("band_width", bits_for_range(band_min, band_max, signed=True))
        tz = (k & -k).bit_length() - 1 if k else 0
        set_("tz", tz)
        set_("band", Q.for_range(band_min, band_max, 0, signed=True))
        odd = k >> tz
        set_("product", Q.for_range(odd * band_min, odd * band_max, 0, signed=True))

    @property
    def needs_product(self):
        """False when the band is ``{0}`` (or k = 0): then the result needs no adder at all."""
        return self.k != 0 and self.band_min < self.band_max


def _ramp_exact(direction, lo, hi, fm, *, n, t, f) -> bool:
    """True when the ramp's degree mu 2^fm = delta 2^(fm+T-F) / w is an integer at every input
    X strictly inside the ramp (outside it saturates to 0 or 1, exact anyway).

    delta is linear in X with step 2^(F-N), so it is enough that w divides the value at the
    first inner X and, when there are two or more inner inputs, the step.
    """
    w = hi - lo
    scale = 1 << (fm + t - f)
    a, b, step = lo << (f - t), hi << (f - t), 1 << (f - n)
    first = max(a // step + 1, -(1 << n))               # inner X: a < X step < b
    last = min(-(-b // step) - 1, (1 << n) - 1)
    if first > last:
        return True
    d0 = b - first * step if direction == "fall" else first * step - a
    return (d0 * scale) % w == 0 and (first == last or (step * scale) % w == 0)


def _ramp(direction, lo, hi, *, n, t, f, x: Q, mu: Q):
    w = hi - lo
    fm = mu.frac_bits
    # k = ceil(2^(e+g) / w) with g large enough that rhu(delta*k, g) equals the exact
    # round-half-up of delta * 2^e / w for every delta in [0, w * 2^(F-T)] (docs/numerics.md)
    g = f - t + 2 * w.bit_length() + 1
    k = -((-1 << (fm + t - f + g)) // w)
    if direction == "fall":
        dmin = hi * (1 << (f - t)) - x.max_int * (1 << (f - n))
        dmax = hi * (1 << (f - t)) - x.min_int * (1 << (f - n))
    else:
        dmin = x.min_int * (1 << (f - n)) - lo * (1 << (f - t))
        dmax = x.max_int * (1 << (f - n)) - lo * (1 << (f - t))
    delta = Q.for_range(dmin, dmax, f, signed=True)
    product = Q.for_range(dmin * k, dmax * k, fm + g, signed=True)
    rounded = Q(product.width - g + 1 - fm, fm, True)         # rhu(v, g) of a signed v
    return RampPlan(direction, lo, hi, k, g, delta, product, mu, rounded)


def _ceil_log2(v: float) -> int:
    """ceil(log2(ceil(v))) for v > 0, 0 for v <= 1."""
    c = math.ceil(v)
    return 0 if c <= 1 else (c - 1).bit_length()


def gain_constant(k_q: int, shift: int):
    """``(k, s)`` with ``k·v·2^-s = k_q·v·2^-shift`` exactly and ``s >= 0``."""
    return (k_q, shift) if shift >= 0 else (k_q << -shift, 0)


def ipm_plan(*, n: int, kp: float, ki: float, ymax: float,
             x_exponents=(0, 0)) -> IPMPlan:
    """The :class:`IPMPlan` of gains ``kp``, ``ki`` and sensor range ``ymax`` at N = ``n``.

    ``x_exponents`` = (e0, e1): the TS-FIM's inputs 0 and 1 have the scales 2^e0, 2^e1 (centre
    0; docs/fuzzypi.md, "A general system"), and the quantised gains are divided by them
    exactly, in the shift: X0 = sat(rhu(kp_q·ED, N + e0)), X1 = sat(rhu(ki_q·E, N + e1))
    (a negative shift is a left shift of the constant). The paper's machine: (0, 0).
    """
    m = n + _ceil_log2(ymax) + 1
    y = Q(m - n, n, True)
    e = Q.for_range(y.min_int - y.max_int, y.max_int - y.min_int, n, signed=True)
    ed = Q.for_range(e.min_int - e.max_int, e.max_int - e.min_int, n, signed=True)
    big = Q(40, n, False)
    kp_q = quantise_coefficient(kp, n, big)
    ki_q = quantise_coefficient(ki, n, big)
    x = Q(1, n, True)
    k0, s0 = gain_constant(kp_q, n + x_exponents[0])
    k1, s1 = gain_constant(ki_q, n + x_exponents[1])
    x0_gain = SatConstProduct(k=k0, shift=s0, v_min=ed.min_int, v_max=ed.max_int,
                              lo=x.min_int, hi=x.max_int)
    x1_gain = SatConstProduct(k=k1, shift=s1, v_min=e.min_int, v_max=e.max_int,
                              lo=x.min_int, hi=x.max_int)
    return IPMPlan(n=n, m=m, y=y, e=e, ed=ed, kp_q=kp_q, ki_q=ki_q,
                   kp=Q.for_range(0, kp_q, n, signed=False),
                   ki=Q.for_range(0, ki_q, n, signed=False), x=x, x0_gain=x0_gain,
                   x1_gain=x1_gain)


def im_plan(*, n: int, vmin: float, vmax: float, frac_bits: int | None = None,
            u_shift: int = 0, u_offset: int = 0) -> IMPlan:
    """The :class:`IMPlan` of the limits ``vmin``, ``vmax`` for a TS-FIM output [s1.N].

    ``frac_bits`` (default N) are r's fractional bits Fr; ``u = (VD << u_shift) + u_offset``
    is the TS-FIM output on r's grid (the identity by default: the paper's machine).
    """
    fr = n if frac_bits is None else frac_bits
    g_bits = max(fr + 1, fr + _ceil_log2(vmax - vmin) + 1)
    big = Q(20, fr, True)
    vmin_q = quantise_coefficient(vmin, fr, big)
    vmax_q = quantise_coefficient(vmax, fr, big)
    r = Q(g_bits - fr, fr, True)
    if not (r.holds(vmin_q) and r.holds(vmax_q)):
        # the paper's G is a starting point; widen when the quantised limits do not fit
        r = Q.for_range(min(vmin_q, r.min_int), max(vmax_q, r.max_int), fr, signed=True)
    vd = Q(1, n, True)
    u_lo, u_hi = (vd.min_int << u_shift) + u_offset, (vd.max_int << u_shift) + u_offset
    v = Q.for_range(u_lo + vmin_q, u_hi + vmax_q, fr, signed=True)
    return IMPlan(n=n, g_bits=r.width, vmin_q=vmin_q, vmax_q=vmax_q, vd=vd, v=v, r=r,
                  u_shift=u_shift, u_offset=u_offset)


#: Allowed range of the guard-bit limits of :func:`golden.general.plan.make_general_plan`.
GUARD_RANGE = (0, 16)
