"""The width plan of a general Takagi-Sugeno system (docs/numerics.md): every constant and every
fixed-point format the golden model (:mod:`golden.general.model`) and the hardware
(``hdl_gen.general``) need, derived from a :class:`~golden.general.system.FuzzySystem`.

The plan is the only thing the two share. It reuses the shared pieces of :mod:`golden.plan`
(the ramp constants k and g of :class:`~golden.plan.RampPlan`, the guard-bit rule, the adder
trees) and :mod:`golden.formats` (:class:`~golden.formats.Q`).

Stage by stage (docs/numerics.md §2-§4; raw integers, units in brackets):

======  ==========================================================  ==========================
stage   integer                                                     where in the plan
======  ==========================================================  ==========================
x_i     raw input R_i, [-2^N, 2^N - 1] (units 2^-N of the scale)    ``x``, ``inputs[i].scale``
mu      degree of MF j of input i, 0..2^M                           ``inputs[i].mfs[j]``, ``mu``
s       rule strength s_r, exact (units 2^-s_frac, M or p·M)        ``rules[r]``
o       O_r = (s_r·W_r) << shift_r, exact, 0..2^So                  ``rules[r]``, ``o``
z       Z_or = rhu(sum_i Aq_ori R_i + Cq_or 2^N, z_shift)           ``outputs[o].terms[.].z``
wm      O_r Z_or (exact)                                            ``outputs[o].terms[.].wm``
num     NUM_o = sum over the rules of o of O_r Z_or (exact)         ``outputs[o].num``
den     DEN_o = sum over the rules of o of O_r (exact)              ``outputs[o].den``
vd      VD_o, [-2^N, 2^N - 1] (units 2^-N of the output's scale)    ``vd``, ``outputs[o].scale``
======  ==========================================================  ==========================
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from fractions import Fraction

from ..formats import Q
from ..quantise import rhu, rhu_exact
from ..plan import (COEF_GUARD_BITS, GUARD_RANGE, MU_GUARD_BITS, Z_GUARD_BITS, AdderTreePlan,
                    GeneralControllerPlan, RampPlan, _ramp, _ramp_exact, adder_tree_plan,
                    im_plan, ipm_plan)
from ..spec import N_RANGE, T_RANGE, SpecWarning
from ..validate import check_int
from .scaling import Scale, input_scale, output_scales
from .system import FuzzySystem

__all__ = ["StepPlan", "GeneralMFPlan", "InputPlan", "RulePlan", "TermPlan", "OutputPlan",
           "GeneralPlan", "make_general_plan", "fuzzypi_violation", "make_system_plan",
           "make_channel_plans"]


def _tz(v: int) -> float:
    return (v & -v).bit_length() - 1 if v else math.inf


def _dyadic_bits(v: Fraction) -> int:
    """The fewest fractional bits at which ``v`` (a dyadic rational) is exact."""
    den = v.denominator
    if den & (den - 1):
        raise ValueError(f"{v} is not a dyadic rational")
    return den.bit_length() - 1


@dataclass(frozen=True)
class StepPlan:
    """A vertical edge of a piecewise MF (equal neighbouring points, LO = HI; MATLAB's
    trimf/trapmf), docs/numerics.md §2:

    ``rise``: mu = 2^M if X·2^(F-N) >= LO·2^(F-T) else 0 (1 from the point on);
    ``fall``: mu = 2^M if X·2^(F-N) <= HI·2^(F-T) else 0 (1 up to the point).
    """

    direction: str   #: "rise" or "fall"
    lo: int          #: the point, units 2^-T (lo == hi)
    hi: int
    mu: Q            #: format of the value, [u(M+1).M]

    @property
    def exact(self) -> bool:
        return True


@dataclass(frozen=True)
class GeneralMFPlan:
    """One MF of one input.

    Piecewise kinds (``points`` the integer breakpoints, units 2^-T after the input's scaling):
    the degree is the min of its sides, each a :class:`golden.plan.RampPlan` (the ramp of
    docs/numerics.md §MFM, same k, g) or, for a vertical edge, a :class:`StepPlan`:

    - ``rt`` (c, d): ``sides = (fall(c, d),)``;  ``lt`` (e, f): ``(rise(e, f),)``;
    - ``tri`` (a, m, b): ``(rise(a, m), fall(m, b))``, mu = min of the two;
    - ``trap`` (a, b, c, d): ``(rise(a, b), fall(c, d))``, mu = min of the two.

    Smooth kinds: ``sides == ()`` and ``table`` is the
    ``golden.general.smooth.TablePlan`` of docs/numerics.md §2.1 (``points == ()``).
    """

    kind: str
    name: str
    points: tuple    #: breakpoints, integers in units 2^-T (|P| < 2^(2T))
    sides: tuple     #: RampPlan / StepPlan, see above
    table: object = None   #: smooth kinds: golden.general.smooth.TablePlan

    @property
    def ramps(self) -> tuple:
        """The sides that are ramps (not steps)."""
        return tuple(s for s in self.sides if isinstance(s, RampPlan))


@dataclass(frozen=True)
class InputPlan:
    """One input: its port scale (x = center + scale·R·2^-N) and its MFs (possibly none)."""

    name: str
    lo: float        #: declared physical range
    hi: float
    scale: Scale
    mfs: tuple       #: GeneralMFPlan per MF, in declaration order


@dataclass(frozen=True)
class RulePlan:
    """The strength of one rule (docs/numerics.md §3), exact: no rounding anywhere.

    ``antecedents``: ((input, mf, negated), ...) in increasing input order, don't-cares left
    out; a negated degree is 2^M - mu. With none, s = 2^M.
    ``op``: ``min`` (``and`` with the min t-norm), ``prod`` (``and`` with the product t-norm:
    s = t_1·t_2···t_p, exact at p·M fractional bits) or ``max`` (``or``).
    ``s_frac``: the fractional bits of s (M, or p·M for a ``prod`` rule with p >= 1
    antecedents).
    ``weight_q``: W = rhu_exact(w·2^Mw) at ``w_bits`` = Mw fractional bits (Mw the fewest
    bits at which w is exact, at most N + G_mu: only then rounded, with a warning); None for
    w = 1 (W = 1, Mw = 0).
    O = (s·W) << ``shift``, units 2^-So: ``shift`` = So - s_frac - Mw aligns every rule's
    exact product to the plan's So.
    """

    index: int
    antecedents: tuple
    op: str
    weight: float
    weight_q: int | None
    products: tuple  #: prod: format of t_1···t_j, j = 2..p ([u(jM+1).jM])
    weighted: Q | None   #: format of s·W, frac_bits s_frac + Mw (None without a weight)
    o: Q             #: format of O, [u(So+1).So]
    o_max: int       #: largest O, units 2^-So: 2^So, or W·2^(So - Mw) with a weight
    w_bits: int | None = None   #: Mw (None for w = 1)
    s_frac: int = 0  #: fractional bits of s
    shift: int = 0   #: So - s_frac - Mw

    @property
    def inputs(self) -> tuple:
        """The inputs the rule reads, increasing."""
        return tuple(i for i, _, _ in self.antecedents)

    @property
    def connective(self) -> str:
        """``and`` (min or prod) or ``or`` (max)."""
        return "or" if self.op == "max" else "and"

    @property
    def negated(self) -> tuple:
        """One bool per antecedent of :attr:`antecedents`."""
        return tuple(neg for _, _, neg in self.antecedents)


@dataclass(frozen=True)
class TermPlan:
    """Rule ``rule``'s consequent for one output (docs/numerics.md §4):
    Z = rhu(sum_i aq[i]·R_i + cq·2^N, z_shift), WM = O·Z."""

    rule: int
    a: tuple         #: exact A'_i (Fraction), output units per input unit
    c: Fraction      #: exact C'
    aq: tuple        #: Aq_i = rhu_exact(A'_i 2^cf), one per input (0 where unused)
    cq: int          #: Cq = rhu_exact(C' 2^cf)
    zfull: Q         #: format of sum_i aq_i R_i + cq 2^N, frac_bits N + cf
    z_min: int       #: exact range of Z over the full raw input box
    z_max: int
    z: Q             #: format of Z, frac_bits zf
    wm_min: int      #: exact range of O·Z, 0 <= O <= o_max
    wm_max: int
    wm: Q            #: format of O·Z, frac_bits So + zf


@dataclass(frozen=True)
class OutputPlan:
    """One output: its port scale (y = center + scale·VD·2^-N), its rules' consequents and the
    formats of the sums and of the quotient (docs/numerics.md §4).

    ``wtaver``: VD = sat(rhu(NUM·2^N / (DEN·2^zf))) (``golden.quotient.fixed_quotient``);
    ``wtsum``: VD = sat(rhu(NUM, So + zf - N) - D); DEN = 0: VD = ``mid``.
    """

    name: str
    lo: float        #: declared physical range
    hi: float
    scale: Scale
    defuzz: str
    rules: tuple     #: indices of the rules that drive this output, increasing
    terms: tuple     #: TermPlan per rule of ``rules``
    zf: int          #: fractional bits of Z
    z_shift: int     #: N + cf - zf
    num: Q           #: NUM, frac_bits So + zf
    den: Q           #: DEN, frac_bits So, unsigned
    num_tree: AdderTreePlan | None    #: None when no rule drives the output
    den_tree: AdderTreePlan | None
    d: int | None    #: wtsum: D = c_y 2^N / s_y (None for wtaver)
    wtsum_shift: int | None   #: wtsum: So + zf - N
    mid: int         #: VD when DEN = 0: the middle of the declared range, rounded half up
    den_shared: bool  #: every rule drives every output: one DEN for all outputs
    error: float     #: largest |Aq·2^-cf - A'|, |Cq·2^-cf - C'| (0 when exact), output units


@dataclass(frozen=True)
class GeneralPlan:
    """The plan of a general system (docs/numerics.md); built by :func:`make_general_plan`.

    Constants: ``n`` (N), ``t`` (T), ``f`` = max(N, T), ``k`` inputs, ``m`` (M, the fractional
    bits of every degree), ``so`` (So, the fractional bits of every weighted strength O_r and
    of DEN: the most any rule's exact s·W needs; So = M for the min t-norm without weights),
    ``cf`` (the coefficients' fractional bits).
    Formats: ``x`` = ``vd`` = [s(N+1).N], ``mu`` = [u(M+1).M], ``o`` = [u(So+1).So],
    ``mf_const`` = [s(2T+1).T] (breakpoints), ``coef`` (every Aq and Cq).
    Per input an :class:`InputPlan`, per rule a :class:`RulePlan`, per output an
    :class:`OutputPlan`.
    """

    system: FuzzySystem = field(repr=False, compare=False)
    n: int
    t: int
    f: int
    k: int
    m: int
    so: int
    cf: int
    tnorm: str
    defuzz: str
    x: Q
    vd: Q
    mu: Q
    o: Q
    mf_const: Q
    coef: Q
    inputs: tuple
    rules: tuple
    outputs: tuple
    den_shared: bool
    #: the formats of a retunable core (golden.general.tunable.TunableFormats), or None: the
    #: formats of the constants of this system (the ``none`` machine)
    tunable: object = None

    @property
    def M(self) -> int:          # noqa: N802 (the contract's name)
        return self.m

    @property
    def So(self) -> int:         # noqa: N802 (the contract's name)
        return self.so

    def to_dict(self) -> dict:
        """The port scaling and the main formats, for the JSON sidecar."""
        return {
            "N": self.n, "T": self.t, "M": self.m, "So": self.so, "cf": self.cf,
            "tnorm": self.tnorm,
            "defuzz": self.defuzz, "x": str(self.x), "mu": str(self.mu),
            "inputs": [{"name": i.name, "port": f"x{j}", "lo": i.lo, "hi": i.hi,
                        "center": i.scale.center, "scale": i.scale.scale}
                       for j, i in enumerate(self.inputs)],
            "outputs": [{"name": o.name,
                         "port": "vd" if len(self.outputs) == 1 else f"vd_{o.name}",
                         "lo": o.lo, "hi": o.hi, "center": o.scale.center,
                         "scale": o.scale.scale, "zf": o.zf, "num": str(o.num),
                         "den": str(o.den), "mid": o.mid} for o in self.outputs],
        }


def _points(system, i, j, scale: Scale, t: int, round_breakpoints: bool, changes: list):
    inp = system.inputs[i]
    mf = inp.mfs[j]
    out = []
    for p in mf.params:
        v = scale.units(p, t)
        if v.denominator != 1:
            if not round_breakpoints:
                need = t + _dyadic_bits(v)
                raise ValueError(
                    f"input {inp.name!r}, MF {mf.name!r}: point {p!r} is not on the 2^-T grid "
                    f"after scaling (center {scale.center}, scale {scale.scale}) at T = {t}; "
                    f"it needs T = {need}"
                    + ("" if need <= T_RANGE[1] else f" (T is at most {T_RANGE[1]})"))
            q = rhu_exact(v)
            changes.append((abs(q - v) * Fraction(scale.scale) / (1 << t), inp.name, mf.name, p))
            v = Fraction(q)
        v = int(v)
        if not abs(v) < 1 << (2 * t):
            raise ValueError(f"input {inp.name!r}, MF {mf.name!r}: point {p!r} maps to "
                             f"{v}·2^-{t}, outside the breakpoint format [s{2 * t + 1}.{t}] "
                             f"(|P| < 2^{2 * t})")
        out.append(v)
    return tuple(out)


def _sides(kind, pts):
    """(direction, lo, hi) of each side of a piecewise MF."""
    if kind == "rt":
        return (("fall", pts[0], pts[1]),)
    if kind == "lt":
        return (("rise", pts[0], pts[1]),)
    if kind == "tri":
        return (("rise", pts[0], pts[1]), ("fall", pts[1], pts[2]))
    return (("rise", pts[0], pts[1]), ("fall", pts[2], pts[3]))


def _tun_ramp(direction, lo, hi, tunable, *, x: Q, mu: Q) -> RampPlan:
    """A ramp of a ``--tunable all`` core: g = the core's G (the largest any breakpoints
    need, so rhu(delta·k, G) is the exact ramp rounded half up, as golden.plan._ramp's), k =
    ceil(2^(M+T-F+G) / w) (the slope field's value), and the formats of delta and of the
    product sized for any breakpoint field and any slope field."""
    n, t, f, g = tunable.n, tunable.t, tunable.f, tunable.g
    fm = mu.frac_bits
    k = -((-1 << (fm + t - f + g)) // (hi - lo))
    plo, phi = tunable.point_range
    if direction == "fall":
        dmin = plo * (1 << (f - t)) - x.max_int * (1 << (f - n))
        dmax = phi * (1 << (f - t)) - x.min_int * (1 << (f - n))
    else:
        dmin = x.min_int * (1 << (f - n)) - phi * (1 << (f - t))
        dmax = x.max_int * (1 << (f - n)) - plo * (1 << (f - t))
    delta = Q.for_range(dmin, dmax, f, signed=True)
    kmax = tunable.k_max
    product = Q.for_range(min(0, dmin * kmax), max(0, dmax * kmax), fm + g, signed=True)
    rounded = Q(product.width - g + 1 - fm, fm, True)
    return RampPlan(direction, lo, hi, k, g, delta, product, mu, rounded)


def _mu_bits(sides, *, n, t, f, guard) -> int:
    ramps = [s for s in sides if s[1] != s[2]]
    for fm in range(n, n + guard):
        if all(_ramp_exact(d, lo, hi, fm, n=n, t=t, f=f) for d, lo, hi in ramps):
            return fm
    return n + guard


def _exact(v) -> Fraction:
    return Fraction(float(v))


def _input_plans(system, *, n, t, f, x, in_scales, round_breakpoints, mu_guard, tunable,
                 where):
    """The inputs' plans (their MFs' ramps, steps and tables) and M, the degrees' bits
    (``tunable`` with breakpoint fields: every ramp sized for any breakpoints)."""
    changes = []
    points = {}
    all_sides = []
    smooth_mfs = []
    for i, inp in enumerate(system.inputs):
        for j, mf in enumerate(inp.mfs):
            if mf.piecewise:
                pts = _points(system, i, j, in_scales[i], t, round_breakpoints, changes)
                points[i, j] = pts
                all_sides += _sides(mf.kind, pts)
            else:
                smooth_mfs.append((i, j))
    if changes:
        big = max(changes, key=lambda c: c[0])
        warnings.warn(f"{where}{len(changes)} breakpoint(s) rounded to the 2^-{t} grid after "
                      f"scaling; the largest change is {float(big[0]):.6g} (input "
                      f"{big[1]!r}, MF {big[2]!r}, point {big[3]!r})", SpecWarning,
                      stacklevel=3)
    # M: the fewest bits >= N at which every ramp value is exact, at most N + guard; table
    # samples are never exact, so smooth MFs take all of them (docs/numerics.md §2.1). Weights and
    # products do not widen M: they are exact at So bits (§3)
    m = _mu_bits(all_sides, n=n, t=t, f=f, guard=mu_guard)
    tun_mf = tunable is not None and tunable.m is not None
    if tun_mf:                      # --tunable all: any breakpoints, so any ramp
        m = tunable.m
    if smooth_mfs:                  # tables are never exact: their samples take the guard bits
        m = n + mu_guard
    mu = Q(1, m, False)
    from . import smooth
    inputs = []
    for i, inp in enumerate(system.inputs):
        mfs = []
        for j, mf in enumerate(inp.mfs):
            if not mf.piecewise:
                tp = smooth.table_plan(mf, in_scales[i], n=n, m=m)
                mfs.append(GeneralMFPlan(mf.kind, mf.name, (), (), tp))
                continue
            sides = []
            for d, lo, hi in _sides(mf.kind, points[i, j]):
                if lo == hi:
                    sides.append(StepPlan(d, lo, hi, mu))
                elif tun_mf:
                    sides.append(_tun_ramp(d, lo, hi, tunable, x=x, mu=mu))
                else:
                    sides.append(_ramp(d, lo, hi, n=n, t=t, f=f, x=x, mu=mu))
            mfs.append(GeneralMFPlan(mf.kind, mf.name, points[i, j], tuple(sides)))
        inputs.append(InputPlan(inp.name, inp.lo, inp.hi, in_scales[i], tuple(mfs)))
    return tuple(inputs), m, mu


def _rule_plans(system, *, n, m, mu_guard, tunable, where):
    """The rules' plans (strength, weight, O exact at So bits, docs/numerics.md §3) and So."""
    w_cap = n + mu_guard
    drafts = []
    weight_err = []
    for r, rule in enumerate(system.rules):
        ants = tuple((i, a, rule.negated[i]) for i, a in enumerate(rule.antecedents)
                     if a is not None)
        op = "max" if rule.connective == "or" else system.tnorm
        # s: one degree's bits, or p·M for the exact product of p degrees
        s_frac = m * len(ants) if op == "prod" and ants else m
        prods = tuple(Q.for_range(0, 1 << (j * m), j * m, signed=False)
                      for j in range(2, len(ants) + 1)) if op == "prod" else ()
        if tunable is not None:
            # every weight is a field of Mw fractional bits; O holds any value it can take
            wx = _exact(rule.weight)
            w_bits = tunable.w_bits
            exact = wx * (1 << w_bits)
            wq = max(1, rhu_exact(exact))
            if wq != exact:
                weight_err.append((abs(wq - exact) / (1 << w_bits), r))
            frac, o_top = s_frac + w_bits, (1 << s_frac) * tunable.w_max
        elif rule.weight == 1.0:
            wq = w_bits = None
            frac, o_top = s_frac, 1 << s_frac
        else:
            wx = _exact(rule.weight)
            w_bits = min(_dyadic_bits(wx), w_cap)
            exact = wx * (1 << w_bits)
            wq = max(1, rhu_exact(exact))
            if wq != exact:
                weight_err.append((abs(wq - exact) / (1 << w_bits), r))
            frac, o_top = s_frac + w_bits, (1 << s_frac) * wq
        drafts.append((r, ants, op, rule.weight, wq, w_bits, s_frac, prods, frac, o_top))
    so = max(d[8] for d in drafts)
    rules = []
    for r, ants, op, weight, wq, w_bits, s_frac, prods, frac, o_top in drafts:
        weighted = (None if wq is None
                    else Q.for_range(0, o_top, frac, signed=False))
        rules.append(RulePlan(r, ants, op, weight, wq, prods, weighted, Q(1, so, False),
                              o_top << (so - frac), w_bits=w_bits, s_frac=s_frac,
                              shift=so - frac))
    if weight_err:
        big = max(weight_err)
        warnings.warn(f"{where}{len(weight_err)} rule weight(s) are not multiples of "
                      f"2^-{w_cap} (N + {mu_guard}); rounded half up, the largest error is "
                      f"{float(big[0]):.6g} (rule {big[1] + 1}, weight "
                      f"{system.rules[big[1]].weight!r})", SpecWarning, stacklevel=3)
    return tuple(rules), so


def _exact_terms(system, in_scales, out_scales) -> list:
    """Per output, ``(rule, A', C')`` of each rule that drives it: its consequent in scaled
    units, exact (A' = a·s_i/s_y; C' the constant with the inputs' and output's centres)."""
    exact_terms = []
    zero = Fraction(0)
    in_s = [_exact(sc.scale) for sc in in_scales]
    in_c = [_exact(sc.center) for sc in in_scales]
    for o, osc in enumerate(out_scales):
        cy, sy = _exact(osc.center), _exact(osc.scale)
        per_unit = [v / sy for v in in_s]              # A' = a·s_i/s_y
        terms = []
        for r in system.rules_of(o):
            cons = system.rules[r].consequents[o]
            coef = [_exact(v) if v else zero for v in cons[:-1]]
            a = tuple(v * f if v else zero for v, f in zip(coef, per_unit))
            c = _exact(cons[-1]) + sum((v * ci for v, ci in zip(coef, in_c) if v and ci),
                                       zero)
            if system.defuzz == "wtaver":
                c -= cy
            terms.append((r, a, c / sy))
        exact_terms.append(terms)
    return exact_terms


def _output_plan(system, o, osc, quant, *, n, x, cf, so, rules, tunable) -> OutputPlan:
    """Output ``o``'s plan from its quantised consequents ``quant`` (``(rule, A', C', Aq,
    Cq)``): Z's format and shift, the ranges of O·Z, NUM, DEN and their adder trees."""
    out = system.outputs[o]
    cy, sy = _exact(osc.center), _exact(osc.scale)
    # trailing zeros shared by every zfull = sum aq_i R_i + cq 2^N (units 2^-(N+cf))
    tz = cf
    for _, _, _, aq, cq in quant:
        tz = min([tz, _tz(cq) + n] + [_tz(v) for v in aq])
    if tunable is not None:
        tz = 0                  # any field value: no trailing zeros to rely on
    zf = min(n + cf - tz, n + Z_GUARD_BITS)
    z_shift = n + cf - zf
    terms = []
    num_b, den_b = [], []
    for r, a, c, aq, cq in quant:
        lo_f = hi_f = cq << n
        for v in aq:
            lo_f += min(v * x.min_int, v * x.max_int)
            hi_f += max(v * x.min_int, v * x.max_int)
        if tunable is not None:
            # every value the fields can take
            lo_f, hi_f = tunable.zfull_range(n, len(aq))
        z_min, z_max = rhu(lo_f, z_shift), rhu(hi_f, z_shift)
        omax = rules[r].o_max
        wm_min, wm_max = min(0, omax * z_min), max(0, omax * z_max)
        terms.append(TermPlan(r, a, c, aq, cq, Q.for_range(lo_f, hi_f, n + cf, signed=True),
                              z_min, z_max, Q.for_range(z_min, z_max, zf, signed=True),
                              wm_min, wm_max,
                              Q.for_range(wm_min, wm_max, so + zf, signed=True)))
        num_b.append((wm_min, wm_max))
        den_b.append((0, omax))
    num = Q.for_range(sum(b[0] for b in num_b), sum(b[1] for b in num_b), so + zf,
                      signed=True)
    den = Q.for_range(0, sum(b[1] for b in den_b), so, signed=False)
    num_tree = adder_tree_plan(num_b, frac_bits=so + zf) if num_b else None
    den_tree = adder_tree_plan(den_b, frac_bits=so) if den_b else None
    if system.defuzz == "wtsum":
        d = cy * (1 << n) / sy
        assert d.denominator == 1, "the output scaling makes c_y a multiple of s_y 2^-N"
        d, wshift = int(d), so + zf - n
    else:
        d, wshift = None, None
    mid = rhu_exact(((_exact(out.lo) + _exact(out.hi)) / 2 - cy) / sy * (1 << n))
    mid = min(max(mid, x.min_int), x.max_int)
    return OutputPlan(out.name, out.lo, out.hi, osc, system.defuzz,
                      tuple(tm.rule for tm in terms), tuple(terms), zf, z_shift,
                      num, den, num_tree, den_tree, d, wshift, mid, False, 0.0)


def _quantise(system, exact_terms, out_scales, *, cf, coef_guard, tunable, where) -> tuple:
    """The consequents rounded half up to cf bits, per output ``(rule, A', C', Aq, Cq)``, the
    largest rounding error of each output (a SpecWarning when there is one) and the range
    of every Aq, Cq."""
    def q(v, what=""):
        got = rhu_exact(v * (1 << cf)) if v else 0
        if tunable is not None and not tunable.coef_range[0] <= got <= tunable.coef_range[1]:
            lo, hi = tunable.coef_range
            raise ValueError(f"{where}{what}: {float(v):.6g} output units is outside the "
                             f"range of the core's coefficient fields [{lo / (1 << cf):g}, "
                             f"{hi / (1 << cf):g}] (a {tunable.coef_width}-bit field at "
                             f"{cf} fractional bits)")
        return got

    qlo = qhi = 0
    quants, errs = [], []
    for o, osc in enumerate(out_scales):
        out = system.outputs[o]
        quant = [(r, a, c,
                  tuple(q(v, f"rule {r + 1}, output {out.name!r}, coefficient of input {i}")
                        for i, v in enumerate(a)),
                  q(c, f"rule {r + 1}, output {out.name!r}, constant"))
                 for r, a, c in exact_terms[o]]
        err = Fraction(0)
        for _, a, c, aq, cq in quant:
            for v, vq in zip(a + (c,), aq + (cq,)):
                if v.denominator > 1 << cf:       # else exact: vq·2^-cf == v
                    err = max(err, abs(Fraction(vq, 1 << cf) - v))
                qlo, qhi = min(qlo, vq), max(qhi, vq)
        if err:
            warnings.warn(f"{where}output {out.name!r}: the consequent coefficients need more "
                          f"than N + {coef_guard} = {cf} fractional bits after scaling; rounded "
                          f"half up, the largest error is {float(err):.6g} output units "
                          f"({float(err * _exact(osc.scale)):.6g} physical)", SpecWarning,
                          stacklevel=3)
        quants.append(quant)
        errs.append(err)
    return quants, errs, (qlo, qhi)


def make_general_plan(system: FuzzySystem, *, coef_guard_bits: int | None = None,
                      mu_guard_bits: int | None = None,
                      round_breakpoints: bool = False, tunable=None) -> GeneralPlan:
    """The :class:`GeneralPlan` of ``system`` (docs/numerics.md).

    ``tunable``: None (the formats of this system's constants), or the
    :class:`golden.general.tunable.TunableFormats` of a retunable core: the consequents and
    the weights are then quantised in its fields' formats (cf, the weights' Mw, the output
    scales of the core), and every downstream format holds any value those fields can take
    (docs/tunable.md); a value the fields cannot hold is a one-line ValueError.

    ``coef_guard_bits`` / ``mu_guard_bits`` bound the guard bits of the coefficients (cf <= N +
    bound, default :data:`golden.plan.COEF_GUARD_BITS`) and of the degrees (M <= N + bound,
    default :data:`golden.plan.MU_GUARD_BITS`); 0 gives the plain N-bit plan.

    A breakpoint off the 2^-T grid after scaling is a ValueError naming the input, the MF, the
    point and the T it needs; with ``round_breakpoints=True`` it is rounded half up instead and
    a :class:`golden.spec.SpecWarning` states the largest change. A weight that is not a
    multiple of 2^-(N + ``mu_guard_bits``), and coefficients that need more than N +
    ``coef_guard_bits`` bits, give a SpecWarning stating the error.
    """
    if not isinstance(system, FuzzySystem):
        raise TypeError(f"make_general_plan needs a FuzzySystem, not {system!r}")
    coef_guard = check_int("coef_guard_bits", COEF_GUARD_BITS if coef_guard_bits is None
                           else coef_guard_bits, *GUARD_RANGE)
    mu_guard = check_int("mu_guard_bits", MU_GUARD_BITS if mu_guard_bits is None
                         else mu_guard_bits, *GUARD_RANGE)
    n = check_int("n", system.n, *N_RANGE)
    t = check_int("t", system.t, *T_RANGE)
    f = max(n, t)
    x = Q(1, n, True)
    where = f"{system.name}: " if system.name else ""
    in_scales = tuple(input_scale(inp, n) for inp in system.inputs)
    inputs, m, mu = _input_plans(system, n=n, t=t, f=f, x=x, in_scales=in_scales,
                                 round_breakpoints=round_breakpoints, mu_guard=mu_guard,
                                 tunable=tunable, where=where)
    rules, so = _rule_plans(system, n=n, m=m, mu_guard=mu_guard, tunable=tunable, where=where)
    # -- outputs: exact consequents, cf --------------------------------------------------------
    out_scales = output_scales(system) if tunable is None else tunable.out_scales
    exact_terms = _exact_terms(system, in_scales, out_scales)
    need = max([n] + [_dyadic_bits(v) for terms in exact_terms for _, a, c in terms
                      for v in a + (c,) if v.denominator > 1])
    cf = min(need, n + coef_guard) if tunable is None else tunable.cf
    quants, errs, (qlo, qhi) = _quantise(system, exact_terms, out_scales, cf=cf,
                                          coef_guard=coef_guard, tunable=tunable, where=where)
    outputs = tuple(replace(_output_plan(system, o, osc, quants[o], n=n, x=x, cf=cf, so=so,
                                         rules=rules, tunable=tunable), error=float(errs[o]))
                    for o, osc in enumerate(out_scales))
    shared = all(len(op.rules) == len(system.rules) for op in outputs)
    outputs = tuple(replace(op, den_shared=shared) for op in outputs)
    coef = Q.for_range(qlo, qhi, cf, signed=True) if tunable is None else \
        Q.for_range(*tunable.coef_range, cf, signed=True)
    return GeneralPlan(system=system, n=n, t=t, f=f, k=system.k, m=m, so=so, cf=cf,
                       tnorm=system.tnorm, defuzz=system.defuzz, x=x, vd=x, mu=mu,
                       o=Q(1, so, False), mf_const=Q(t + 1, t, True),
                       coef=coef, inputs=inputs, rules=rules, outputs=outputs,
                       den_shared=shared, tunable=tunable)


# -- a Fuzzy-PI controller around the system ---------------------------------------------------

def fuzzypi_violation(system) -> str | None:
    """Why a Fuzzy-PI controller cannot be built around the general ``system`` (one line), or
    None: it needs two inputs (Kp·ΔE feeds input 0, Ki·E input 1), one output, a
    ``[fuzzypi]`` table and inputs centred on 0 (docs/fuzzypi.md, "A general system")."""
    if system.k != 2 or len(system.outputs) != 1:
        return (f"a Fuzzy-PI design needs a system with two inputs (Kp·ΔE feeds input 0, "
                f"Ki·E input 1) and one output (u); this one has {system.k} input"
                f"{'' if system.k == 1 else 's'} and {len(system.outputs)} output"
                f"{'' if len(system.outputs) == 1 else 's'}")
    if system.fuzzypi is None:
        return ("a Fuzzy-PI design needs the [fuzzypi] table of the v2 spec (kp, ki, ymax, "
                "vmin, vmax, or pi_defaults = \"paper\"); this system has none (an imported "
                ".fis/.fll: write it as a v2 spec with `python -m hdl_gen import`, add "
                "[fuzzypi] and give --spec)")
    for i, inp in enumerate(system.inputs):
        sc = input_scale(inp, system.n)
        if sc.center != 0.0:
            return (f"a Fuzzy-PI design feeds input {i} ({inp.name!r}) Kp·ΔE or Ki·E, which "
                    f"are centred on 0; its scale has centre {sc.center:g}: give it a range "
                    f"symmetric about 0 or center = 0.0")
    return None


def make_system_plan(system, *, coef_guard_bits: int | None = None,
                     mu_guard_bits: int | None = None) -> GeneralControllerPlan:
    """The :class:`GeneralControllerPlan` of a general system with a ``[fuzzypi]`` table (the
    table's kp..vmax; ``[[fuzzypi.channels]]`` entries are the channels' of
    :func:`make_channel_plans`).

    IPM: :func:`ipm_plan` with the inputs' scale exponents. IM: the output's scale
    y = c_y + 2^e_y·VD·2^-N is exact on r's grid with Fr = N + max(0, -e_y) fractional bits,
    u = (VD << max(e_y, 0)) + c_y·2^Fr (the scaling rule makes c_y a multiple of 2^(e_y - N)),
    so r = sat(r_prev + u, vmin, vmax) in [sG.Fr] (Fr = N, u = VD for the paper's output).
    ValueError (one line, :func:`fuzzypi_violation`) for a system that cannot have one.
    """
    if not isinstance(system, FuzzySystem):
        raise TypeError(f"system must be a golden.general.system.FuzzySystem, not {system!r}")
    why = fuzzypi_violation(system)
    if why:
        raise ValueError(why)
    gp = make_general_plan(system, coef_guard_bits=coef_guard_bits,
                           mu_guard_bits=mu_guard_bits)
    return _controller_plan(system, gp, system.fuzzypi)


def make_channel_plans(system, channels: int | None = None, *,
                       coef_guard_bits: int | None = None,
                       mu_guard_bits: int | None = None) -> tuple:
    """The :class:`GeneralControllerPlan` of each channel of ``--channels C`` (channel 0
    first): with ``[[fuzzypi.channels]]`` entries in the system's ``[fuzzypi]`` table, channel
    c has the table's kp, ki, ymax, vmin, vmax overridden by entry c
    (:func:`golden.general.spec_toml.pi_channels`); without, every channel has the table's.
    All channels share the one TS-FIM plan (the same object).

    ``channels`` (None: the number of entries, or 1 without) must equal the number of entries
    when there are entries: ValueError (one line) otherwise.

    ymax sets only the IPM's widths (M = N + ceil(log2 ceil(ymax)) + 1), and one core has one
    set of ``ysp``/``y`` ports: every channel's IPM is sized for the largest ymax of the
    channels. A channel's results are those of its one-channel controller for every input in
    its own range (the arithmetic is exact in either width).
    """
    from .spec_toml import pi_channels

    if not isinstance(system, FuzzySystem):
        raise TypeError(f"system must be a golden.general.system.FuzzySystem, not {system!r}")
    why = fuzzypi_violation(system)
    if why:
        raise ValueError(why)
    per = pi_channels(system.fuzzypi)
    if channels is None:
        channels = 1 if per is None else len(per)
    channels = check_int("channels", channels, 1, 1 << 20)
    if per is not None and len(per) != channels:
        raise ValueError(f"--channels {channels}: the spec's [fuzzypi] has {len(per)} "
                         f"[[fuzzypi.channels]] entr{'y' if len(per) == 1 else 'ies'}; give "
                         f"--channels {len(per)} (one entry per channel) or change the spec")
    gp = make_general_plan(system, coef_guard_bits=coef_guard_bits,
                           mu_guard_bits=mu_guard_bits)
    if per is None:
        return (_controller_plan(system, gp, system.fuzzypi),) * channels
    # one IPM width for all channels: the widest sensor range
    ymax = max(pi["ymax"] for pi in per)
    return tuple(_controller_plan(system, gp, dict(pi, ymax=ymax)) for pi in per)


def _controller_plan(system, gp, pi) -> GeneralControllerPlan:
    """The IPM and IM of the kp, ki, ymax, vmin, vmax ``pi`` around the TS-FIM plan ``gp``."""
    n = system.n
    exps = tuple(ip.scale.exponent for ip in gp.inputs)
    ipm = ipm_plan(n=n, kp=pi["kp"], ki=pi["ki"], ymax=pi["ymax"], x_exponents=exps)
    osc = gp.outputs[0].scale
    e_y = osc.exponent
    fr = n + max(0, -e_y)
    offset = Fraction(osc.center) * (1 << fr)
    if offset.denominator != 1:          # not reached: the scaling rule's centre is on the grid
        raise ValueError(f"output {gp.outputs[0].name!r}: centre {osc.center!r} is not a "
                         f"multiple of 2^-{fr}, so u is not exact in r's format")
    im = im_plan(n=n, vmin=pi["vmin"], vmax=pi["vmax"], frac_bits=fr, u_shift=max(e_y, 0),
                 u_offset=int(offset))
    return GeneralControllerPlan(system=system, tsfim=gp, ipm=ipm, im=im)
