"""Cuts placed for a target clock: a per-target delay model of the generator's own blocks.

The approach of FloPoCo's target frequency: each block knows the delay of the logic between
two of its cut points on a given device, estimated from the widths of the plan, and the
generator enables just enough cuts for every stage to fit the period. :func:`place` walks the
cut points of a design in pipeline order, accumulating the delay of each segment, and enables
the cut before a segment that would overflow the budget (period − register overhead). A single
segment longer than the budget cannot be split: it is reported as the limit.

The delay model (:data:`MODELS`) is an ESTIMATE in nanoseconds, not a timing analysis:

- ``add(w)``: a w-bit carry-chain adder, subtractor or comparator, ``carry_ns + w·bit_ns``
  (entry, exit and one net included);
- ``lut``: one level of LUT logic with its net (a 2:1 multiplexer, a small OR);
- ``mul``: one hard multiplier, combinational, with its nets (ECP5 MULT18X18D 18 x 18 as Yosys
  maps it, without its registers; Virtex-6 DSP48E1 25 x 18);
- ``reg``: clock-to-out plus setup of a flip-flop;
- ``mul_route``: the net from the fabric registers to a hard multiplier site (the multipliers
  sit in DSP columns, away from the logic that drives them). On a target that has it the cut
  ``wm_in`` (a register of O_g and Z_g in front of each multiplier) is a segment of its own
  holding that net, so the placer can put the register beside the multiplier; ``0`` leaves
  ``wm_in`` to be placed by hand (the multiplier delay includes its nets).

The ``ecp5`` figures are calibrated on nextpnr-ecp5 post-route critical paths of TS-FIMM
placements (``reports/synth_deep_notes.md``): a stage of two fixed-divider steps at N = 8
measured 10.3 ns (0.5 ns clock-to-out, per step about 2.5 ns of net into the carry chain,
0.45 ns + 0.035 ns/bit in it, 1.3 ns of net and a 0.24 ns LUT4 with its net), hence 2.2 ns +
0.08 ns/bit per adder and 1.35 ns per LUT level; one MULT18X18D stage is 3.9 ns in the
multiplier plus its nets (about 134 MHz alone, none of its registers used); the net from the
O_g/Z_g registers to 49 multipliers spread over the DSP columns measured 5.0-5.8 ns
(``mul_route``). The ``xc6v`` ones from the cell delays of :mod:`synth.v6_timing` (Yosys's
Artix-7 data) with 450 ps per net, between its 300 and 600 ps estimates.
The register after the products (``wm``) is always enabled; on xc6v so is the one after the
first tree level (``t1``): with it the DSP48E1's MREG and PREG hold the products and the
first-level sums, and it keeps the denominator tree beside the numerator tree.

What the model does not hold, the structure does (a design placed for a clock; nextpnr's
routed paths showed each of these as the limit in turn):

- data registers without reset (:func:`hdl_gen.pipeline.control_reset_only`), so ``rst`` is a
  net to the valid strobes only;
- on ECP5, one kept register chain per rule from a per-row copy of the input registers to the
  register in front of its multiplier (``wm_in``; :class:`hdl_gen.tsfimm.TSFIMM`): no net has
  to reach every DSP column;
- on ECP5, a top tile of at most :data:`hdl_gen.ofm.LUT_TILE_BITS` bits of a split product is
  multiplied in the fabric before ``wm_in`` (49 instead of 91 MULT18X18D at N = 16).
"""

from __future__ import annotations

import dataclasses
import math

from .constmul import adder_count

__all__ = ["TARGETS", "MODELS", "DelayModel", "Placement", "place", "segment_delays",
           "im_delay"]

#: Devices the cuts can be placed for.
TARGETS = ("xc6v", "ecp5")


