"""The TS-FIM of a general Takagi-Sugeno system (spec v2): ``docs/general.md``, in hardware.

:class:`GeneralTSFIM` is the machine of :mod:`hdl_gen.tsfimm` generalised: k = 1..8 inputs,
a rule list (don't-care, negation, ``and``/``or``, weights), the ``min`` or ``prod`` t-norm,
trapezoids and vertical edges, smooth MFs by table (:class:`hdl_gen.table_mf.TableMF`), one or
more outputs, ``wtaver`` (the fixed divider, or the paper's binary32 one with
``divider="binary32"``) or ``wtsum``. Every constant comes from the plan
(:func:`golden.general.plan.make_general_plan`); the golden model
(``golden.general.model``) computes the same integers independently.

The datapath, between named register cut points (in order):

==========  ================================================================================
cut         what is registered
==========  ================================================================================
in          the inputs x0 .. x{k-1}
mfm         the membership degrees μ_ij and the consequents Z_or (computed from x in parallel)
om          the rule strengths O_r (and Z_or)
wm          the terms of the NUM trees (the products O_r·Z_or) and the O_r of the DEN trees
sum         the roots of the trees, NUM_o and DEN
fp2f        wtaver: the fixed dividers' operands (rounding bias folded in)
d1 ..       wtaver: after step j of the K-step dividers (one K for every output)
div         wtaver: after the last step
out         the outputs vd / vd_<name>
==========  ================================================================================

With ``divider="binary32"`` the quotient's cuts are those of the paper's FP2F → FDiv → F2FP
path (``fp2f_a``, ``fp2f_l<k>``, ``fp2f_g``, ``fp2f``, ``d1`` .. ``d26``, ``div``, ``f2fp_s``,
``f2fp_r``; one level count for every output), all from
:func:`hdl_gen.quotient.quotient_cuts`.

:func:`general_cuts` lists them for a plan; ``arch="oneshot"`` is ``("out",)`` (latency 1),
``arch="pipeline"`` is ``("in", "mfm", "om", "wm", "sum", "out")`` plus, for ``wtaver``, the
cut after the middle step of the dividers (:func:`general_presets`; ``d13`` for binary32).
These are cuts of the machine's one structure, :mod:`hdl_gen.general_timing`, which has more
(a machine placed for a clock, ``--fmax``, enables some of them; the component's ``cuts``
lists them all).
"""

from __future__ import annotations

import dataclasses

from amaranth.hdl import Const, Module, Mux, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.formats import Q, bits_for_range

from .constmul import adder_count
from .pipeline import check_stages, register_cut
from .quotient import DIVIDERS, QuotientPath, fixed_steps, fp2f_levels, quotient_cuts
from .variants import ARCHS, StagedPipeline

__all__ = ["GeneralTSFIM", "general_signature", "general_cuts", "general_presets", "hardware_view", "HWView",
           "HWMF", "HWRule", "HWOutput", "HWConsequent"]


# -- what the hardware reads of the plan ----------------------------------------------------

@dataclasses.dataclass(frozen=True)
class HWMF:
    """One membership function as the hardware builds it.

    ``kind``: ``rt`` (``ramps = (fall,)``), ``lt`` (``(rise,)``), ``tri``/``trap``
    (``(rise, fall)``: the min of the two), or ``table`` (``table`` a
    :class:`golden.general.smooth.TablePlan`). A ramp with ``lo == hi`` is a vertical edge.
    """

    name: str
    kind: str
    ramps: tuple = ()
    table: object = None
    source_kind: str = ""


@dataclasses.dataclass(frozen=True)
class HWRule:
    """One rule: ``terms`` ``((input, mf, negated), ...)`` in input order, ``op`` ``min``,
    ``max`` or ``prod`` (the exact product), ``weight`` the integer W (units 2^-Mw) or None
    for w = 1; ``s_frac`` the fractional bits of the strength s (M, or p·M for ``prod``),
    ``shift`` the left shift that aligns s·W to So."""

    terms: tuple
    op: str
    weight: int | None
    s_frac: int = 0
    shift: int = 0


@dataclasses.dataclass(frozen=True)
class HWConsequent:
    """Rule ``rule``'s consequent on one output: ``aq`` (one per input) and ``cq``, units
    2^-cf."""

    rule: int
    aq: tuple
    cq: int


