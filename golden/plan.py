"""The width plan: every integer constant and every fixed-point format of the datapath.

The plan is derived from a :class:`~golden.spec.ControllerSpec` by interval analysis over the
actual constants (SPEC §4), so no intermediate can overflow. It is the one contract shared by the
golden model (``golden.tsfim``, ``golden.fuzzypi``) and the Amaranth generator (``hdl_gen``): both
read the formats and the quantised constants from here, and each does its own arithmetic, as
written in ``docs/numerics.md``.

Stage names and the integer each one holds (units are 2^-frac_bits of the stage's format):

======  =================================================================  =====================
stage   integer                                                            format
======  =================================================================  =====================
x       X0, X1 (inputs of the TS-FIM)                                      ``x``  [sV.N]
mu      membership degrees, 0..2^N                                         ``mu`` [u(N+1).N]
o       rule strengths O_g = min(mu0_l, mu1_k)                             ``o``  [u(N+1).N]
z       consequents Z_g = rhu(Aq X0 + Bq X1 + Cq 2^N, z_shift)             ``rules[g].z``
wm      a_g = O_g Z_g                                                      ``rules[g].wm``
num     A = sum a_g                                                        ``num``
den     B = sum O_g                                                        ``den``
vd      output of the TS-FIM                                               ``vd`` [sV.N]
======  =================================================================  =====================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .formats import Q
from .spec import ControllerSpec
from .validate import check_int

__all__ = ["Z_GUARD_BITS", "COEF_GUARD_BITS", "MU_GUARD_BITS", "RampPlan", "MFPlan", "RulePlan",
           "TSFIMPlan", "IPMPlan", "IMPlan",
           "ControllerPlan", "GUARD_RANGE", "make_plan", "quantise_coefficient"]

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


def _rhu_div(num: int, den: int) -> int:
    """floor(num / den + 1/2) for integers, den > 0: round half up of an exact rational."""
    return (2 * num + den) // (2 * den)


def quantise_coefficient(value: float, frac_bits: int, fmt: Q) -> int:
    """Round half up a real constant to ``frac_bits`` and saturate it to ``fmt`` (exact).

    Plan constants only: the float is turned into an exact rational first.
    """
    num, den = float(value).as_integer_ratio()
    k = _rhu_div(num << frac_bits, den)
    return max(fmt.min_int, min(fmt.max_int, k))


def _trailing_zeros(k: int) -> int:
    return (k & -k).bit_length() - 1 if k else math.inf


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

    @property
    def exact(self) -> bool:
        """True when k is the exact slope (a power of two divides it out)."""
        w = self.hi - self.lo
        e = self.k * w
        return e & (e - 1) == 0


@dataclass(frozen=True)
class MFPlan:
    """One membership function: kind, integer breakpoints (units 2^-T) and its ramps."""

    kind: str
    name: str
    points: tuple    #: breakpoints as integers, units 2^-T
    ramps: tuple     #: rt: (fall,), lt: (rise,), tri: (rise, fall)

    @property
    def mu(self) -> Q:
        """Format of the membership degree (the plan's ``mu``)."""
        return self.ramps[0].mu

    @property
    def split(self):
        """Centre m of a triangle (units 2^-T): rise for x < m, fall for x >= m."""
        return self.points[1] if self.kind == "tri" else None


@dataclass(frozen=True)
class RulePlan:
    """Rule g = l * F1 + k: quantised coefficients and the formats of z_g and a_g."""

    g: int
    l: int
    k: int
    aq: int          #: A_g, units 2^-cf (``TSFIMPlan.coef``)
    bq: int          #: B_g, units 2^-cf
    cq: int          #: C_g, units 2^-cf
    z: Q             #: Z_g = rhu(aq*X0 + bq*X1 + cq*2^N, z_shift), frac_bits = zf
    z_min: int
    z_max: int
    wm: Q            #: a_g = O_g * Z_g, frac_bits = M + zf


@dataclass(frozen=True)
class TSFIMPlan:
    """Formats and constants of the TS-FIM datapath (MFM, OM, OFM)."""

    n: int
    t: int
    f: int           #: common grid of the MF differences, F = max(N, T)
    f0: int
    f1: int
    x: Q             #: inputs x0, x1 [sV.N]
    mf_const: Q      #: breakpoint storage [sW.T], W = 2T + 1
    mu: Q            #: membership degrees [u(M+1).M], M = N + guard bits, 1.0 is exact
    o: Q             #: rule strengths, same as mu
    coef: Q          #: A, B, C storage [s(cf+1).cf], cf = N + guard bits
    mfs0: tuple
    mfs1: tuple
    rules: tuple
    z_tz: int        #: trailing zeros shared by every a*X + b*X + c*2^N (units 2^-(N+cf))
    z_shift: int     #: Z_g = rhu(zfull_g, z_shift), zfull in units 2^-(N+cf)
    zf: int          #: fractional bits of Z_g (= N + cf - z_shift)
    num: Q           #: A = sum a_g, frac_bits M + zf
    den: Q           #: B = sum O_g, frac_bits M
    vd: Q            #: output [sV.N]

    def mfs(self, i):
        return (self.mfs0, self.mfs1)[i]

    @property
    def num_frac_bits(self) -> int:
        return self.num.frac_bits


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


@dataclass(frozen=True)
class IMPlan:
    """Integration module: v = vd + r(n-1), r = sat(v, vmin, vmax)."""

    n: int
    g_bits: int      #: G = N + ceil(log2(ceil(vmax - vmin))) + 1, at least N + 1
    vmin_q: int      #: units 2^-N
    vmax_q: int
    vd: Q
    v: Q             #: v = vd + r(n-1)
    r: Q             #: r [sG.N]


@dataclass(frozen=True)
class ControllerPlan:
    """The whole plan of a Fuzzy-PI controller."""

    spec: ControllerSpec = field(repr=False)
    tsfim: TSFIMPlan
    ipm: IPMPlan
    im: IMPlan

    @property
    def n(self):
        return self.spec.n

    @property
    def t(self):
        return self.spec.t

    def summary(self) -> dict:
        """Formats of the main signals, for reports and generated-file headers."""
        ts = self.tsfim
        return {
            "N": ts.n, "T": ts.t, "F0": ts.f0, "F1": ts.f1,
            "x": str(ts.x), "mf_const": str(ts.mf_const), "mu": str(ts.mu), "o": str(ts.o),
            "coef": str(ts.coef), "zf": ts.zf, "z_shift": ts.z_shift,
            "z_max_width": max(r.z.width for r in ts.rules),
            "wm_max_width": max(r.wm.width for r in ts.rules),
            "num": str(ts.num), "den": str(ts.den), "vd": str(ts.vd),
            "y": str(self.ipm.y), "e": str(self.ipm.e), "ed": str(self.ipm.ed),
            "kp_q": self.ipm.kp_q, "ki_q": self.ipm.ki_q, "r": str(self.im.r),
            "vmin_q": self.im.vmin_q, "vmax_q": self.im.vmax_q,
        }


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


def _mu_frac_bits(spec, *, n, t, f, guard) -> int:
    """Fractional bits M of the membership degrees: the fewest M >= N at which every ramp of
    every input is exact, at most N + ``guard`` (docs/numerics.md, "Guard bits")."""
    sides = []
    for mf in spec.mfs0 + spec.mfs1:
        pts = [int(round(p * (1 << t))) for p in mf.points]
        if mf.kind == "rt":
            sides.append(("fall", pts[0], pts[1]))
        elif mf.kind == "lt":
            sides.append(("rise", pts[0], pts[1]))
        else:
            sides += [("rise", pts[0], pts[1]), ("fall", pts[1], pts[2])]
    for fm in range(n, n + guard):
        if all(_ramp_exact(d, lo, hi, fm, n=n, t=t, f=f) for d, lo, hi in sides):
            return fm
    return n + guard


def _coef_frac_bits(values, *, n, guard) -> int:
    """Fractional bits cf of the coefficients: the fewest cf >= N at which every coefficient is
    exact, at most N + ``guard`` (docs/numerics.md, "Guard bits")."""
    need = n
    for v in values:
        den = float(v).as_integer_ratio()[1]          # a power of two: floats are dyadic
        need = max(need, den.bit_length() - 1)
    return min(need, n + guard)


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
    return RampPlan(direction, lo, hi, k, g, delta, product, mu)


def _mf_plan(mf, *, n, t, f, x, mu):
    pts = tuple(int(round(p * (1 << t))) for p in mf.points)
    kw = dict(n=n, t=t, f=f, x=x, mu=mu)
    if mf.kind == "rt":
        ramps = (_ramp("fall", pts[0], pts[1], **kw),)
    elif mf.kind == "lt":
        ramps = (_ramp("rise", pts[0], pts[1], **kw),)
    else:
        ramps = (_ramp("rise", pts[0], pts[1], **kw), _ramp("fall", pts[1], pts[2], **kw))
    return MFPlan(mf.kind, mf.name, pts, ramps)


def _rhu_shift(v: int, s: int) -> int:
    return (v + (1 << (s - 1))) >> s if s > 0 else v


def _tsfim_plan(spec: ControllerSpec, *, coef_guard: int, mu_guard: int) -> TSFIMPlan:
    n, t = spec.n, spec.t
    f = max(n, t)
    x = Q(1, n, True)
    fm = _mu_frac_bits(spec, n=n, t=t, f=f, guard=mu_guard)
    mu = Q(1, fm, False)
    one = 1 << fm                   # largest membership degree (1.0)
    a, b, c = spec.coefficients()
    cf = _coef_frac_bits([v for m in (a, b, c) for v in m.reshape(-1)], n=n, guard=coef_guard)
    coef = Q(1, cf, True)
    mfs0 = tuple(_mf_plan(mf, n=n, t=t, f=f, x=x, mu=mu) for mf in spec.mfs0)
    mfs1 = tuple(_mf_plan(mf, n=n, t=t, f=f, x=x, mu=mu) for mf in spec.mfs1)
    quant = [[[quantise_coefficient(m[l, k], cf, coef) for k in range(spec.f1)]
              for l in range(spec.f0)] for m in (a, b, c)]
    # trailing zeros common to every zfull = aq*X0 + bq*X1 + (cq << N), units 2^-(N+cf)
    tz = cf
    for l in range(spec.f0):
        for k in range(spec.f1):
            tz = min(tz, _trailing_zeros(quant[0][l][k]), _trailing_zeros(quant[1][l][k]))
    zf = min(n + cf - tz, n + Z_GUARD_BITS)
    z_shift = n + cf - zf
    rules = []
    num_lo = num_hi = 0
    for l in range(spec.f0):
        for k in range(spec.f1):
            aq, bq, cq = quant[0][l][k], quant[1][l][k], quant[2][l][k]
            corners = [aq * x0 + bq * x1 + (cq << n)
                       for x0 in (x.min_int, x.max_int) for x1 in (x.min_int, x.max_int)]
            z_min = _rhu_shift(min(corners), z_shift)
            z_max = _rhu_shift(max(corners), z_shift)
            zq = Q.for_range(z_min, z_max, zf, signed=True)
            wm_lo = min(0, one * z_min)
            wm_hi = max(0, one * z_max)
            wm = Q.for_range(wm_lo, wm_hi, fm + zf, signed=True)
            num_lo += wm_lo
            num_hi += wm_hi
            rules.append(RulePlan(l * spec.f1 + k, l, k, aq, bq, cq, zq, z_min, z_max, wm))
    num = Q.for_range(num_lo, num_hi, fm + zf, signed=True)
    den = Q.for_range(0, spec.rules * one, fm, signed=False)
    return TSFIMPlan(n=n, t=t, f=f, f0=spec.f0, f1=spec.f1, x=x, mf_const=Q(t + 1, t, True),
                     mu=mu, o=mu, coef=coef, mfs0=mfs0, mfs1=mfs1, rules=tuple(rules),
                     z_tz=tz, z_shift=z_shift, zf=zf, num=num, den=den, vd=x)


def _ceil_log2(v: float) -> int:
    """ceil(log2(ceil(v))) for v > 0, 0 for v <= 1."""
    c = math.ceil(v)
    return 0 if c <= 1 else (c - 1).bit_length()


def _ipm_plan(spec: ControllerSpec) -> IPMPlan:
    n = spec.n
    m = n + _ceil_log2(spec.ymax) + 1
    y = Q(m - n, n, True)
    e = Q.for_range(y.min_int - y.max_int, y.max_int - y.min_int, n, signed=True)
    ed = Q.for_range(e.min_int - e.max_int, e.max_int - e.min_int, n, signed=True)
    big = Q(40, n, False)
    kp_q = quantise_coefficient(spec.kp, n, big)
    ki_q = quantise_coefficient(spec.ki, n, big)
    return IPMPlan(n=n, m=m, y=y, e=e, ed=ed, kp_q=kp_q, ki_q=ki_q,
                   kp=Q.for_range(0, kp_q, n, signed=False),
                   ki=Q.for_range(0, ki_q, n, signed=False), x=Q(1, n, True))


def _im_plan(spec: ControllerSpec) -> IMPlan:
    n = spec.n
    g_bits = max(n + 1, n + _ceil_log2(spec.vmax - spec.vmin) + 1)
    big = Q(20, n, True)
    vmin_q = quantise_coefficient(spec.vmin, n, big)
    vmax_q = quantise_coefficient(spec.vmax, n, big)
    r = Q(g_bits - n, n, True)
    if not (r.holds(vmin_q) and r.holds(vmax_q)):
        # the paper's G is a starting point; widen when the quantised limits do not fit
        r = Q.for_range(min(vmin_q, r.min_int), max(vmax_q, r.max_int), n, signed=True)
    vd = Q(1, n, True)
    v = Q.for_range(vd.min_int + vmin_q, vd.max_int + vmax_q, n, signed=True)
    return IMPlan(n=n, g_bits=r.width, vmin_q=vmin_q, vmax_q=vmax_q, vd=vd, v=v, r=r)


#: Allowed range of the guard-bit limits of :func:`make_plan`.
GUARD_RANGE = (0, 16)


def make_plan(spec: ControllerSpec, *, coef_guard_bits: int | None = None,
              mu_guard_bits: int | None = None) -> ControllerPlan:
    """Derive the width plan of ``spec``.

    ``coef_guard_bits`` and ``mu_guard_bits`` bound the guard bits of the coefficients and of
    the membership degrees (default :data:`COEF_GUARD_BITS`, :data:`MU_GUARD_BITS`); 0 gives
    the plain N-bit plan. Constants exact at N bits get no guard bits whatever the bound.
    """
    if not isinstance(spec, ControllerSpec):
        raise TypeError(f"spec must be a ControllerSpec, not {spec!r}")
    coef_guard = check_int("coef_guard_bits",
                           COEF_GUARD_BITS if coef_guard_bits is None else coef_guard_bits,
                           *GUARD_RANGE)
    mu_guard = check_int("mu_guard_bits", MU_GUARD_BITS if mu_guard_bits is None
                         else mu_guard_bits, *GUARD_RANGE)
    return ControllerPlan(spec=spec,
                          tsfim=_tsfim_plan(spec, coef_guard=coef_guard, mu_guard=mu_guard),
                          ipm=_ipm_plan(spec), im=_im_plan(spec))