@dataclasses.dataclass(frozen=True)
class DelayModel:
    """Delays of the elementary operators on one device (ns; an estimate)."""

    name: str
    device: str
    lut_ns: float
    carry_ns: float
    bit_ns: float
    mul_ns: float
    mul_a: int          #: widest operand of one hard multiplier (signed bits)
    mul_b: int          #: the other operand
    reg_ns: float
    mul_route_ns: float = 0.0   #: fabric to a multiplier site (0: counted in ``mul_ns``)

    def add(self, w: int) -> float:
        return self.carry_ns + w * self.bit_ns

    def lut(self, levels: float = 1) -> float:
        return self.lut_ns * levels


#: The delay models, by target.
MODELS = {
    "ecp5": DelayModel(name="ecp5 (nextpnr LFE5U-85F speed 6, LUT4 + CCU2C + MULT18X18D)",
                       device="LFE5U-85F-6BG381C", lut_ns=1.35, carry_ns=2.2, bit_ns=0.08,
                       mul_ns=6.2, mul_a=18, mul_b=18, reg_ns=0.9, mul_route_ns=5.8),
    "xc6v": DelayModel(name="xc6v (Yosys xilinx cells_sim delays, 450 ps per net; LUT6 + CARRY4 "
                            "+ DSP48E1)",
                       device="xc6vlx240t-1ff1156", lut_ns=0.6, carry_ns=0.9, bit_ns=0.03,
                       mul_ns=3.3, mul_a=25, mul_b=18, reg_ns=0.35),
}


def _model(target) -> DelayModel:
    if target not in MODELS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}, not {target!r}")
    return MODELS[target]


def _log4(w: int) -> int:
    return max(1, math.ceil(math.log(max(w, 2), 4)))


def _tsfimm_segments(plan, divider, d: DelayModel) -> dict:
    """Delay of the logic that ends at each cut point of the TS-FIMM (deep structure)."""
    from .ofm import tree_depth, wm_bounds
    from golden.formats import bits_for_range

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
    # WM-g: one hard multiplier when O_g and Z_g fit, else tiles (wm_pp) and their sum
    wzmax = max(r.z.width for r in plan.rules)
    wm_w = max(r.wm.width for r in plan.rules)
    fits = n + 2 <= d.mul_b and wzmax <= d.mul_a
    # a second register in front of the multipliers: the net to the multiplier sites (placed by
    # hand where the model does not count that net on its own)
    seg["wm_in"] = d.mul_route_ns if d.mul_route_ns > 0 else None
    if fits:
        seg["wm_pp"] = None
        seg["wm"] = d.mul_ns
    else:
        from .ofm import LUT_TILE_BITS, TILE_BITS

        seg["wm_pp"] = d.mul_ns
        top = wzmax % TILE_BITS
        if d.mul_route_ns > 0 and 0 < top <= LUT_TILE_BITS:
            # the top tile's product in the fabric (a balanced tree): its first level before
            # wm_in, beside the net to the multiplier sites, the rest beside the multipliers
            rest = max(0, math.ceil(math.log2(top)) - 1)
            seg["wm_in"] = max(d.mul_route_ns, d.add(plan.o.width + top) + d.lut())
            seg["wm_pp"] = max(d.mul_ns, rest * d.add(plan.o.width + top + 2))
        seg["wm"] = d.add(wm_w)
    seg["wm_p"] = 0.0
    # adder trees: level k adds terms of the level's width (NM is the wider)
    bounds = list(wm_bounds(plan))
    depth = tree_depth(plan)
    for level in range(1, depth + 1):
        nxt = []
        for j in range(0, len(bounds) - 1, 2):
            nxt.append((bounds[j][0] + bounds[j + 1][0], bounds[j][1] + bounds[j + 1][1]))
        if len(bounds) % 2:
            nxt.append(bounds[-1])
        bounds = nxt
        width = max(bits_for_range(lo, hi, signed=True) for lo, hi in bounds)
        seg["sum" if level == depth else f"t{level}"] = d.add(width)
    wn, wden = plan.num.width, plan.den.width
    if divider == "binary32":
        # FP2F: |A| and the normaliser; sticky, RNE increment, pack
        seg["fp2f_a"] = d.add(wn) + d.lut()
        for k in reversed(range((wn - 1).bit_length())):
            # zero detect of the top 2^k bits, then the multiplexer
            seg[f"fp2f_l{k}"] = d.lut(_log4(1 << k) + 1)
        # the sticky OR and the RNE decision (cut fp2f_g), then the 31-bit increment and pack
        seg["fp2f_g"] = d.lut(_log4(wn)) + d.lut()
        seg["fp2f"] = d.add(31) + d.lut()
        for j in range(1, 27):
            seg[f"d{j}"] = d.add(26) + d.lut()
        seg["div"] = d.lut(2) + d.add(31) + d.lut()
        seg["f2fp_s"] = d.add(8) + d.lut(n.bit_length())
        # the cut F2FP rounds and applies the sign in one adder; then only multiplexers
        seg["f2fp_r"] = d.add(n + 2)
        seg["out"] = d.lut(3)
    else:
        from .quotient import fixed_steps

        seg["fp2f"] = d.add(wn + 1) + d.lut()
        k = fixed_steps(plan)
        for j in range(1, k):
            seg[f"d{j}"] = d.add(wden + 1) + d.lut()
        seg["div"] = d.add(wden + 1) + d.lut()
        seg["out"] = d.add(n + 2) + d.lut(3)
    return seg


