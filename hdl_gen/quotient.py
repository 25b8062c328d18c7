"""The quotient of the OFM (paper §4.2.3): ``VD = NUM / DEN`` in the output format, ``VD = 0``
when ``DEN = 0``.

The OFM ends with the division of the numerator ``A = Σ a_g`` (``plan.num``, N + zf fractional
bits) by the denominator ``B = Σ O_g`` (``plan.den``, N fractional bits), rounded to ``[sV.N]``.
This module holds that tail once, so every design that forms a weighted average reuses it:

- ``divider="binary32"`` (the paper's path): ``VD = F2FP(FDiv(FP2F(A), FP2F(B)))``.

The datapath is written by :class:`QuotientPath`, which adds its logic and its register cuts to a
caller's module (the OFM inlines it, so its Verilog has no extra level of hierarchy);
:class:`Quotient` wraps the same path as a component of its own.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import TSFIMPlan

from .float32 import F2FP, FDiv, FP2F
from .pipeline import check_stages, register_cut

__all__ = ["DIVIDERS", "QUOTIENT_CUTS", "QuotientPath", "Quotient"]

#: Dividers of the quotient.
DIVIDERS = ("binary32",)

#: Register cut points inside the quotient, in pipeline order: after the two FP2F, after the
#: division (the output F2FP is the last segment).
QUOTIENT_CUTS = ("fp2f", "div")


def _check_plan(plan):
    if not isinstance(plan, TSFIMPlan):
        raise TypeError(f"plan must be a golden.plan.TSFIMPlan (make_plan(spec).tsfim), "
                        f"not {plan!r}")
    return plan


def _check_divider(divider):
    if divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(map(repr, DIVIDERS))}, "
                         f"not {divider!r}")
    return divider


class QuotientPath:
    """The quotient datapath, added to a caller's module by :meth:`build`.

    Creates the probe signals ``a_f32``, ``b_f32``, ``q_f32`` and ``den_zero`` (binary32) when
    constructed, so a component that inlines the path can expose them as its own.

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
    divider : str
        One of :data:`DIVIDERS`.
    stages : tuple of str
        Enabled register cuts, an ordered subset of :data:`QUOTIENT_CUTS`.
    """

    def __init__(self, *, plan, divider="binary32", stages=()):
        self.plan = _check_plan(plan)
        self.divider = _check_divider(divider)
        self.stages = check_stages(stages, QUOTIENT_CUTS)
        self.a_f32 = Signal(32, name="a_f32")
        self.b_f32 = Signal(32, name="b_f32")
        self.q_f32 = Signal(32, name="q_f32")
        self.den_zero = Signal(name="den_zero")

    @property
    def latency(self) -> int:
        """Clock cycles from ``num``/``den`` to ``vd``: one per enabled cut."""
        return len(self.stages)

    #: Cut that closes the segment computing each probe (None: the output).
    PROBE_CUT = {"a_f32": "fp2f", "b_f32": "fp2f", "den_zero": "fp2f", "q_f32": "div",
                 "vd": None}

    def probe_delay(self, name: str) -> int:
        """Clock cycles from ``num``/``den`` to the probe ``name``."""
        if name not in self.PROBE_CUT:
            raise ValueError(f"probe must be one of {sorted(self.PROBE_CUT)}, not {name!r}")
        cut = self.PROBE_CUT[name]
        end = len(QUOTIENT_CUTS) if cut is None else QUOTIENT_CUTS.index(cut)
        return sum(1 for s in self.stages if QUOTIENT_CUTS.index(s) < end)

    def build(self, m, valid, num, den):
        """Add the path to ``m``; return ``(valid, vd)`` at its end (vd = 0 when den = 0)."""
        plan = self.plan
        cut = lambda name, data: register_cut(m, name, name in self.stages, data)

        # FP2F: ã = fl32(A·2^-(N+zf)), b̃ = fl32(B·2^-N); den_zero = (B = 0)
        m.submodules.fp2f_a = fp2f_a = FP2F(width=plan.num.width, frac_bits=plan.num.frac_bits)
        m.submodules.fp2f_b = fp2f_b = FP2F(width=plan.den.width + 1,
                                            frac_bits=plan.den.frac_bits)
        m.d.comb += [fp2f_a.value.eq(num), fp2f_b.value.eq(den),
                     self.a_f32.eq(fp2f_a.result), self.b_f32.eq(fp2f_b.result),
                     self.den_zero.eq(~den.any())]
        data = cut("fp2f", {"valid": valid, "a_f32": self.a_f32, "b_f32": self.b_f32,
                            "den_zero": self.den_zero})

        # FDiv: q = fl32(ã / b̃)
        m.submodules.fdiv = fdiv = FDiv()
        m.d.comb += [fdiv.a.eq(data["a_f32"]), fdiv.b.eq(data["b_f32"]),
                     self.q_f32.eq(fdiv.q)]
        data = cut("div", {"valid": data["valid"], "q_f32": self.q_f32,
                           "den_zero": data["den_zero"]})

        # F2FP: VD = sat(floor(q·2^N + 1/2), −2^N, 2^N − 1); VD = 0 if B = 0
        m.submodules.f2fp = f2fp = F2FP(n=plan.n)
        m.d.comb += f2fp.f.eq(data["q_f32"])
        return data["valid"], Mux(data["den_zero"], 0, f2fp.value)


class Quotient(wiring.Component):
    """``VD = NUM / DEN`` rounded to ``[sV.N]``, ``VD = 0`` when ``DEN = 0`` (paper §4.2.3).

    ``divider="binary32"``::

        ã = FP2F(NUM, N + zf),  b̃ = FP2F(DEN, N),  q = FDiv(ã, b̃)
        VD = F2FP(q, N) = sat(floor(q·2^N + 1/2), −2^N, 2^N − 1)

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
        Width plan; ``num`` and ``den`` have the formats ``plan.num`` and ``plan.den``.
    divider : str
        One of :data:`DIVIDERS` (default ``"binary32"``).
    stages : tuple of str
        Register cuts, an ordered subset of :data:`QUOTIENT_CUTS`. Default ``()``.

    Attributes
    ----------
    in_valid : In(1)
        Valid strobe; travels with the data to ``out_valid``.
    num : In(signed(plan.num.width))
    den : In(unsigned(plan.den.width))
    out_valid : Out(1)
    vd : Out(signed(N + 1))
        Quotient ``[sV.N]`` (not gated by ``out_valid``).

    Notes
    -----
    Latency ``len(stages)``. Cost (binary32): two FP2F, one FDiv, one F2FP, no multiplier.
    """

    def __init__(self, *, plan, divider="binary32", stages=()):
        self._path = QuotientPath(plan=plan, divider=divider, stages=stages)
        super().__init__({"in_valid": In(1), "num": In(signed(plan.num.width)),
                          "den": In(unsigned(plan.den.width)), "out_valid": Out(1),
                          "vd": Out(signed(plan.vd.width))})

    @property
    def plan(self) -> TSFIMPlan:
        return self._path.plan

    @property
    def divider(self) -> str:
        return self._path.divider

    @property
    def stages(self) -> tuple:
        return self._path.stages

    @property
    def latency(self) -> int:
        """Clock cycles from the inputs to ``vd``: ``len(stages)``."""
        return self._path.latency

    def elaborate(self, platform):
        m = Module()
        valid, vd = self._path.build(m, self.in_valid, self.num, self.den)
        m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
        return m
