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

from amaranth.hdl import Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.plan import GeneralControllerPlan, channel_im_plan

from .bram import RAM_STYLE
from .fuzzypi import ControllerParts
from .im import IM
from .pipeline import check_reset, data_register

__all__ = ["CHANNELS_RANGE", "LUTRAM_MAX_CHANNELS", "check_channels", "channel_bits",
           "state_memory", "channel_plans", "ChannelFuzzyPI"]

#: The channel counts ``--channels`` takes (1: the one-channel machine, unchanged).
CHANNELS_RANGE = (1, 4096)

#: Up to this many channels the state memories are LUT RAM (distributed), beyond it block RAM.
LUTRAM_MAX_CHANNELS = 64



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
    travelling beside them in a delay line; the IM, whose R memory is read before the sample
    arrives. Both memories have a synchronous read port (so that block RAM can hold them) and
    are written in the cycle the new value is computed. One-shot: latency
    ``1 + IPM.latency + TSFIM.latency + 1``, one more than :class:`~hdl_gen.fuzzypi.FuzzyPI`'s,
    the E_prev read data used as they come, R_prev read one edge ahead. Pipelined
    (:attr:`registered_reads`): a second input register takes the E_prev read data, so latency
    ``2 + IPM.latency + TSFIM.latency + 1``; R_prev is read three edges ahead, registered, and
    its differences to the limits registered beside it (:meth:`_deep_im`), so that no path
    starts at a memory's output. Initiation interval 1 for any order of channels.

    Forwarding: a read and a write of the same channel in the same edge return the old value,
    and a registered read misses what is written after it, so a sample whose channel wrote a
    value the read missed takes that value from registers beside the memory instead (the
    newest first): for the IPM the E of the last cycle (and of the one before, pipelined), for
    the IM the R of the last cycle (pipelined: of the last three). Any order is exact: the
    same channel on every cycle, round-robin, random, with gaps; nothing stalls.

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
        self._target = target
        self._build_parts(plan, arch=arch, stages=stages, divider=divider, rules=rules,
                          target=target, reset=check_reset(reset), ipm_state="port")
        # a one-shot core's IM; a pipelined one builds its own (_deep_im), also latency 1
        self._im = None if self.registered_reads else IM(
            plan=self._im_plan.im, state="port",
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
    def registered_reads(self) -> bool:
        """The state memories' read data are registered before they are used (a pipelined
        core: the E_prev read takes one more input stage, the R_prev read starts one edge
        earlier); a one-shot core reads them as they come."""
        return self._ipm.latency + self._tsfimm.latency >= 2

    @property
    def latency(self):
        """Clock edges from a sample to its r: input register (1; 2 with
        :attr:`registered_reads`) + IPM + TS-FIMM + IM (1)."""
        return 1 + int(self.registered_reads) + self._ipm.latency + self._tsfimm.latency + 1

    def _memory(self, m, name, shape):
        """A state memory of C words: ``(read port, write port)`` with ``addr``, ``data``
        (and ``en``). One-shot: an inferred memory, read data one edge after the address.
        Pipelined: a :class:`hdl_gen.bram.RegisteredRAM` (read data two edges after the
        address, from a register: on ECP5 block RAM the DP16KD's own)."""
        if self.registered_reads:
            from types import SimpleNamespace

            from .bram import RegisteredRAM

            ram = RegisteredRAM(width=shape.width, depth=self._channels,
                                style=self.state_memory, target=self._target)
            m.submodules[name] = ram
            rd = SimpleNamespace(addr=ram.r_addr, data=ram.r_data.as_signed()
                                 if shape.signed else ram.r_data)
            return rd, SimpleNamespace(addr=ram.w_addr, data=ram.w_data, en=ram.w_en)
        attrs = {"ram_style": RAM_STYLE[self.state_memory]}
        mem = Memory(shape=shape, depth=self._channels, init=[], attrs=attrs)
        m.submodules[name] = mem
        return mem.read_port(), mem.write_port()

    def _forward(self, m, name, valid, ch, value, read, *, depth, shape, ahead=None):
        """``read`` (the memory's value for channel ``ch``), or the ``value`` a valid sample of
        the same channel wrote in one of the ``depth`` cycles before, which the read missed:
        registers ``<name>_last<k>`` (valid, channel, value), the newest first. ``ahead``: the
        channel of the next cycle's sample; the matches are then computed a cycle early and
        registered (``<name>_hit<k>``), so that the selection is a multiplexer on registers."""
        if not self._forwarding:
            return read
        out = read
        last = (valid, ch, value)
        hist = []
        for k in range(1, depth + 1):
            lv = Signal(name=f"{name}_last{k}_valid")
            lc = data_register(ch.shape(), name=f"{name}_last{k}_ch")
            lx = data_register(shape, name=f"{name}_last{k}")
            if ahead is not None:
                hit = Signal(name=f"{name}_hit{k}")
                m.d.sync += hit.eq(last[0] & (last[1] == ahead))
            m.d.sync += [lv.eq(last[0]), lc.eq(last[1]), lx.eq(last[2])]
            hist.append((lv & (lc == ch) if ahead is None else hit, lx))
            last = (lv, lc, lx)
        for hit, lx in reversed(hist):
            out = Mux(hit, lx, out)
        return out

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        C = self._channels
        m.submodules.ipm = ipm = self._ipm
        m.submodules.tsfimm = ts = self._tsfimm
        ch_shape = self.in_ch.shape()

        # clearing after reset: address `clear_addr` <- 0 in both memories, C cycles
        clearing = Signal(init=1, name="clearing")
        clear_addr = Signal(range(C), name="clear_addr")
        with m.If(clearing):
            m.d.sync += clear_addr.eq(clear_addr + 1)
            with m.If(clear_addr == C - 1):
                m.d.sync += clearing.eq(0)
        m.d.comb += self.in_ready.eq(~clearing)

        e_rd, e_wr = self._memory(m, "e_prev_mem", plan.ipm.e.shape())
        r_rd, r_wr = self._memory(m, "r_prev_mem", self._im_plan.im.r.shape())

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
        e_prev = e_rd.data
        tags = [self.in_ch, ch1]
        if self.registered_reads:
            # a second input register, beside the memory's second read register: the path
            # from the memory (a block RAM's output) ends at a register
            v2 = Signal(name="in_r2_valid")
            ch2 = data_register(ch_shape, name="in_r2_ch")
            ysp2 = data_register(self.ysp.shape(), name="in_r2_ysp")
            y2 = data_register(self.y.shape(), name="in_r2_y")
            m.d.sync += [v2.eq(v1), ch2.eq(ch1), ysp2.eq(ysp1), y2.eq(y1)]
            v1, ch1, ysp1, y1 = v2, ch2, ysp2, y2
            tags.append(ch2)

        # E = YSP - Y, ED = E - E_prev[ch]. A write and a read of one address at the same
        # edge read the old value, so the E of a sample of the same channel written since the
        # read comes from the registers beside the memory: the last cycle's (and, with
        # registered reads, the one before), the newest first
        e_prev = self._forward(m, "e", v1, ch1, ipm.e, e_prev,
                               depth=1 + int(self.registered_reads), shape=plan.ipm.e.shape(),
                               ahead=tags[-2] if self.registered_reads else None)
        m.d.comb += [
            ipm.ysp.eq(ysp1),
            ipm.y.eq(y1),
            ipm.in_valid.eq(v1),
            ipm.e_prev.eq(e_prev),
            # E_prev[ch] <- E on a valid sample
            e_wr.addr.eq(Mux(clearing, clear_addr, ch1)),
            e_wr.data.eq(Mux(clearing, 0, ipm.e)),
            e_wr.en.eq(clearing | v1),
        ]

        # VD = TSFIM(X0, X1), the channel number beside the IPM and the TS-FIM
        m.d.comb += [ts.x0.eq(ipm.x0), ts.x1.eq(ipm.x1), ts.in_valid.eq(ipm.out_valid)]
        for k in range(ipm.latency + ts.latency):
            reg = data_register(ch_shape, name=f"ch_d{k + 1}")
            m.d.sync += reg.eq(tags[-1])
            tags.append(reg)
        im_ch = tags[-1]
        if self.registered_reads:
            self._deep_im(m, ts, tags, r_rd, r_wr, clearing, clear_addr)
            return m
        m.submodules.im = im = self._im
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

        # R = sat(U + R_prev[ch], vmin, vmax), R_prev forwarded as E_prev is
        r_prev = self._forward(m, "r", ts.out_valid, im_ch, im.r_next, r_rd.data, depth=1,
                               shape=cim.im.r.shape())
        m.d.comb += [
            im.vd.eq(ts.vd),
            im.in_valid.eq(ts.out_valid),
            im.r_prev.eq(r_prev),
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

    def _deep_im(self, m, ts, tags, r_rd, r_wr, clearing, clear_addr):
        """The IM of a pipelined core: R = sat(U + R_prev[ch], vmin[ch], vmax[ch]) with the
        comparisons beside the adder (:class:`hdl_gen.im.IM`'s parallel form, per channel).

        R_prev[ch] is read four edges before the sample reaches the IM (cycle t), registered,
        and its two differences ``P1 = R_prev - vmax - 1``, ``P2 = R_prev - vmin`` registered
        beside it. Every result keeps its triple (R, R - vmax - 1, R - vmin) for four cycles
        (``h1`` .. ``h4``) and is written to the memory from ``h1``, one edge after it is
        computed. The read misses the results of cycles t - 5 .. t - 1: in cycle t - 2 the
        matches of the first four with the sample's channel are registered, in cycle t - 1
        the newest matching triple (else the memory's) is registered as ``other``, with
        ``sel1``: whether the result of cycle t - 1 is its channel's. The loop in cycle t is
        then one multiplexer (the last result or ``other``), three adders side by side (V = U + R_prev, U + P1, U + P2) and a
        multiplexer on their signs: the arithmetic of the paper's form, exactly."""
        cim = self._im_plan
        plan = cim.im
        C = self._channels
        im_ch = tags[-1]
        valid = ts.out_valid
        r_shape = plan.r.shape()
        w = plan.v.width + 2
        d_shape = signed(w)
        # the channel's limits and the constants of a saturated result, from the table (or
        # the plan's constants): read by the tag three edges ahead, registered (``pre``, for
        # the differences in cycle t - 2) and passed on to cycle t (``now``)
        consts = {"vmax": [int(v) for v in cim.vmax_q], "vmin": [int(v) for v in cim.vmin_q]}
        consts["vmax1"] = [hi + 1 for hi in consts["vmax"]]
        consts["k1"] = [hi - lo for hi, lo in zip(consts["vmax"], consts["vmin"])]
        consts["k2"] = [lo - hi - 1 for hi, lo in zip(consts["vmax"], consts["vmin"])]
        pre, now = {}, {}
        for key, vals in consts.items():
            if cim.uniform:
                pre[key] = now[key] = Const(vals[0], d_shape)
                continue
            pre[key] = data_register(d_shape, name=f"im_pre_{key}")
            mid = data_register(d_shape, name=f"im_mid_{key}")
            now[key] = data_register(d_shape, name=f"im_{key}")
            m.d.sync += [pre[key].eq(_table(vals, tags[-4], d_shape)), mid.eq(pre[key]),
                         now[key].eq(mid)]

        # R_prev[ch]: read in cycle t - 4 (its data in t - 2, from the memory's register),
        # with its differences P1 = R_prev - vmax - 1 and P2 = R_prev - vmin registered (t - 2)
        m.d.comb += r_rd.addr.eq(tags[-5])
        r_q0 = r_rd.data
        mem = tuple(data_register(v, name=f"r_prev_{n}")
                    for v, n in ((r_shape, "r"), (d_shape, "p1"), (d_shape, "p2")))
        m.d.sync += [mem[0].eq(r_q0), mem[1].eq(r_q0 - pre["vmax1"]),
                     mem[2].eq(r_q0 - pre["vmin"])]

        # the triples of the last four results (h1: cycle t' - 1 .. h4: t' - 4, in cycle t')
        new = (Signal(r_shape, name="r_new"), Signal(d_shape, name="r_new_p1"),
               Signal(d_shape, name="r_new_p2"))
        hist, last = [], (valid, im_ch, new)
        for k in (1, 2, 3, 4):
            hv = Signal(name=f"r_h{k}_valid")
            hc = data_register(im_ch.shape(), name=f"r_h{k}_ch")
            hx = tuple(data_register(v.shape(), name=f"r_h{k}_{n}")
                       for v, n in zip(new, ("r", "p1", "p2")))
            m.d.sync += [hv.eq(last[0]), hc.eq(last[1])] + [h.eq(v) for h, v in zip(hx, last[2])]
            last = (hv, hc, hx)
            hist.append(last)
        fwd = self._forwarding
        # in cycle t - 2, for the sample at the IM in cycle t (its tag tags[-3] then): which of
        # the results of cycles t - 5 .. t - 2 (the read missed them: each is written one edge
        # after it) are its channel's; in cycle t - 1 (tags[-2]): whether the result of cycle
        # t - 1 is
        ahead = [(valid, im_ch)] + [(hv, hc) for hv, hc, _ in hist[:3]]
        hits = []
        for k, (hv, hc) in enumerate(ahead, 1):
            hit = Signal(name=f"r_hit{k}")
            m.d.sync += hit.eq(hv & (hc == tags[-3]) if fwd else 0)
            hits.append(hit)
        sel1 = Signal(name="r_sel1")
        m.d.sync += sel1.eq(valid & (im_ch == tags[-2]) if fwd else 0)
        # cycle t - 1: the newest of those (h1 .. h4 now), else the memory's (``other``)
        cand = mem
        for hit, (_, _, hx) in reversed(list(zip(hits, hist))):
            cand = tuple(Mux(hit, h, c) for h, c in zip(hx, cand))
        other = tuple(data_register(v.shape(), name=f"r_other_{n}")
                      for v, n in zip(new, ("r", "p1", "p2")))
        m.d.sync += [o.eq(c) for o, c in zip(other, cand)]
        # cycle t: the result of cycle t - 1 if it is the channel's, else ``other``
        prev = tuple(Mux(sel1, h, o) for h, o in zip(hist[0][2], other))

        # V = U + R_prev, U + P1 >= 0: V > vmax, U + P2 < 0: V < vmin
        u = ts.vd
        if plan.u_shift or plan.u_offset:
            u = Signal(plan.u.shape(), name="u")
            m.d.comb += u.eq((ts.vd << plan.u_shift) + plan.u_offset)
        v = Signal(plan.v.shape(), name="v")
        t_hi = Signal(d_shape, name="v_minus_vmax1")
        t_lo = Signal(d_shape, name="v_minus_vmin")
        m.d.comb += [v.eq(u + prev[0]), t_hi.eq(u + prev[1]), t_lo.eq(u + prev[2])]
        over, under = ~t_hi[-1], t_lo[-1]
        with m.If(over):
            m.d.comb += [new[0].eq(now["vmax"]), new[1].eq(-1), new[2].eq(now["k1"])]
        with m.Elif(under):
            m.d.comb += [new[0].eq(now["vmin"]), new[1].eq(now["k2"]), new[2].eq(0)]
        with m.Else():
            m.d.comb += [new[0].eq(v), new[1].eq(t_hi), new[2].eq(t_lo)]
        m.d.comb += [
            # R_prev[ch] <- R one edge after the result, from its register h1 (the path
            # into the block RAM starts at a register)
            r_wr.addr.eq(Mux(clearing, clear_addr, hist[0][1])),
            r_wr.data.eq(Mux(clearing, 0, hist[0][2][0])),
            r_wr.en.eq(clearing | hist[0][0]),
        ]
        with m.If(valid):
            m.d.sync += [self.r.eq(new[0]), self.out_ch.eq(im_ch)]
        m.d.sync += self.out_valid.eq(valid)