def _ipm_segments(cplan, d: DelayModel) -> dict:
    """Delays of the IPM segments of a Fuzzy-PI (before the TS-FIMM's ``in`` cut)."""
    p = cplan.ipm
    # the saturating gain products of the plan (golden.plan.SatConstProduct)
    x0_plan, x1_plan = p.x0_gain, p.x1_gain
    from .ipm import IPM_TREE_LEVELS

    seg = {"ipm_e": 2 * d.add(p.ed.width)}
    depth = max((adder_count(sp.k).bit_length() if sp.needs_product else 0)
                for sp in (x0_plan, x1_plan))
    width = max(sp.band_width + (sp.k >> sp.tz).bit_length() for sp in (x0_plan, x1_plan))
    for j in range(1, IPM_TREE_LEVELS + 1):
        # one level of the balanced shift-add trees (nothing past the deeper tree's root)
        seg[f"ipm_m{j}"] = d.add(width) if j <= depth else 0.0
    # E = YSP − Y, ED = E − E_prev; tree levels; rhu; the saturation (into "in")
    seg["ipm_p"] = d.add(width)
    seg["in"] = d.lut(2)
    return seg


def im_delay(cplan, target) -> float:
    """Estimated delay of the IM's one-cycle loop R = sat(VD + R, vmin, vmax), register included."""
    d = _model(target)
    g = cplan.im.v.width
    # the parallel IM of a deep pipeline: three adders side by side, then the multiplexers
    return d.add(g + 2) + d.lut(2) + d.reg_ns


def segment_delays(plan, divider, target, *, controller=None) -> list:
    """``[(cut, ns), ...]`` in pipeline order; ``controller`` (a ControllerPlan) adds the IPM."""
    from .tsfimm import tsfimm_cuts

    d = _model(target)
    seg = _tsfimm_segments(plan, divider, d)
    order = list(tsfimm_cuts(plan, divider))
    if controller is not None:
        ipm = _ipm_segments(controller, d)
        seg["in"] = ipm.pop("in")
        order = list(ipm) + order
        seg.update(ipm)
    return [(c, seg[c]) for c in order if seg.get(c, 0.0) is not None]


