"""The TS-FIM module TSFIMM (paper §4.2): MFM, OM and OFM with a parametric pipeline.

The datapath is written once, as segments between named register cut points (in order):

==========  ================================================================================
cut         what is registered
==========  ================================================================================
in          the inputs x0, x1 (after the input ports)
mfm_d       inside every membership function: the ramp differences δ
mfm_r       inside every membership function: the rounded slope products
mfm         the membership degrees μ0_l, μ1_k and the consequents Z_g (computed from x in
            parallel with the MFM, they travel with the data)
om          the rule strengths O_g (and Z_g)
wm_in       O_g and Z_g once more, one register per multiplier, in front of it (``--fmax`` on
            ECP5 places it; ``(* keep *)`` in the Verilog, see :data:`hdl_gen.pipeline.KEEP_CUTS`;
            with it the registers of O_g, Z_g and μ at mfm_r, mfm and om are kept as well, one
            chain per rule)
wm_pp       the partial products of the WM-g (Z_g split into 17-bit tiles, one 18 x 18
            multiplier each)
wm          the WM-g products a_g (and, unless a deeper OFM cut is enabled, the DM sum B)
wm_p        the products once more (the DSP48E1's MREG and PREG)
t1 .. tD−1  level k of both adder trees (D = ⌈log2 F0·F1⌉)
sum         the NM sum A and the DM sum B
fp2f_a      binary32 only: inside the two FP2F, after the magnitudes
fp2f_l<k>   binary32 only: inside the two FP2F, after the normaliser level shifting by 2^k
fp2f_g      binary32 only: inside the two FP2F, after the rounding decision (RNE increment bit)
fp2f        binary32: the binary32 numerator and denominator; fixed: the divider's operands
d1 ..       after divider step j (binary32: 1..26; fixed: 1..K−1)
div         the quotient (binary32: rounded; fixed: after the last step)
f2fp_s      binary32 only: inside F2FP, after the alignment shifter
f2fp_r      binary32 only: inside F2FP, after the rounding
out         the output vd (the output register)
==========  ================================================================================

:func:`tsfimm_cuts` gives the list for a plan and a divider; :data:`CUTS` holds the coarse ones.
``arch="oneshot"`` is ``("out",)`` (TS-FIMM-OS, latency 1); ``arch="pipeline"`` is
``("in", "mfm", "om", "out")`` (TS-FIMM-P, the paper's registers between input, MFM, OM, OFM
and output, latency 4) (:data:`hdl_gen.variants.TSFIMM_PRESETS`); ``stages`` selects any
ordered subset. The valid strobe and the zero-denominator flag travel with the data through
every cut.

With ``wm_in`` among the cuts (the ECP5 placements of ``--fmax``) the structure is the one of a
deep pipeline on a large die: the MFM, the consequents and the OM are replicated per row l of
rules, each row computing its MF0_l, every MF1_k, its consequents and its minima from its own
kept copy of the input registers, and every register of O_g, Z_g and the degrees on the way to
the multipliers is kept one per rule. The arithmetic is the same; the cost is F0 copies of the
MF1 group and the unmerged registers (reports/synth.md, "Deep pipeline", gives the counts).
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import TSFIMPlan

from .membership import MembershipFunctionGroup, membership_function
from .ofm import OFM_CUTS, Consequents, OutputFunction, ofm_cuts
from .pipeline import check_stages, register_cut
from .quotient import DIVIDERS
from .rules import OperationModule
from .variants import TSFIMM_PRESETS, StagedPipeline, delay_to

__all__ = ["CUTS", "MFM_CUTS", "ARCH_STAGES", "TSFIMM", "PROBES", "tsfimm_cuts",
           "ALWAYS", "tsfimm_segments", "place_tsfimm"]

#: The coarse register cut points of the TS-FIMM, in pipeline order (every plan and divider).
CUTS = ("in", "mfm", "om") + OFM_CUTS + ("out",)

#: Cuts inside the membership functions (:data:`hdl_gen.membership.MF_CUTS`), TS-FIMM names.
MFM_CUTS = {"mfm_d": "delta", "mfm_r": "round"}

#: The two variants of the paper and their cut points (:data:`hdl_gen.variants.TSFIMM_PRESETS`).
ARCH_STAGES = TSFIMM_PRESETS

#: Probe signals of :class:`TSFIMM` (:meth:`TSFIMM.probe_delay` gives their delay).
PROBES = ("mu0", "mu1", "z", "o", "a", "den", "num", "a_f32", "b_f32", "den_zero", "q_f32",
          "vd")


def tsfimm_cuts(plan, divider="binary32") -> tuple:
    """Every register cut point of the TS-FIMM of ``plan`` with ``divider``, in order."""
    if divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(DIVIDERS)}, not {divider!r}")
    return ("in",) + tuple(MFM_CUTS) + ("mfm", "om") + ofm_cuts(plan, divider) + ("out",)


#: Cuts a placement always enables: the input and output registers and the products; on
#: xc6v also the first level of the adder trees (``t1``; ``wm_p`` when the tree has no such
#: level), so that Yosys packs each first-level adder of the numerator tree into the DSP48E1
#: of one of its two products (post-adder, C input, with MREG and PREG): 24 of the 48 adders
#: of a 49-rule tree leave the fabric.
ALWAYS = {"ecp5": ("in", "wm", "out"), "xc6v": ("in", "wm", "t1", "out")}

#: Cuts of the deep OFM structure (the denominator tree beside the numerator tree).
_DEEP = ("wm_pp", "wm_p")


def _mfm_om_segments(plan, d) -> dict:
    """The TS-FIMM's own segments (``in`` .. ``om``) on the delay model ``d``."""
    from .constmul import adder_count

    n = plan.n
    seg = {"in": 0.0}
    # MFM: δ = const − x; δ·k and rhu; sat. Consequents (shift-add) beside δ.
    ramps = [r for mf in plan.mfs0 + plan.mfs1 for r in mf.ramps]
    wd = max(r.delta.width for r in ramps)
    wp = max(r.product.width for r in ramps)
    kadd = max(adder_count(r.k) for r in ramps)
    cons = max(max(1, adder_count(r.aq)).bit_length() + max(1, adder_count(r.bq)).bit_length()
               for r in plan.rules)
    wz = max(r.z.width for r in plan.rules) + plan.z_shift
    # the consequents' linear sums beside δ, their constant beside the slope products
    seg["mfm_d"] = max(d.add(wd), max(1, cons - 1) * d.add(wz))
    seg["mfm_r"] = max((kadd + 1) * d.add(wp), d.add(wz))
    seg["mfm"] = d.add(wp) + d.lut(2)
    # OM: min = compare + multiplexer
    seg["om"] = d.add(n + 1) + d.lut()
    return seg