@dataclasses.dataclass(frozen=True)
class HWOutput:
    """One output: name, ``zf``/``z_shift`` and its consequents (the rules that drive it),
    ``mid`` (raw VD when no rule fires), ``d`` (wtsum: the subtracted centre, raw)."""

    name: str
    zf: int
    z_shift: int
    consequents: tuple
    mid: int
    d: int = 0


@dataclasses.dataclass(frozen=True)
class HWView:
    """Everything :class:`GeneralTSFIM` builds from, read off the plan by
    :func:`hardware_view`."""

    n: int
    t: int
    m: int
    cf: int
    mfs: tuple           #: per input, its HWMF tuple
    rules: tuple
    outputs: tuple
    defuzz: str
    input_names: tuple = ()
    so: int = 0              #: So, the fractional bits of every O_r and DEN (NUM: So + zf)

    @property
    def k(self) -> int:
        return len(self.mfs)

    @property
    def one(self) -> int:
        return 1 << self.m


def hardware_view(plan) -> HWView:
    """The :class:`HWView` of a :class:`golden.general.plan.GeneralPlan` (an HWView is
    returned as it is)."""
    if isinstance(plan, HWView):
        return plan
    from golden.general.plan import GeneralPlan

    if not isinstance(plan, GeneralPlan):
        raise TypeError(f"plan must be a golden.general.plan.GeneralPlan "
                        f"(make_general_plan(system)), not {plan!r}")
    mfs = tuple(tuple(HWMF(name=mf.name, kind="table" if mf.table is not None else mf.kind,
                           ramps=tuple(mf.sides), table=mf.table, source_kind=mf.kind)
                      for mf in inp.mfs) for inp in plan.inputs)
    rules = tuple(HWRule(terms=tuple(r.antecedents), op=r.op, weight=r.weight_q,
                         s_frac=r.s_frac, shift=r.shift)
                  for r in plan.rules)
    outputs = tuple(HWOutput(name=o.name, zf=o.zf, z_shift=o.z_shift,
                             consequents=tuple(HWConsequent(tm.rule, tuple(tm.aq), tm.cq)
                                               for tm in o.terms),
                             mid=o.mid, d=o.d or 0) for o in plan.outputs)
    view = HWView(n=plan.n, t=plan.t, m=plan.m, cf=plan.cf, mfs=mfs, rules=rules,
                  outputs=outputs, defuzz=plan.defuzz,
                  input_names=tuple(i.name for i in plan.inputs), so=plan.so)
    return view


# -- cuts -----------------------------------------------------------------------------------

def _driven(view: HWView) -> tuple:
    """Indices of the outputs some rule drives (the others are MID, a constant)."""
    return tuple(o for o, out in enumerate(view.outputs) if out.consequents)


def _steps(view: HWView) -> int:
    """One K for the dividers of every output (the largest any of them needs)."""
    return max((fixed_steps(_quotient_plan(view, o)) for o in _driven(view)), default=1)


def _quotient_size(view: HWView, divider: str) -> dict:
    """The keyword that gives every output's quotient the same cut names: one K (fixed), one
    FP2F level count (binary32), the largest any output needs."""
    if divider == "fixed":
        return {"steps": _steps(view)}
    return {"levels": max(fp2f_levels(_quotient_plan(view, o)) for o in _driven(view))}


def _check_divider(view: HWView, divider) -> str:
    """``divider`` if the outputs of ``view`` can use it, else a one-line ValueError."""
    if divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(map(repr, DIVIDERS))}, "
                         f"not {divider!r}")
    if divider == "binary32" and view.defuzz != "wtaver":
        raise ValueError(f"divider binary32 applies to a wtaver system (a weighted average has "
                         f"a quotient); this one is {view.defuzz}")
    return divider


def general_cuts(plan, divider="fixed") -> tuple:
    """Every register cut point of the general TS-FIM of ``plan`` with ``divider``, in
    pipeline order."""
    view = hardware_view(plan)
    cuts = ("in", "mfm", "om", "wm", "sum")
    if view.defuzz == "wtaver" and _driven(view):
        divider = _check_divider(view, divider)
        cuts += quotient_cuts(_quotient_plan(view, _driven(view)[0]), divider,
                              **_quotient_size(view, divider))
    return cuts + ("out",)