@dataclasses.dataclass(frozen=True)
class Placement:
    """Result of :func:`place`."""

    target: str
    fmax_mhz: float
    stages: tuple               #: enabled cuts, in order
    stage_ns: tuple             #: estimated delay of each stage, register included
    slowest_ns: float
    slowest_after: str          #: the cut that closes the slowest stage
    limited: bool               #: a single segment exceeds the period

    @property
    def latency(self) -> int:
        return len(self.stages)

    @property
    def estimated_mhz(self) -> float:
        return 1000.0 / self.slowest_ns if self.slowest_ns > 0 else float("inf")

    def as_meta(self) -> dict:
        return {"target": self.target, "device": MODELS[self.target].device,
                "fmax_requested_mhz": self.fmax_mhz, "stages": list(self.stages),
                "latency": self.latency,
                "estimated_slowest_stage_ns": round(self.slowest_ns, 3),
                "estimated_slowest_stage_after": self.slowest_after,
                "estimated_fmax_mhz": round(self.estimated_mhz, 1),
                "limited_by_one_segment": self.limited,
                "delay_model": MODELS[self.target].name + " (estimate)"}


#: Cuts a placement always enables: the input and output registers and the products; on
#: xc6v also the first level of the adder trees (``t1``; ``wm_p`` when the tree has no such
#: level), so that Yosys packs each first-level adder of the numerator tree into the DSP48E1
#: of one of its two products (post-adder, C input, with MREG and PREG): 24 of the 48 adders
#: of a 49-rule tree leave the fabric.
ALWAYS = {"ecp5": ("in", "wm", "out"), "xc6v": ("in", "wm", "t1", "out")}

#: Cuts of the deep OFM structure (the denominator tree beside the numerator tree).
_DEEP = ("wm_pp", "wm_p")


def place(plan, *, divider="binary32", target, fmax_mhz, controller=None,
          segments=None) -> Placement:
    """Enable the cuts of a TS-FIMM (with the IPM of a Fuzzy-PI when ``controller`` is given)
    so that every stage fits ``1000 / fmax_mhz`` ns on ``target`` (estimated).

    ``segments`` (``[(cut, ns), ...]`` in pipeline order) replaces :func:`segment_delays` for
    another datapath with the same cut names around the products (the active-rule TS-FIMM)."""
    d = _model(target)
    if isinstance(fmax_mhz, bool) or not isinstance(fmax_mhz, (int, float)) or \
            not 1 <= fmax_mhz <= 1000:
        raise ValueError(f"fmax must be a clock frequency in MHz in [1, 1000], not {fmax_mhz!r}")
    budget = 1000.0 / fmax_mhz - d.reg_ns
    segs = (segment_delays(plan, divider, target, controller=controller) if segments is None
            else list(segments))
    enabled = []
    stage_ns = []
    acc = 0.0
    prev = None
    limited = False
    worst = (0.0, "in")
    always = ALWAYS[target]
    if "t1" in always and "t1" not in [c for c, _ in segs]:
        always = tuple("wm_p" if c == "t1" else c for c in always)
    for cut, ns in segs:
        if acc > 0 and acc + ns > budget and prev is not None and prev not in enabled:
            enabled.append(prev)
            stage_ns.append(acc + d.reg_ns)
            worst = max(worst, (acc + d.reg_ns, prev))
            acc = 0.0
        acc += ns
        if ns > budget:
            limited = True
        if cut in always:
            enabled.append(cut)
            stage_ns.append(acc + d.reg_ns)
            worst = max(worst, (acc + d.reg_ns, cut))
            acc = 0.0
        prev = cut
    order = [c for c, _ in segs]
    if not any(c in _DEEP or (c[0] == "t" and c[1:].isdigit()) for c in enabled):
        # the segment model assumes the deep OFM (DM beside NM): make sure it is the one built
        enabled.append("wm_p")
    enabled = sorted(set(enabled), key=order.index)
    return Placement(target=target, fmax_mhz=float(fmax_mhz), stages=tuple(enabled),
                     stage_ns=tuple(stage_ns), slowest_ns=worst[0], slowest_after=worst[1],
                     limited=limited)