def tsfimm_segments(plan, divider, target, *, controller=None):
    """The TS-FIMM's statement for :func:`hdl_gen.timing.place` on ``target``
    (:class:`hdl_gen.timing.Segments`: its cuts in pipeline order with their estimated delays,
    the deep structure); ``controller`` (a :class:`golden.plan.ControllerPlan`) adds the IPM
    of a Fuzzy-PI before the TS-FIMM's input register."""
    from .ofm import ofm_segments
    from .quotient import quotient_segments
    from .timing import Segments, model

    d = model(target)
    seg = _mfm_om_segments(plan, d)
    seg.update(ofm_segments(plan, d))
    seg.update(quotient_segments(plan, divider, d))
    order = list(tsfimm_cuts(plan, divider))
    cuts = tuple((c, seg[c]) for c in order if seg.get(c, 0.0) is not None)
    names = [c for c, _ in cuts]
    always = ALWAYS[target]
    if "t1" in always and "t1" not in names:
        always = tuple("wm_p" if c == "t1" else c for c in always)
    # the segment model assumes the deep OFM (DM beside NM): make sure it is the one built
    deep = tuple(c for c in names if c in _DEEP or (c[0] == "t" and c[1:].isdigit()))
    segments = Segments(cuts=cuts, always=always, ensure=((deep, "wm_p"),))
    if controller is None:
        return segments
    from .ipm import with_ipm

    return with_ipm(segments, controller, d)


def place_tsfimm(plan, *, divider="binary32", target, fmax_mhz, controller=None):
    """:func:`hdl_gen.timing.place` of :func:`tsfimm_segments`."""
    from .timing import place

    return place(tsfimm_segments(plan, divider, target, controller=controller),
                 target=target, fmax_mhz=fmax_mhz)