def general_presets(plan, divider="fixed") -> dict:
    """``{"oneshot": ("out",), "pipeline": (...)}`` for ``plan`` with ``divider``."""
    view = hardware_view(plan)
    pipe = ("in", "mfm", "om", "wm", "sum")
    if view.defuzz == "wtaver" and _driven(view):
        if _check_divider(view, divider) == "binary32":
            pipe += ("d13",)                         # the middle step of FDiv's 26
        else:
            k = _steps(view)
            pipe += (f"d{k // 2}",) if k >= 2 else ("div",)
    return {"oneshot": ("out",), "pipeline": pipe + ("out",)}


# -- helpers --------------------------------------------------------------------------------

def _z_bounds(view: HWView, c: HWConsequent) -> tuple:
    """Exact range of Z_or over the input box (units 2^-zf, after the rounding)."""
    n = view.n
    lo = hi = c.cq << n
    for a in c.aq:
        lo += min(a * -(1 << n), a * ((1 << n) - 1))
        hi += max(a * -(1 << n), a * ((1 << n) - 1))
    return lo, hi


def _rhu_int(v: int, s: int) -> int:
    return (v + (1 << (s - 1))) >> s if s > 0 else v


@dataclasses.dataclass(frozen=True)
class _QRule:
    z_min: int
    z_max: int


@dataclasses.dataclass(frozen=True)
class _QPlan:
    """What :class:`hdl_gen.quotient.QuotientPath` reads for one output."""

    n: int
    zf: int
    num: Q
    den: Q
    rules: tuple
    vd: Q


def _o_max(view: HWView, r: int) -> int:
    """Largest O_r, units 2^-So: (2^s_frac·W) << shift."""
    rule = view.rules[r]
    return ((1 << rule.s_frac) * (rule.weight or 1)) << rule.shift


def _out_ranges(view: HWView, o: int):
    """Per consequent of output o: (z_lo, z_hi, wm_lo, wm_hi); NUM and DEN ranges."""
    out = view.outputs[o]
    rows = []
    for c in out.consequents:
        zl, zh = (_rhu_int(v, out.z_shift) for v in _z_bounds(view, c))
        om = _o_max(view, c.rule)
        rows.append((zl, zh, min(0, om * zl), max(0, om * zh)))
    num = (sum(r[2] for r in rows), sum(r[3] for r in rows))
    den = (0, sum(_o_max(view, c.rule) for c in out.consequents))
    return rows, num, den


def _quotient_plan(view: HWView, o: int) -> _QPlan:
    out = view.outputs[o]
    rows, num, den = _out_ranges(view, o)
    return _QPlan(n=view.n, zf=out.zf,
                  num=Q.for_range(num[0], num[1], view.so + out.zf, signed=True),
                  den=Q.for_range(den[0], max(1, den[1]), view.so, signed=False),
                  rules=tuple(_QRule(r[0], r[1]) for r in rows), vd=Q(1, view.n, True))


def _defuzz_tail(m, top, data, den_of) -> None:
    """The outputs of a ``wtaver`` general TS-FIM ``top`` (its view, stages and ports) from the
    ``sum`` cut's ``data`` (``valid``, ``num{o}`` and the DEN signals named by ``den_of[o]``):
    per output the quotient (:class:`hdl_gen.quotient.QuotientPath`, ``top.divider`` fixed or
    binary32), MID where DEN = 0 or no rule drives the output, the ``out`` cut, every vd 0 on
    invalid slots."""
    view = top.view
    divider = top.divider
    coarse = general_cuts(view, divider)
    qcuts = set(coarse[coarse.index("sum") + 1:-1])
    qstages = tuple(s for s in top.stages if s in qcuts)
    size = _quotient_size(view, divider) if _driven(view) else {}
    vds = []
    valid = data["valid"]
    for o, out in enumerate(view.outputs):
        if not out.consequents:
            vds.append(Const(out.mid, signed(view.n + 1)))
            continue
        unit = m.submodules[f"quotient{o}"] = _OutputQuotient(
            plan=_quotient_plan(view, o), divider=divider, stages=qstages, size=size,
            zero=out.mid)
        m.d.comb += [unit.in_valid.eq(data["valid"]), unit.num.eq(data[f"num{o}"]),
                     unit.den.eq(data[den_of[o]])]
        vds.append(unit.vd)
        if o == _driven(view)[0]:
            valid = unit.out_valid
    # output register: every vd = 0 on invalid slots
    res = register_cut(m, "out", "out" in top.stages,
                       {"valid": valid,
                        **{p: Mux(valid, v, 0) for p, v in zip(top.output_ports, vds)}})
    m.d.comb += top.out_valid.eq(res["valid"])
    m.d.comb += [getattr(top, p).eq(res[p]) for p in top.output_ports]


