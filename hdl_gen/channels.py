"""Many Fuzzy-PI controllers on one core, time multiplexed: ``--channels C`` (docs/channels.md).

A Fuzzy-PI (:class:`hdl_gen.fuzzypi.FuzzyPI`) takes a new sample on every clock, a control loop
needs one every 50 µs to 1 ms. :class:`ChannelFuzzyPI` serves C independent controllers with
one IPM, one TS-FIM and one IM: each sample carries its channel number, and the two pieces of
a controller's state -- the IPM's previous error ``E_prev`` and the IM's accumulator ``R_prev``
-- are kept per channel in two memories (:class:`amaranth.lib.memory.Memory`, LUT RAM for a
small C, block RAM for a large one, :func:`state_memory`). The TS-FIM itself holds no state,
so it is shared as it is.
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.plan import GeneralControllerPlan, channel_im_plan

from .fuzzypi import ControllerParts
from .im import IM
from .pipeline import check_reset, data_register

__all__ = ["CHANNELS_RANGE", "LUTRAM_MAX_CHANNELS", "check_channels", "channel_bits",
           "state_memory", "channel_plans", "ChannelFuzzyPI"]

#: The channel counts ``--channels`` takes (1: the one-channel machine, unchanged).
CHANNELS_RANGE = (1, 4096)

#: Up to this many channels the state memories are LUT RAM (distributed), beyond it block RAM.
LUTRAM_MAX_CHANNELS = 64

#: ``ram_style`` attribute of the memories, by :func:`state_memory` (read by Yosys and Vivado).
_RAM_STYLE = {"lutram": "distributed", "bram": "block"}


def check_channels(channels) -> int:
    """``channels`` if it is an integer in :data:`CHANNELS_RANGE`, else a one-line ValueError."""
    lo, hi = CHANNELS_RANGE
    if isinstance(channels, bool) or not isinstance(channels, int) or not lo <= channels <= hi:
        raise ValueError(f"--channels must be an integer in {lo}..{hi}, not {channels!r}")
    return channels


def channel_bits(channels: int) -> int:
    """Width of ``in_ch``/``out_ch``: ceil(log2 C) bits (1 for C = 2)."""
    return max(1, (check_channels(channels) - 1).bit_length())


def state_memory(channels: int) -> str:
    """Where the per-channel state lives: ``"lutram"`` up to :data:`LUTRAM_MAX_CHANNELS`
    channels, ``"bram"`` beyond."""
    return "lutram" if check_channels(channels) <= LUTRAM_MAX_CHANNELS else "bram"


def channel_plans(plan, channels: int) -> tuple:
    """The C plans of ``plan`` (one :class:`~golden.plan.GeneralControllerPlan` for all
    channels, or a sequence of C, channel 0 first: :func:`golden.general.plan.make_channel_plans`)
    when the hardware can hold them: the channels may differ in vmin, vmax (a table read by the
    channel tag at the IM) but must share the TS-FIM and the IPM. Per-channel kp, ki or ymax are
    refused in one line (ValueError): the IPM's gains are constant shift-add networks, and
    gains that change from sample to sample would need real multipliers."""
    if isinstance(plan, GeneralControllerPlan):
        return (plan,) * channels
    if isinstance(plan, (str, bytes)) or not hasattr(plan, "__iter__"):
        raise TypeError(f"plan must be a GeneralControllerPlan (make_system_plan(system)) or "
                        f"one per channel, not {plan!r}")
    plans = tuple(plan)
    if len(plans) != channels:
        raise ValueError(f"plan must be one GeneralControllerPlan or one per channel "
                         f"({channels}), not {len(plans)}")
    for c, p in enumerate(plans):
        if not isinstance(p, GeneralControllerPlan):
            raise TypeError(f"plan[{c}] must be a GeneralControllerPlan, not {p!r}")
    first = plans[0]
    for c, p in enumerate(plans):
        if p.tsfim != first.tsfim:
            raise ValueError(f"channel {c}: its TS-FIM differs from channel 0's; the channels "
                             f"of one core share one TS-FIM")
        if p.ipm != first.ipm:
            keys = [k for k, a, b in (("kp", p.ipm.kp_q, first.ipm.kp_q),
                                      ("ki", p.ipm.ki_q, first.ipm.ki_q),
                                      ("ymax", p.ipm.y, first.ipm.y)) if a != b] or ["the IPM"]
            raise ValueError(f"--channels: channel {c} sets its own {', '.join(keys)}; per-"
                             f"channel kp, ki, ymax are not supported (the IPM's gains are "
                             f"constant shift-add networks, per-channel gains would need real "
                             f"multipliers): give them once in [fuzzypi], per channel only "
                             f"vmin, vmax")
    return plans


def _table(values, tag, shape):
    """``values[tag]``: a tree of multiplexers on the bits of ``tag``, the table padded with
    its last entry to every value of the tag (a tag >= C belongs to an ignored sample).
    Multiplexers rather than an indexed array: the Verilog is continuous assignments, so a
    simulator evaluates the table from time 0 (an ``always @*`` case on a tag that has not
    changed yet stays X in Icarus), and the case is complete without a lint waiver."""
    values = list(values) + [values[-1]] * ((1 << len(tag)) - len(values))

    def tree(vals, bit):
        if len(vals) == 1:
            return Const(vals[0], shape)
        half = len(vals) // 2
        lo, hi = vals[:half], vals[half:]
        if lo == hi:
            return tree(lo, bit - 1)
        return Mux(tag[bit], tree(hi, bit - 1), tree(lo, bit - 1))

    return tree(values, len(tag) - 1)


class ChannelFuzzyPI(ControllerParts, wiring.Component):
    """C independent Fuzzy-PI controllers time multiplexed on one IPM, TS-FIM and IM.

    Per valid sample of channel ``c`` (``in_ch = c``), the arithmetic of
    :class:`~hdl_gen.fuzzypi.FuzzyPI` on that channel's own state::

        E  = YSP - Y,   ED = E - E_prev[c]
        X0 = sat(rhu(kp_q·ED, N)),  X1 = sat(rhu(ki_q·E, N))
        VD = TSFIM(X0, X1)
        R  = sat(U(VD) + R_prev[c], vmin_q[c], vmax_q[c]);   E_prev[c] <- E,  R_prev[c] <- R

    ``vmin_q[c]``, ``vmax_q[c]`` are channel c's limits (``[[fuzzypi.channels]]``,
    :class:`golden.plan.ChannelIMPlan`): when the channels' limits differ they are a table of C
    entries, read by the channel tag one edge before the sample reaches the IM (a register of
    2·G bits beside the R memory's read); when they are all equal, constants as in
    :class:`~hdl_gen.fuzzypi.FuzzyPI`.

    ``r`` and ``out_ch`` show the R and the channel of the last result, ``out_valid`` is 1 for
    the one cycle a result appears, ``latency`` edges after its sample was taken.

    Pipeline: an input register (``in_valid``, ``in_ch``, ``ysp``, ``y``) while the E memory
    is read at ``in_ch``; the IPM (its cuts), the TS-FIM (its cuts) with the channel number
    travelling beside them in a delay line; the IM, whose R memory is read one cycle before
    the sample arrives. Both memories have a synchronous read port (so that block RAM can hold
    them) and are written in the cycle the new value is computed. Latency
    ``1 + IPM.latency + TSFIM.latency + 1``, one more than :class:`~hdl_gen.fuzzypi.FuzzyPI`'s;
    initiation interval 1 for any order of channels.

    Forwarding: a read and a write of the same channel in the same edge return the old value,
    so when a channel's sample directly follows its previous one (same channel on consecutive
    cycles) the value just computed is taken from the register beside the memory instead:
    ``E`` of the previous cycle for the IPM, the output register ``r`` for the IM. A sample two
    or more cycles later reads the memory, which then holds the value. Any order is exact:
    the same channel on every cycle, round-robin, random, with gaps; nothing stalls.

    A sample with ``in_ch >= C`` (possible when C is not a power of two) is ignored.

    Reset: after ``rst`` (and at power-up) the memories are cleared, one address per cycle,
    C cycles during which ``in_ready`` is 0 and a sample presented with ``in_valid = 1`` is
    ignored; from then on ``in_ready`` is 1 and every channel starts from ``E_prev = R_prev =
    0``. A reset also clears every sample in flight, ``r`` and ``out_ch``.

    Cost: that of one :class:`~hdl_gen.fuzzypi.FuzzyPI` (without its E_prev register; the IM
    in its paper form), plus two memories of C words (M + 1 and G bits), the input register,
    a delay line of ceil(log2 C) bits per pipeline stage, two comparators of channel numbers
    and two multiplexers, and the clear counter.

    Parameters
    ----------
    plan : GeneralControllerPlan or sequence of C GeneralControllerPlan
        As for :class:`~hdl_gen.fuzzypi.FuzzyPI`: one for all channels, or one per channel
        (:func:`golden.general.plan.make_channel_plans`), which may differ in vmin, vmax only
        (:func:`channel_plans`).
    channels : int
        C, 2 .. 4096 (:data:`CHANNELS_RANGE`; one channel is :class:`~hdl_gen.fuzzypi.FuzzyPI`).
    arch, stages, divider, rules, target, reset :
        As for :class:`~hdl_gen.fuzzypi.FuzzyPI` (``reset`` for the TS-FIM's and the IPM's
        data registers; the channel tags, the memories and their clearing always reset).
    forwarding : bool
        Build the two bypasses (default True). False leaves them out: the machine is then
        wrong whenever a channel's sample directly follows its previous one (kept to show that
        the bypasses are needed).

    Attributes
    ----------
    in_valid : In(1)
    in_ch : In(unsigned(ceil(log2 C)))
        Channel of the sample, 0 .. C - 1.
    ysp, y : In(signed(M))
    out_valid : Out(1)
    out_ch : Out(unsigned(ceil(log2 C)))
        Channel of the result on ``r``.
    r : Out(signed(G))
    in_ready : Out(1)
        0 while the memories are cleared after a reset.
    """

    def __init__(self, *, plan, channels, arch="oneshot", stages=None, divider="binary32",
                 rules="all", target=None, reset="all", forwarding=True):
        channels = check_channels(channels)
        if channels < 2:
            raise ValueError("ChannelFuzzyPI needs channels >= 2 (one channel is FuzzyPI)")
        plans = channel_plans(plan, channels)
        plan = plans[0]
        self._plans = plans
        self._im_plan = channel_im_plan(p.im for p in plans)
        if not isinstance(forwarding, bool):
            raise TypeError(f"forwarding must be a bool, not {forwarding!r}")
        self._channels = channels
        self._forwarding = forwarding
        self._build_parts(plan, arch=arch, stages=stages, divider=divider, rules=rules,
                          target=target, reset=check_reset(reset), ipm_state="port")
        self._im = IM(plan=self._im_plan.im, state="port",
                      limits="const" if self._im_plan.uniform else "port")
        ch = unsigned(channel_bits(channels))
        super().__init__({
            "in_valid": In(1),
            "in_ch": In(ch),
            "ysp": In(plan.ipm.y.shape()),
            "y": In(plan.ipm.y.shape()),
            "out_valid": Out(1),
            "out_ch": Out(ch),
            "r": Out(self._im_plan.im.r.shape()),
            "in_ready": Out(1),
        })

    @property
    def plans(self) -> tuple:
        """The C plans, channel 0 first."""
        return self._plans

    @property
    def im_plan(self):
        """The :class:`~golden.plan.ChannelIMPlan`: the IM's formats and the limits table."""
        return self._im_plan

    @property
    def channels(self) -> int:
        """C, the number of channels."""
        return self._channels

    @property
    def state_memory(self) -> str:
        """``"lutram"`` or ``"bram"`` (:func:`state_memory`)."""
        return state_memory(self._channels)

    @property
    def clear_cycles(self) -> int:
        """Cycles after a reset with ``in_ready = 0``: C."""
        return self._channels

    @property
    def forwarding(self) -> bool:
        return self._forwarding

    @property
    def latency(self):
        """Clock edges from a sample to its r: input register (1) + IPM + TS-FIMM + IM (1)."""
        return 1 + self._ipm.latency + self._tsfimm.latency + self._im.latency

    def _memory(self, m, name, shape):
        attrs = {"ram_style": _RAM_STYLE[self.state_memory]}
        mem = Memory(shape=shape, depth=self._channels, init=[], attrs=attrs)
        m.submodules[name] = mem
        return mem, mem.read_port(), mem.write_port()

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        C = self._channels
        m.submodules.ipm = ipm = self._ipm
        m.submodules.tsfimm = ts = self._tsfimm
        m.submodules.im = im = self._im
        ch_shape = self.in_ch.shape()

        # clearing after reset: address `clear_addr` <- 0 in both memories, C cycles
        clearing = Signal(init=1, name="clearing")
        clear_addr = Signal(range(C), name="clear_addr")
        with m.If(clearing):
            m.d.sync += clear_addr.eq(clear_addr + 1)
            with m.If(clear_addr == C - 1):
                m.d.sync += clearing.eq(0)
        m.d.comb += self.in_ready.eq(~clearing)

        e_mem, e_rd, e_wr = self._memory(m, "e_prev_mem", plan.ipm.e.shape())
        r_mem, r_rd, r_wr = self._memory(m, "r_prev_mem", self._im_plan.im.r.shape())

        # the input register; E_prev[in_ch] is read by the same edge
        v1 = Signal(name="in_r_valid")
        ch1 = data_register(ch_shape, name="in_r_ch")
        ysp1 = data_register(self.ysp.shape(), name="in_r_ysp")
        y1 = data_register(self.y.shape(), name="in_r_y")
        take = self.in_valid & self.in_ready
        if C < 1 << len(self.in_ch):
            take &= self.in_ch < C          # no such channel: the sample is ignored
        m.d.sync += [v1.eq(take), ch1.eq(self.in_ch),
                     ysp1.eq(self.ysp), y1.eq(self.y)]
        m.d.comb += e_rd.addr.eq(self.in_ch)

        # E = YSP - Y, ED = E - E_prev[ch]: the E of the previous cycle when it is the same
        # channel's (its write and this read were the same edge)
        e_last_valid = Signal(name="e_last_valid")
        e_last_ch = data_register(ch_shape, name="e_last_ch")
        e_last = data_register(plan.ipm.e.shape(), name="e_last")
        m.d.sync += [e_last_valid.eq(v1), e_last_ch.eq(ch1), e_last.eq(ipm.e)]
        e_fwd = e_last_valid & (e_last_ch == ch1) if self._forwarding else 0
        m.d.comb += [
            ipm.ysp.eq(ysp1),
            ipm.y.eq(y1),
            ipm.in_valid.eq(v1),
            ipm.e_prev.eq(Mux(e_fwd, e_last, e_rd.data)),
            # E_prev[ch] <- E on a valid sample
            e_wr.addr.eq(Mux(clearing, clear_addr, ch1)),
            e_wr.data.eq(Mux(clearing, 0, ipm.e)),
            e_wr.en.eq(clearing | v1),
        ]

        # VD = TSFIM(X0, X1), the channel number beside the IPM and the TS-FIM
        m.d.comb += [ts.x0.eq(ipm.x0), ts.x1.eq(ipm.x1), ts.in_valid.eq(ipm.out_valid)]
        tags = [self.in_ch, ch1]
        for k in range(ipm.latency + ts.latency):
            reg = data_register(ch_shape, name=f"ch_d{k + 1}")
            m.d.sync += reg.eq(tags[-1])
            tags.append(reg)
        im_ch = tags[-1]
        # R_prev[ch] is read one edge before the sample reaches the IM
        m.d.comb += r_rd.addr.eq(tags[-2])
        cim = self._im_plan
        if not cim.uniform:
            # vmin[ch], vmax[ch]: the table of the channels' limits, read by the same edge
            r_shape = cim.im.r.shape()
            vmin_r = data_register(r_shape, name="im_vmin")
            vmax_r = data_register(r_shape, name="im_vmax")
            m.d.sync += [vmin_r.eq(_table(cim.vmin_q, tags[-2], r_shape)),
                         vmax_r.eq(_table(cim.vmax_q, tags[-2], r_shape))]
            m.d.comb += [im.vmin.eq(vmin_r), im.vmax.eq(vmax_r)]

        # R = sat(U + R_prev[ch], vmin, vmax): the output register when the previous result
        # was the same channel's
        r_fwd = im.out_valid & (self.out_ch == im_ch) if self._forwarding else 0
        m.d.comb += [
            im.vd.eq(ts.vd),
            im.in_valid.eq(ts.out_valid),
            im.r_prev.eq(Mux(r_fwd, im.r, r_rd.data)),
            # R_prev[ch] <- R on a valid sample
            r_wr.addr.eq(Mux(clearing, clear_addr, im_ch)),
            r_wr.data.eq(Mux(clearing, 0, im.r_next)),
            r_wr.en.eq(clearing | im.in_valid),
            self.r.eq(im.r),
            self.out_valid.eq(im.out_valid),
        ]
        with m.If(im.in_valid):
            m.d.sync += self.out_ch.eq(im_ch)
        return m