class TSFIMM(StagedPipeline, wiring.Component):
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
        Explicit register cuts, an ordered subset of :func:`tsfimm_cuts`; overrides ``arch``.
        ``()`` gives a combinational block (latency 0).
    divider : str
        ``"binary32"`` (the paper's FP2F → FDiv → F2FP, default) or ``"fixed"`` (the correctly
        rounded integer quotient, :class:`hdl_gen.quotient.Quotient`).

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

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="binary32"):
        if not isinstance(plan, TSFIMPlan):
            raise TypeError(f"plan must be a golden.plan.TSFIMPlan (make_plan(spec).tsfim), "
                            f"not {plan!r}")
        if arch not in ARCH_STAGES:
            raise ValueError(f"arch must be one of {', '.join(map(repr, ARCH_STAGES))}, "
                             f"not {arch!r}")
        if divider not in DIVIDERS:
            raise ValueError(f"divider must be one of {', '.join(map(repr, DIVIDERS))}, "
                             f"not {divider!r}")
        self._plan = plan
        self._arch = arch
        self._divider = divider
        self._cuts = tsfimm_cuts(plan, divider)
        self._stages = (ARCH_STAGES[arch] if stages is None
                        else check_stages(stages, self._cuts))
        super().__init__({"in_valid": In(1), "x0": In(plan.x.shape()), "x1": In(plan.x.shape()),
                          "out_valid": Out(1), "vd": Out(plan.vd.shape())})
        mu = plan.mu.shape()
        self.mu0 = [Signal(mu, name=f"mu0_{l}") for l in range(plan.f0)]
        self.mu1 = [Signal(mu, name=f"mu1_{k}") for k in range(plan.f1)]
        self.z = [Signal(r.z.shape(), name=f"z_{r.g}") for r in plan.rules]
        self.o = [Signal(mu, name=f"o_{r.g}") for r in plan.rules]
        # the OFM belongs to this component: attribute it to the caller that creates us
        self._ofm = OutputFunction.__new__(OutputFunction, src_loc_at=1)
        ocuts = ofm_cuts(plan, divider)
        self._ofm.__init__(plan=plan, stages=tuple(s for s in self._stages if s in ocuts),
                           divider=divider)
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
    def divider(self) -> str:
        return self._divider

    @property
    def multipliers(self) -> int:
        """Hardware multipliers: F0·F1 (the WM-g)."""
        return len(self._plan.rules)

    def probe_delay(self, name: str) -> int:
        """Clock cycles from the inputs to the probe ``name`` (see :data:`PROBES`)."""
        if name not in PROBES:
            raise ValueError(f"probe must be one of {', '.join(PROBES)}, not {name!r}")
        if name == "vd":
            return self.latency
        cut = {"mu0": "mfm", "mu1": "mfm", "z": "mfm_r", "o": "om"}.get(name)
        if cut is None:
            cut = self._ofm.probe_cut(name) or "out"
        return delay_to(self._cuts, self._stages, cut)

    def _shared(self, m, data, mcuts, ccuts):
        """MFM, consequents and OM, each computed once (the paper's structure)."""
        plan = self._plan
        rules = plan.rules
        m.submodules.mfg0 = mfg0 = MembershipFunctionGroup(mfs=plan.mfs0, n=plan.n, t=plan.t,
                                                           cuts=mcuts)
        m.submodules.mfg1 = mfg1 = MembershipFunctionGroup(mfs=plan.mfs1, n=plan.n, t=plan.t,
                                                           cuts=mcuts)
        m.d.comb += [mfg0.x.eq(data["x0"]), mfg1.x.eq(data["x1"])]
        m.d.comb += [p.eq(mu) for p, mu in zip(self.mu0, mfg0.mu)]
        m.d.comb += [p.eq(mu) for p, mu in zip(self.mu1, mfg1.mu)]
        m.submodules.cons = cons = Consequents(plan=plan, cuts=ccuts)
        m.d.comb += [cons.x0.eq(data["x0"]), cons.x1.eq(data["x1"])]
        m.d.comb += [p.eq(z) for p, z in zip(self.z, cons.z)]
        zs = {f"z_{r.g}": self.z[r.g] for r in rules}
        for c in MFM_CUTS:
            # Z_g and the strobe travel with the registers inside the membership functions
            # (Z_g is the consequents' own register at mfm_d)
            if c in self._stages:
                side = register_cut(m, c, True,
                                    {"valid": data["valid"], **({} if c == "mfm_d" else zs)})
                data = {**data, "valid": side["valid"]}
                zs = {k: side.get(k, v) for k, v in zs.items()}
        nxt = {"valid": data["valid"]}
        nxt.update({f"mu0_{l}": s for l, s in enumerate(self.mu0)})
        nxt.update({f"mu1_{k}": s for k, s in enumerate(self.mu1)})
        nxt.update(zs)
        data = register_cut(m, "mfm", "mfm" in self._stages, nxt)

        m.submodules.om = om = OperationModule(f0=plan.f0, f1=plan.f1, n=plan.n, mu=plan.mu)
        m.d.comb += [om.mu0[l].eq(data[f"mu0_{l}"]) for l in range(plan.f0)]
        m.d.comb += [om.mu1[k].eq(data[f"mu1_{k}"]) for k in range(plan.f1)]
        m.d.comb += [p.eq(o) for p, o in zip(self.o, om.o)]
        nxt = {"valid": data["valid"]}
        nxt.update({f"o_{r.g}": self.o[r.g] for r in rules})
        nxt.update({f"z_{r.g}": data[f"z_{r.g}"] for r in rules})
        return register_cut(m, "om", "om" in self._stages, nxt)

    def _rows(self, m, data, mcuts, ccuts):
        """MFM, consequents and OM replicated per row l of rules (g = l·F1 + k), each row from
        its own kept copy of the input registers, with every register on the way to the
        multipliers kept one per rule: a fan-out tree from the inputs to the DSP columns in
        which no net has to span the die (the ECP5 placements; Yosys would otherwise merge the
        bits the rows share into one flip-flop that drives every multiplier)."""
        plan = self._plan
        rules = plan.rules
        valid = data["valid"]
        rows = []
        for l in range(plan.f0):
            row = [r.g for r in rules if r.l == l]
            xs = register_cut(m, "in", "in" in self._stages,
                              {f"x0_row{l}": self.x0, f"x1_row{l}": self.x1}, keep=True)
            x0, x1 = xs[f"x0_row{l}"], xs[f"x1_row{l}"]
            # the row's own MF0_l and its own copy of every MF1_k
            mf0 = m.submodules[f"mf0_{l}_row{l}"] = membership_function(
                plan.mfs0[l], n=plan.n, t=plan.t, cuts=mcuts)
            m.d.comb += mf0.x.eq(x0)
            mf1 = []
            for k, mf in enumerate(plan.mfs1):
                unit = m.submodules[f"mf1_{k}_row{l}"] = membership_function(
                    mf, n=plan.n, t=plan.t, cuts=mcuts)
                m.d.comb += unit.x.eq(x1)
                mf1.append(unit)
            # the probes: μ0_l from its row, μ1_k from row 0
            m.d.comb += self.mu0[l].eq(mf0.mu)
            if l == 0:
                m.d.comb += [p.eq(u.mu) for p, u in zip(self.mu1, mf1)]
            cons = m.submodules[f"cons_row{l}"] = Consequents(plan=plan, cuts=ccuts, rules=row)
            m.d.comb += [cons.x0.eq(x0), cons.x1.eq(x1)]
            m.d.comb += [self.z[g].eq(z) for g, z in zip(row, cons.z)]
            rows.append((row, mf0, mf1))
        zs = {f"z_{r.g}": self.z[r.g] for r in rules}
        for c in MFM_CUTS:
            # Z_g and the strobe travel with the registers inside the membership functions
            if c in self._stages:
                side = register_cut(m, c, True,
                                    {"valid": valid, **({} if c == "mfm_d" else zs)}, keep=True)
                valid = side["valid"]
                zs = {k: side.get(k, v) for k, v in zs.items()}
        nxt = {"valid": valid, **zs}
        for l, (row, mf0, mf1) in enumerate(rows):
            nxt[f"mu0_{l}_row{l}"] = mf0.mu
            nxt.update({f"mu1_{k}_row{l}": u.mu for k, u in enumerate(mf1)})
        data = register_cut(m, "mfm", "mfm" in self._stages, nxt, keep=True)

        nxt = {"valid": data["valid"]}
        for l, (row, _, _) in enumerate(rows):
            om = m.submodules[f"om_row{l}"] = OperationModule(f0=1, f1=plan.f1, n=plan.n,
                                                              mu=plan.mu)
            m.d.comb += om.mu0[0].eq(data[f"mu0_{l}_row{l}"])
            m.d.comb += [om.mu1[k].eq(data[f"mu1_{k}_row{l}"]) for k in range(plan.f1)]
            m.d.comb += [self.o[g].eq(o) for g, o in zip(row, om.o)]
        nxt.update({f"o_{r.g}": self.o[r.g] for r in rules})
        nxt.update({f"z_{r.g}": data[f"z_{r.g}"] for r in rules})
        return register_cut(m, "om", "om" in self._stages, nxt, keep=True)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        rules = plan.rules
        cut = lambda name, data: register_cut(m, name, name in self._stages, data)
        # with a register in front of every multiplier (wm_in, ECP5 placements), every register
        # of O_g and Z_g on the way there is kept one per rule: Yosys would merge the Z_g bits
        # that rules share into one flip-flop driving every multiplier across the DSP columns
        fan_tree = "wm_in" in self._stages

        data = cut("in", {"valid": self.in_valid, "x0": self.x0, "x1": self.x1})

        # MFM: μ0_l = MF0_l(x0), μ1_k = MF1_k(x1); consequents in parallel:
        # Z_g = rhu(Aq·x0 + Bq·x1 + Cq·2^N, z_shift); OM: O_g = min(μ0_l, μ1_k)
        mcuts = tuple(MFM_CUTS[c] for c in MFM_CUTS if c in self._stages)
        # with mfm_d, the consequents register their linear sums at the same time
        ccuts = ("lin",) if "mfm_d" in self._stages else ()
        if fan_tree:
            data = self._rows(m, data, mcuts, ccuts)
        else:
            data = self._shared(m, data, mcuts, ccuts)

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
