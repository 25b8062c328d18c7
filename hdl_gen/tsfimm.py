"""The TS-FIM module TSFIMM (paper §4.2): MFM, OM and OFM with a parametric pipeline.

The datapath is written once, as segments between named register cut points (in order):

======  ====================================================================================
cut     what is registered
======  ====================================================================================
in      the inputs x0, x1 (after the input ports)
mfm     the membership degrees μ0_l, μ1_k and the consequents Z_g (computed from x in
        parallel with the MFM, they travel with the data)
om      the rule strengths O_g (and Z_g)
wm      the WM-g products a_g and the DM sum B
sum     the NM sum A (and B)
fp2f    the binary32 numerator and denominator
div     the binary32 quotient
out     the output vd (the output register)
======  ====================================================================================

``arch="oneshot"`` is ``("out",)`` (TS-FIMM-OS, latency 1); ``arch="pipeline"`` is
``("in", "mfm", "om", "out")`` (TS-FIMM-P, the paper's registers between input, MFM, OM, OFM
and output, latency 4); ``stages`` selects any ordered subset.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import TSFIMPlan

from .membership import MembershipFunctionGroup
from .ofm import OFM_CUTS, Consequents, OutputFunction
from .pipeline import check_stages, register_cut
from .rules import OperationModule

__all__ = ["CUTS", "ARCH_STAGES", "TSFIMM", "PROBES"]

#: Register cut points of the TS-FIMM, in pipeline order.
CUTS = ("in", "mfm", "om") + OFM_CUTS + ("out",)

#: The two variants of the paper and their cut points.
ARCH_STAGES = {"oneshot": ("out",), "pipeline": ("in", "mfm", "om", "out")}

#: Probe signals of :class:`TSFIMM` and the cut that closes the segment computing each.
PROBES = {"mu0": "mfm", "mu1": "mfm", "z": "mfm", "o": "om", "a": "wm", "den": "wm",
          "num": "sum", "a_f32": "fp2f", "b_f32": "fp2f", "den_zero": "fp2f", "q_f32": "div",
          "vd": None}


class TSFIMM(wiring.Component):
    """TS-FIM module (paper §4.2, eq. (7)): two inputs, F0·F1 rules, weighted-average output.

    ::

        μ0_l = MF0_l(x0),  μ1_k = MF1_k(x1)                          MFM   (§4.2.1)
        O_g  = min(μ0_l, μ1_k),  g = l·F1 + k                        OM    (§4.2.2)
        Z_g  = rhu(Aq_g·x0 + Bq_g·x1 + Cq_g·2^N, z_shift)
        vd   = F2FP(FDiv(FP2F(Σ O_g·Z_g), FP2F(Σ O_g)))             OFM   (§4.2.3)
        vd   = 0 when Σ O_g = 0, and on every cycle where out_valid = 0

    Bit-exact to ``docs/numerics.md``; every width and constant comes from ``plan``.

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
        Width plan, ``make_plan(spec).tsfim``.
    arch : str
        ``"oneshot"`` (TS-FIMM-OS, cuts ``("out",)``) or ``"pipeline"`` (TS-FIMM-P, cuts
        ``("in", "mfm", "om", "out")``).
    stages : tuple of str or None
        Explicit register cuts, an ordered subset of :data:`CUTS`; overrides ``arch``.
        ``()`` gives a combinational block (latency 0).

    Attributes
    ----------
    in_valid : In(1)
        The inputs hold a sample; the strobe travels with the data.
    x0, x1 : In(signed(N + 1))
        Inputs ``[sV.N]``.
    out_valid : Out(1)
        ``vd`` holds the result of a sample presented ``latency`` clocks earlier.
    vd : Out(signed(N + 1))
        Output ``[sV.N]``; 0 whenever ``out_valid`` is 0.
    mu0, mu1, z, o, a : list of Signal
        Intermediate signals (membership degrees, consequents, rule strengths, WM products).
    num, den, a_f32, b_f32, q_f32, den_zero : Signal
        Intermediate signals of the OFM. :meth:`probe_delay` gives the clock cycles from the
        inputs to each.

    Notes
    -----
    Latency ``len(stages)``: 1 one-shot, 4 pipeline; initiation interval 1. Registers load on
    every clock (no clock enable) and reset to 0 (synchronous reset of the ``sync`` domain).
    Cost: F0·F1 multipliers (the WM-g; 49 for the paper's controller), no other multiplier
    (the slopes and coefficients are shift-add), 2·(F0·F1 − 1) adders in the NM/DM trees,
    two FP2F, one binary32 divider, one F2FP; pipeline stages: ``len(stages)``.
    """

    def __init__(self, *, plan, arch="oneshot", stages=None):
        if not isinstance(plan, TSFIMPlan):
            raise TypeError(f"plan must be a golden.plan.TSFIMPlan (make_plan(spec).tsfim), "
                            f"not {plan!r}")
        if arch not in ARCH_STAGES:
            raise ValueError(f"arch must be one of {', '.join(map(repr, ARCH_STAGES))}, "
                             f"not {arch!r}")
        self._plan = plan
        self._arch = arch
        self._stages = ARCH_STAGES[arch] if stages is None else check_stages(stages, CUTS)
        super().__init__({"in_valid": In(1), "x0": In(plan.x.shape()), "x1": In(plan.x.shape()),
                          "out_valid": Out(1), "vd": Out(plan.vd.shape())})
        mu = plan.mu.shape()
        self.mu0 = [Signal(mu, name=f"mu0_{l}") for l in range(plan.f0)]
        self.mu1 = [Signal(mu, name=f"mu1_{k}") for k in range(plan.f1)]
        self.z = [Signal(r.z.shape(), name=f"z_{r.g}") for r in plan.rules]
        self.o = [Signal(mu, name=f"o_{r.g}") for r in plan.rules]
        # the OFM belongs to this component: attribute it to the caller that creates us
        self._ofm = OutputFunction.__new__(OutputFunction, src_loc_at=1)
        self._ofm.__init__(plan=plan, stages=tuple(s for s in self._stages if s in OFM_CUTS))
        self.a = self._ofm.a
        self.num = self._ofm.num
        self.den = self._ofm.den
        self.a_f32 = self._ofm.a_f32
        self.b_f32 = self._ofm.b_f32
        self.q_f32 = self._ofm.q_f32
        self.den_zero = self._ofm.den_zero

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def arch(self) -> str:
        """``"oneshot"``, ``"pipeline"``, or ``"custom"`` when ``stages`` is neither."""
        for name, cuts in ARCH_STAGES.items():
            if cuts == self._stages:
                return name
        return "custom"

    @property
    def stages(self) -> tuple:
        """Register cut points, in pipeline order."""
        return self._stages

    @property
    def latency(self) -> int:
        """Clock cycles from a sample on the inputs to its result on ``vd``."""
        return len(self._stages)

    @property
    def multipliers(self) -> int:
        """Hardware multipliers: F0·F1 (the WM-g)."""
        return len(self._plan.rules)

    def probe_delay(self, name: str) -> int:
        """Clock cycles from the inputs to the probe ``name`` (see :data:`PROBES`)."""
        if name not in PROBES:
            raise ValueError(f"probe must be one of {', '.join(PROBES)}, not {name!r}")
        cut = PROBES[name]
        end = len(CUTS) if cut is None else CUTS.index(cut)
        return sum(1 for s in self._stages if CUTS.index(s) < end)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        rules = plan.rules
        cut = lambda name, data: register_cut(m, name, name in self._stages, data)

        data = cut("in", {"valid": self.in_valid, "x0": self.x0, "x1": self.x1})

        # MFM: μ0_l = MF0_l(x0), μ1_k = MF1_k(x1)
        m.submodules.mfg0 = mfg0 = MembershipFunctionGroup(mfs=plan.mfs0, n=plan.n, t=plan.t)
        m.submodules.mfg1 = mfg1 = MembershipFunctionGroup(mfs=plan.mfs1, n=plan.n, t=plan.t)
        m.d.comb += [mfg0.x.eq(data["x0"]), mfg1.x.eq(data["x1"])]
        m.d.comb += [p.eq(mu) for p, mu in zip(self.mu0, mfg0.mu)]
        m.d.comb += [p.eq(mu) for p, mu in zip(self.mu1, mfg1.mu)]
        # consequents, in parallel: Z_g = rhu(Aq·x0 + Bq·x1 + Cq·2^N, z_shift)
        m.submodules.cons = cons = Consequents(plan=plan)
        m.d.comb += [cons.x0.eq(data["x0"]), cons.x1.eq(data["x1"])]
        m.d.comb += [p.eq(z) for p, z in zip(self.z, cons.z)]
        nxt = {"valid": data["valid"]}
        nxt.update({f"mu0_{l}": s for l, s in enumerate(self.mu0)})
        nxt.update({f"mu1_{k}": s for k, s in enumerate(self.mu1)})
        nxt.update({f"z_{r.g}": self.z[r.g] for r in rules})
        data = cut("mfm", nxt)

        # OM: O_g = min(μ0_l, μ1_k)
        m.submodules.om = om = OperationModule(f0=plan.f0, f1=plan.f1, n=plan.n, mu=plan.mu)
        m.d.comb += [om.mu0[l].eq(data[f"mu0_{l}"]) for l in range(plan.f0)]
        m.d.comb += [om.mu1[k].eq(data[f"mu1_{k}"]) for k in range(plan.f1)]
        m.d.comb += [p.eq(o) for p, o in zip(self.o, om.o)]
        nxt = {"valid": data["valid"]}
        nxt.update({f"o_{r.g}": self.o[r.g] for r in rules})
        nxt.update({f"z_{r.g}": data[f"z_{r.g}"] for r in rules})
        data = cut("om", nxt)

        # OFM: vd = Σ O_g·Z_g / Σ O_g through binary32 (its own cuts wm, sum, fp2f, div)
        m.submodules.ofm = ofm = self._ofm
        m.d.comb += ofm.in_valid.eq(data["valid"])
        m.d.comb += [ofm.o[r.g].eq(data[f"o_{r.g}"]) for r in rules]
        m.d.comb += [ofm.z[r.g].eq(data[f"z_{r.g}"]) for r in rules]

        # output: vd = 0 on invalid slots
        data = cut("out", {"valid": ofm.out_valid,
                           "vd": Mux(ofm.out_valid, ofm.vd, 0)})
        m.d.comb += [self.out_valid.eq(data["valid"]), self.vd.eq(data["vd"])]
        return m