# -- the component --------------------------------------------------------------------------

def general_signature(view) -> tuple:
    """``(members, output port names)`` of a general TS-FIM's signature: ``in_valid``,
    ``x0 … x{k−1}``, ``out_valid`` and ``vd`` (one output) or ``vd_<name>`` per output, every
    data port in the format ``[sV.N]``."""
    x = Q(1, view.n, True).shape()
    members = {"in_valid": In(1)}
    members.update({f"x{i}": In(x) for i in range(view.k)})
    members["out_valid"] = Out(1)
    out_ports = (("vd",) if len(view.outputs) == 1
                 else tuple(f"vd_{o.name}" for o in view.outputs))
    members.update({p: Out(x) for p in out_ports})
    return members, out_ports


class GeneralTSFIM(StagedPipeline, wiring.Component):
    """TS-FIM of a general Takagi-Sugeno system (``docs/general.md``; paper §4.2 generalised).

    ::

        μ_ij = MF_ij(x_i)          ramps sat(rhu(δ·k, g), 0, 2^M); tri/trap = min(rise, fall);
                                   vertical edge = comparison; smooth = table + interpolation
        t    = μ or 2^M − μ        (negated antecedent)
        s_r  = min_j t_j | max_j t_j | t_1·t_2···t_p (prod, exact);  2^M with no antecedent
        O_r  = (s_r·W_r) << shift_r   exact at So bits (W_r a constant multiply; W = 1 for w = 1)
        Z_or = rhu(Σ_i Aq_ori·x_i + Cq_or·2^N, z_shift_o)           (shift-add)
        NUM_o = Σ_{r→o} O_r·Z_or,  DEN_o = Σ_{r→o} O_r              (exact adder trees)
        wtaver: VD_o = sat(rhu(NUM_o·2^N / (DEN_o·2^zf_o)), −2^N, 2^N − 1)   (fixed divider)
                VD_o = F2FP(fl32(fl32(NUM_o·2^−(So+zf_o)) / fl32(DEN_o·2^−So)))  (binary32)
        wtsum:  VD_o = sat(rhu(NUM_o, So + zf_o − N) − D_o, −2^N, 2^N − 1)
        DEN_o = 0: VD_o = MID_o;   every vd is 0 while out_valid is 0

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
        The plan of the system (``make_general_plan(system)``).
    arch : str
        ``"oneshot"`` (cuts ``("out",)``, latency 1) or ``"pipeline"``
        (:func:`general_presets`).
    stages : tuple of str or None
        Explicit register cuts, an ordered subset of :func:`general_cuts`; overrides ``arch``.
    divider : str
        The quotient of a ``wtaver`` system: ``"fixed"`` (default) or ``"binary32"`` (the
        paper's FP2F → FDiv → F2FP, :class:`hdl_gen.quotient.QuotientPath`, one per output);
        a ``wtsum`` system takes ``"fixed"`` only (it has no quotient).

    Attributes
    ----------
    in_valid : In(1)
    x0 .. x{k-1} : In(signed(N + 1))
        Raw inputs, ``R = sat(rhu((x − c)/s·2^N))`` (docs/general.md §1).
    out_valid : Out(1)
    vd or vd_<name> : Out(signed(N + 1))
        Raw outputs, ``y = c_y + s_y·VD·2^−N``; 0 while ``out_valid`` is 0.

    Notes
    -----
    Latency ``len(stages)``; initiation interval 1. Cost (:attr:`multipliers`,
    :attr:`multiplier_widths`): one ((j−1)M+1) × (M+1) multiplier for antecedent j = 2..p of
    a ``prod`` rule, one (So+1) × width(Z) multiplier per (rule, output) pair whose Z depends
    on an input (a constant Z, a rule without antecedents and the weights are shift-add); the
    slopes and coefficients are shift-add; per output one NUM adder tree, one DEN tree per distinct rule set, one K-step
    restoring divider (wtaver) or a shift and a subtraction (wtsum).
    """

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="fixed"):
        self._plan = plan
        self._view = view = hardware_view(plan)
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {', '.join(map(repr, ARCHS))}, "
                             f"not {arch!r}")
        self._divider = _check_divider(view, divider)
        self._presets = general_presets(view, divider)
        # every cut point: the coarse ones and those of the machine placed for a clock
        from .general_timing import fine_cuts
        self._cuts = fine_cuts(view, divider=self._divider)
        self._stages = (self._presets[arch] if stages is None
                        else check_stages(stages, self._cuts))
        members, self._out_ports = general_signature(view)
        super().__init__(members)
        #: the input and output ports, in order
        self.inputs = [getattr(self, f"x{i}") for i in range(view.k)]
        self.outputs = [getattr(self, p) for p in self._out_ports]

    @property
    def plan(self):
        return self._plan

    @property
    def view(self) -> HWView:
        return self._view

    @property
    def divider(self) -> str:
        """The quotient of the ``wtaver`` outputs: ``"fixed"`` or ``"binary32"``."""
        return self._divider

    @property
    def output_ports(self) -> tuple:
        """Names of the output ports, in output order."""
        return self._out_ports

    @property
    def multipliers(self) -> int:
        """Hardware multipliers: prod-chain multiplies plus the O·Z products with a variable Z."""
        view = self._view
        count = sum(len(r.terms) - 1 for r in view.rules if r.op == "prod" and r.terms)
        for out in view.outputs:
            count += sum(1 for c in out.consequents
                         if any(c.aq) and view.rules[c.rule].terms)
        return count

    @property
    def multiplier_widths(self) -> tuple:
        """(width a, width b) of every hardware multiplier, as :attr:`multipliers` counts
        them: the prod chains ((j−1)M+1 by M+1 bits), then the O·Z products (O's bits, Z's
        signed bits)."""
        view = self._view
        m = view.m
        out = []
        for r in view.rules:
            if r.op == "prod" and r.terms:
                out += [((j - 1) * m + 1, m + 1) for j in range(2, len(r.terms) + 1)]
        for o, outp in enumerate(view.outputs):
            rows, _, _ = _out_ranges(view, o)
            for c, (zl, zh, _, _) in zip(outp.consequents, rows):
                if any(c.aq) and view.rules[c.rule].terms:
                    ob = bits_for_range(0, _o_max(view, c.rule), signed=False)
                    out.append((ob, bits_for_range(zl, zh, signed=True)))
        return tuple(out)

    @property
    def adders(self) -> int:
        """Adders spent on constant products (slopes, weights, coefficients, constant Z)."""
        view = self._view
        count = sum(adder_count(r.k) for mfs in view.mfs for mf in mfs for r in mf.ramps
                    if r.lo != r.hi)
        count += sum(adder_count(r.weight) for r in view.rules if r.weight is not None)
        consts = {(i, a) for out in view.outputs for c in out.consequents
                  for i, a in enumerate(c.aq) if a}
        return count + sum(adder_count(a) for _, a in consts)

    def elaborate(self, platform):
        m = Module()
        from .general_timing import build_fine

        build_fine(m, self)
        return m


class _OutputQuotient(wiring.Component):
    """One output's quotient, ``VD = sat(rhu(NUM·2^N / (DEN·2^zf)))`` (fixed) or
    ``F2FP(FDiv(FP2F(NUM), FP2F(DEN)))`` (binary32), ``zero`` (MID) when DEN = 0
    (:class:`hdl_gen.quotient.QuotientPath`; ``size`` its ``steps`` or ``levels``)."""

    def __init__(self, *, plan, divider, stages, size, zero):
        self._path = QuotientPath(plan=plan, divider=divider, stages=stages, **size)
        self._zero = zero
        super().__init__({"in_valid": In(1), "num": In(plan.num.shape()),
                          "den": In(plan.den.shape()), "out_valid": Out(1),
                          "vd": Out(plan.vd.shape())})

    @property
    def latency(self) -> int:
        return self._path.latency

    def elaborate(self, platform):
        m = Module()
        valid, vd = self._path.build(m, self.in_valid, self.num, self.den, zero=self._zero)
        m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
        return m
