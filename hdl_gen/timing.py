"""Cuts placed for a target clock: a per-target delay model and a placer that knows no design.

The approach of FloPoCo's target frequency: each block states its segments for a target -- the
cut points of its datapath in pipeline order and the estimated delay of the logic that ends at
each, from the widths of its plan and the delay model of that target -- and the generator
enables just enough cuts for every stage to fit the period. :func:`place` walks such a
statement (:class:`Segments`), accumulating the delay of each segment, and enables the cut
before a segment that would overflow the budget (period − register overhead). A single segment
longer than the budget cannot be split: it is reported as the limit. The statements are the
blocks' own: :func:`hdl_gen.general_timing.general_segments` (the TS-FIM),
:func:`hdl_gen.general_active.active_general_segments` (its active-rule variant), built from
the parts' statements (:func:`hdl_gen.quotient.quotient_segments`), and
:func:`hdl_gen.ipm.with_ipm` (the IPM of a Fuzzy-PI before them).

The delay model (:data:`MODELS`) is an ESTIMATE in nanoseconds, not a timing analysis:

- ``add(w)``: a w-bit carry-chain adder, subtractor or comparator, ``carry_ns + w·bit_ns``
  (entry, exit and one net included);
- ``lut``: one level of LUT logic with its net (a 2:1 multiplexer, a small OR);
- ``mul``: one hard multiplier, combinational, with its nets (ECP5 MULT18X18D 18 x 18 as Yosys
  maps it, without its registers; Virtex-6 DSP48E1 25 x 18);
- ``reg``: clock-to-out plus setup of a flip-flop;
- ``mul_route``: the net from the fabric registers to a hard multiplier site (the multipliers
  sit in DSP columns, away from the logic that drives them). On a target that has it a design
  states a segment of its own holding that net, closed by a register in front of each
  multiplier, so the placer can put the register beside the multiplier; ``0``: the multiplier
  delay includes its nets;
- ``dsp_in``, ``dsp_mul``, ``dsp_out``, ``dsp_p``: a hard multiplier with its own input,
  pipeline and output registers (:class:`hdl_gen.dsp.RegisteredMultiplier`, a design placed
  for a clock): the net from the fabric to its input register, the multiplication from there to
  its pipeline register, the pipeline register to the output register (both inside the block,
  short), and what its output register's clock-to-out and net to the fabric add to ``reg``;
- ``ram_out``: a table read registered inside a block RAM (Yosys merges a register after a ROM
  read into an ECP5 DP16KD) to the fabric register after it; a design states it as a segment of
  its own, so no logic follows the block RAM's slow output in the same stage;
- ``cmp(w)``: a w-bit comparison whose result selects a word (min/max: the comparison, then
  a multiplexer per bit on its result), ``add(w) + cmp_ns``.

The ``ecp5`` figures are calibrated on nextpnr-ecp5 post-route critical paths of TS-FIMM
placements (``reports/synth_deep_notes.md``): a stage of two fixed-divider steps at N = 8
measured 10.3 ns (0.5 ns clock-to-out, per step about 2.5 ns of net into the carry chain, 0.45
ns + 0.035 ns/bit in it, 1.3 ns of net and a 0.24 ns LUT4 with its net), hence 2.2 ns + 0.08
ns/bit per adder and 1.35 ns per LUT level (1.5 since the 1,024-channel Fuzzy-PI's routed paths,
below); one MULT18X18D stage is 3.9 ns in the multiplier plus its nets (about 134 MHz alone,
none of its registers used); the net from the O_g/Z_g registers to 49 multipliers spread over
the DSP columns measured 5.0-5.8 ns (``mul_route``); a DP16KD read measured 5.83 ns clock-to-out
and 2.94 ns of net to the next cell (``ram_out``; a general TS-FIM with nine smooth-MF tables at
N = 12, ``reports/general_fmax.md``). The registered MULT18X18D (``dsp_*``, nextpnr times its
input registers as endpoints and its output register as a start point, its inside not at all):
the net to its input registers as ``mul_route``; 2.6 ns from them to the pipeline register and
1.0 ns on to the output register (the multiplier alone about 380 MHz with all its registers,
prjtrellis speed 6), estimates; its output register 1.0 ns beyond a slice's clock-to-out and net
(the P output's net to the fabric measured 1.9 ns unregistered). With them the TS-FIMM N = 16, T
= 10 active-rule machine at ``--fmax 200`` went from 121.0 to 122.5 MHz post-route, its critical
path no longer through a multiplier but in the OM's min tree (8.2 ns). The 1,024-channel
Fuzzy-PI (N = 16, T = 10, active rules, 150 MHz; ``reports/synth.md``, "Many controllers on one
core") showed two of these figures optimistic: the membership stage's comparison of rise and
fall (17 bits) and its multiplexer, 5.89 ns estimated, routed 7.28 ns, with two LUT levels
between the carry chain and the register where the estimate had one (``cmp_ns``, a LUT level:
the comparison's result leaves the chain through a LUT before it selects), and, with that cut
placed, the multiplexer and the active machine's degree selection (four LUT levels, 5.4 ns
estimated) routed 6.45 ns after the register, 1.6 ns per level (``lut_ns`` 1.35 -> 1.5). With
both the placer cuts the membership stage at 150 MHz (``mfm_5`` and ``mfm``) and the core
reached 154.2 MHz (143.9 before). A degree's net to the rules that read it (the all-rule
machine's rules spread over the die beside their 91 MULT18X18D) routed 5.03 and 6.40 ns in two
placements (``reports/synth_dsp_notes.md``): ``fan_ns``, the net from a register to its copies
one per reader (:func:`hdl_gen.general_timing.fans_out`), 5.0 ns (4.0 at first, which let the
150 MHz placement put that net and the degree's last step in one stage).

The ``xc6v`` ones from the cell delays of :mod:`synth.v6_timing` (Yosys's Artix-7 data) at its
300 ps per net (the estimate the Virtex-6 figures are stated in): a LUT level 0.75 ns (the
slower LUT6 inputs, 0.4-0.64 ns, and its net), an adder 1.1 ns of entry (S → CO[3] 0.53 ns) and
exit (CI → O 0.33 ns) with its net plus 0.03 ns per bit (CI → CO[3] 0.11 ns per CARRY4), a
register 0.5 ns (clock-to-out 0.3 ns and its net); the earlier 0.6 / 0.9 / 0.35 ns let the
placer put a carry chain and three LUT levels in one stage that the estimate put at 5.05 ns.

What the model does not hold, the structure does (a design placed for a clock; nextpnr's
routed paths showed each of these as the limit in turn): data registers without reset
(the ``reset="control"`` parameter of the blocks, :mod:`hdl_gen.pipeline`), so ``rst`` is a
net to the valid strobes only;
the registers in front of the multipliers kept one per reader (:func:`hdl_gen.pipeline.
keep_registers`; on the all-rule ECP5 machine its fan-out copies,
:func:`hdl_gen.general_timing.fans_out`); on ECP5 the multiplier operands in 17-bit tiles
for its 18 x 18 blocks
(:func:`hdl_gen.general_timing.tile_bits`).
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["TARGETS", "MODELS", "DelayModel", "Segments", "Placement", "place", "model",
           "log4"]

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
    ram_out_ns: float = 0.0     #: a block RAM's registered read to a fabric register (0: none)
    dsp_in_ns: float = 0.0      #: the net to a registered multiplier's input register
    dsp_mul_ns: float = 0.0     #: its input register to its pipeline register (inside)
    dsp_out_ns: float = 0.0     #: its pipeline register to its output register (inside)
    dsp_p_ns: float = 0.0       #: its output register's clock-to-out and net, beyond ``reg``
    cmp_ns: float = 0.0         #: a comparison's result into the word it selects, beyond ``add``
    fan_ns: float = 0.0         #: a register's net to its copies, one per reader

    def add(self, w: int) -> float:
        return self.carry_ns + w * self.bit_ns

    def cmp(self, w: int) -> float:
        """A w-bit comparison whose result selects a word (the multiplexers after it):
        ``add(w)`` and ``cmp_ns``."""
        return self.add(w) + self.cmp_ns

    def lut(self, levels: float = 1) -> float:
        return self.lut_ns * levels


#: The delay models, by target.
MODELS = {
    "ecp5": DelayModel(name="ecp5 (nextpnr LFE5U-85F speed 6, LUT4 + CCU2C + MULT18X18D)",
                       device="LFE5U-85F-6BG381C", lut_ns=1.5, carry_ns=2.2, bit_ns=0.08,
                       mul_ns=6.2, mul_a=18, mul_b=18, reg_ns=0.9, mul_route_ns=5.8,
                       ram_out_ns=8.8, dsp_in_ns=5.8, dsp_mul_ns=2.6, dsp_out_ns=1.0,
                       dsp_p_ns=1.0, cmp_ns=1.5, fan_ns=5.0),
    "xc6v": DelayModel(name="xc6v (Yosys xilinx cells_sim delays, 300 ps per net; LUT6 + CARRY4 "
                            "+ DSP48E1)",
                       device="xc6vlx240t-1ff1156", lut_ns=0.75, carry_ns=1.1, bit_ns=0.03,
                       mul_ns=3.3, mul_a=25, mul_b=18, reg_ns=0.5, dsp_in_ns=0.45,
                       dsp_mul_ns=1.45, dsp_out_ns=1.3, dsp_p_ns=0.45),
}


def _model(target) -> DelayModel:
    if target not in MODELS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}, not {target!r}")
    return MODELS[target]


def log4(w: int) -> int:
    """LUT4 levels of a w-input function (an OR, a zero detect, a ROM address decode)."""
    return max(1, math.ceil(math.log(max(w, 2), 4)))


def model(target) -> DelayModel:
    """The :class:`DelayModel` of ``target`` (one of :data:`TARGETS`), else ValueError."""
    return _model(target)


@dataclasses.dataclass(frozen=True)
class Segments:
    """What a design states for :func:`place` on one target.

    Attributes
    ----------
    cuts : tuple of (str, float)
        ``(cut, ns)`` in pipeline order: the estimated delay of the logic that ends at each
        cut point (from the previous one).
    always : tuple of str
        Cuts every placement enables (the design's input and output registers, ...).
    ensure : tuple of ((str, ...), str)
        ``(alternatives, default)``: when no cut of ``alternatives`` is enabled, ``default``
        is (a structure the segment delays assume, built only when one of those cuts is).
    """

    cuts: tuple
    always: tuple = ()
    ensure: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "cuts", tuple((str(c), float(ns)) for c, ns in self.cuts))
        names = [c for c, _ in self.cuts]
        if len(set(names)) != len(names):
            raise ValueError(f"segments: repeated cut in {names}")
        for c in tuple(self.always) + tuple(d for _, d in self.ensure):
            if c not in names:
                raise ValueError(f"segments: cut {c!r} is not one of {names}")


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


def place(segments, *, target, fmax_mhz) -> Placement:
    """Enable the cuts of a design so that every stage fits ``1000 / fmax_mhz`` ns on
    ``target`` (estimated).

    ``segments`` is the design's statement (:class:`Segments`, or a plain sequence of
    ``(cut, ns)`` pairs in pipeline order): the placer walks it, accumulating the delay of each
    segment, and enables the cut before a segment that would overflow the budget
    (period − register overhead), every cut of ``segments.always``, and the default of each
    ``segments.ensure`` entry none of whose alternatives it enabled. It knows nothing else of
    the design."""
    d = _model(target)
    if isinstance(fmax_mhz, bool) or not isinstance(fmax_mhz, (int, float)) or \
            not 1 <= fmax_mhz <= 1000:
        raise ValueError(f"fmax must be a clock frequency in MHz in [1, 1000], not {fmax_mhz!r}")
    if not isinstance(segments, Segments):
        segments = Segments(cuts=tuple(segments))
    budget = 1000.0 / fmax_mhz - d.reg_ns
    segs = segments.cuts
    enabled = []
    stage_ns = []
    acc = 0.0
    prev = None
    limited = False
    worst = (0.0, "in")
    always = segments.always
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
    for alternatives, default in segments.ensure:
        if not any(c in alternatives for c in enabled):
            enabled.append(default)
    enabled = sorted(set(enabled), key=order.index)
    return Placement(target=target, fmax_mhz=float(fmax_mhz), stages=tuple(enabled),
                     stage_ns=tuple(stage_ns), slowest_ns=worst[0], slowest_after=worst[1],
                     limited=limited)


def with_loop(placement, name: str, ns: float) -> Placement:
    """``placement`` with a loop of the design that no cut shortens, ``ns`` estimated
    (register included), as one more stage ``name``: the slowest stage if it is slower than
    every other, ``limited`` if it exceeds the period. The enabled cuts are unchanged."""
    worst = max((placement.slowest_ns, placement.slowest_after), (float(ns), str(name)))
    return dataclasses.replace(placement, stage_ns=placement.stage_ns + (float(ns),),
                               slowest_ns=worst[0], slowest_after=worst[1],
                               limited=placement.limited or ns > 1000.0 / placement.fmax_mhz)
