"""What the general TS-FIM reads of its plan: the hardware view, the cut lists, the ranges.

:func:`hardware_view` turns a :class:`golden.general.plan.GeneralPlan` into the
:class:`HWView` the machine (:class:`hdl_gen.general.GeneralTSFIM`, its datapath
:mod:`hdl_gen.general_timing`, the active-rule machine :mod:`hdl_gen.general_active`) builds
from; :func:`general_cuts` and :func:`general_presets` list its cut points; the exact ranges of
the products and sums (:func:`_out_ranges`) and each output's quotient plan
(:func:`_quotient_plan`) come from the plan's ranges of Z_or and O_r (carried in the view).
"""

from __future__ import annotations

import dataclasses

from golden.formats import Q

from .quotient import DIVIDERS, fixed_steps, fp2f_levels, quotient_cuts

__all__ = ["HWMF", "HWRule", "HWConsequent", "HWOutput", "HWView", "hardware_view",
           "general_cuts", "general_presets"]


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
    ``shift`` the left shift that aligns s·W to So; ``o_max`` the plan's largest O_r (units
    2^-So)."""

    terms: tuple
    op: str
    weight: int | None
    s_frac: int = 0
    shift: int = 0
    o_max: int = 0


@dataclasses.dataclass(frozen=True)
class HWConsequent:
    """Rule ``rule``'s consequent on one output: ``aq`` (one per input) and ``cq``, units
    2^-cf; ``z_min``, ``z_max`` the plan's range of Z_or (units 2^-zf, after the rounding)."""

    rule: int
    aq: tuple
    cq: int
    z_min: int = 0
    z_max: int = 0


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
    tile: int | None = None  #: multiplier operand tile (hdl_gen.general_timing.tile_bits)
    dsp: str | None = None   #: target of the registered multipliers (hdl_gen.dsp), or None
    #: a retunable core's formats (golden.general.tunable.TunableFormats): the weights and
    #: consequents are then fields of its register bank, not constants (their values above
    #: are the power-up ones); None: constants
    tunable: object = None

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
                         s_frac=r.s_frac, shift=r.shift, o_max=r.o_max)
                  for r in plan.rules)
    outputs = tuple(HWOutput(name=o.name, zf=o.zf, z_shift=o.z_shift,
                             consequents=tuple(HWConsequent(tm.rule, tuple(tm.aq), tm.cq,
                                                            tm.z_min, tm.z_max)
                                               for tm in o.terms),
                             mid=o.mid, d=o.d or 0) for o in plan.outputs)
    view = HWView(n=plan.n, t=plan.t, m=plan.m, cf=plan.cf, mfs=mfs, rules=rules,
                  outputs=outputs, defuzz=plan.defuzz,
                  input_names=tuple(i.name for i in plan.inputs), so=plan.so,
                  tunable=plan.tunable)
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
    """``{"oneshot": ("out",), "pipeline": (...)}`` for ``plan`` with ``divider``: with the
    binary32 quotient the paper's TS-FIMM-P cuts (in, mfm, om, out), with the fixed one
    in, mfm, om, wm, sum, the divider's middle step and out."""
    view = hardware_view(plan)
    if view.defuzz == "wtaver" and _check_divider(view, divider) == "binary32":
        # the paper's TS-FIMM-P: registers between input, MFM, OM, the OFM and the output
        return {"oneshot": ("out",), "pipeline": ("in", "mfm", "om", "out")}
    pipe = ("in", "mfm", "om", "wm", "sum")
    if view.defuzz == "wtaver" and _driven(view):
        k = _steps(view)                             # the fixed divider's middle step
        pipe += (f"d{k // 2}",) if k >= 2 else ("div",)
    return {"oneshot": ("out",), "pipeline": pipe + ("out",)}


# -- helpers --------------------------------------------------------------------------------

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
    """Largest O_r, units 2^-So (the plan's)."""
    return view.rules[r].o_max


def _out_ranges(view: HWView, o: int):
    """Per consequent of output o: (z_lo, z_hi, wm_lo, wm_hi); NUM and DEN ranges."""
    out = view.outputs[o]
    rows = []
    for c in out.consequents:
        zl, zh = c.z_min, c.z_max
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
