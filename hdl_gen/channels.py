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

from amaranth.hdl import Cat, Const, Module, Mux, Shape, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.plan import GeneralControllerPlan, channel_im_plan

from .bram import RAM_STYLE
from .fuzzypi import ControllerParts
from .im import IM
from .ipm import ipm_gains
from .pipeline import check_reset, data_register

__all__ = ["CHANNELS_RANGE", "LUTRAM_MAX_CHANNELS", "MAX_GAINS", "check_channels", "channel_bits",
           "state_memory", "channel_plans", "ChannelFuzzyPI"]

#: The channel counts ``--channels`` takes (1: the one-channel machine, unchanged).
CHANNELS_RANGE = (1, 4096)

#: Up to this many channels the state memories are LUT RAM (distributed), beyond it block RAM.
LUTRAM_MAX_CHANNELS = 64

#: Most distinct values of kp (and of ki) among the channels of one core: each is a shift-add
#: network of its own (a few adders), the sample's channel selects its result.
MAX_GAINS = 16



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
    channel tag at the IM) and in kp, ki (one shift-add network per distinct gain, the
    channel's selected, :class:`hdl_gen.ipm.IPMGains`), but must share the TS-FIM and the
    IPM's formats (one ymax: :func:`golden.general.plan.make_channel_plans` sizes every
    channel's IPM for the widest); more than :data:`MAX_GAINS` distinct values of one gain are
    refused in one line (ValueError)."""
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
    gains = ipm_gains(p.ipm for p in plans)
    for name, lanes in zip(("kp", "ki"), gains.lanes):
        if lanes > MAX_GAINS:
            raise ValueError(f"--channels: the channels have {lanes} distinct {name} values; a "
                             f"core holds at most {MAX_GAINS} (one shift-add network each): "
                             f"give channels that share a gain the same {name}")
    return plans


def _registered_reads(ipm_latency: int, tsfim_latency: int) -> bool:
    """Whether a channel core of these latencies registers its state memories' read data
    (:attr:`ChannelFuzzyPI.registered_reads`): a pipelined one, two or more edges."""
    return ipm_latency + tsfim_latency >= 2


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


def _select_const(a, b, sel, nsel, shape):
    """``sel ? a : b`` for two constants ``a``, ``b`` of ``shape``, given ``nsel == ~sel``: bit by
    bit a constant, ``sel`` or ``nsel`` (no logic)."""
    a, b = (Const.cast(Const(v, shape) if isinstance(v, int) else v).value for v in (a, b))
    bits = []
    for i in range(shape.width):
        x, y = (a >> i) & 1, (b >> i) & 1
        bits.append(Const(x, 1) if x == y else (sel if x else nsel))
    return Cat(*bits).as_signed()


class ChannelFuzzyPI(ControllerParts, wiring.Component):
    """C independent Fuzzy-PI controllers time multiplexed on one IPM, TS-FIM and IM.

    Per valid sample of channel ``c`` (``in_ch = c``), the arithmetic of
    :class:`~hdl_gen.fuzzypi.FuzzyPI` on that channel's own state::

        E  = YSP - Y,   ED = E - E_prev[c]
        X0 = sat(rhu(kp_q[c]·ED, N)),  X1 = sat(rhu(ki_q[c]·E, N))
        VD = TSFIM(X0, X1)
        R  = sat(U(VD) + R_prev[c], vmin_q[c], vmax_q[c]);   E_prev[c] <- E,  R_prev[c] <- R

    ``vmin_q[c]``, ``vmax_q[c]`` are channel c's limits (``[[fuzzypi.channels]]``,
    :class:`golden.plan.ChannelIMPlan`): when the channels' limits differ they are a table of C
    entries, read by the channel tag one edge before the sample reaches the IM (a register of
    2·G bits beside the R memory's read); when they are all equal, constants as in
    :class:`~hdl_gen.fuzzypi.FuzzyPI`. ``kp_q[c]``, ``ki_q[c]`` likewise: when the channels'
    gains differ, the IPM has one shift-add network per distinct gain and the channel's index
    (a table read by the tag at the IPM's input) selects its result
    (:class:`hdl_gen.ipm.IPMGains`); when they are all equal, one network.

    ``r`` and ``out_ch`` show the R and the channel of the last result, ``out_valid`` is 1 for
    the one cycle a result appears, ``latency`` edges after its sample was taken.

    Pipeline: an input register (``in_valid``, ``in_ch``, ``ysp``, ``y``) while the E memory
    is read at ``in_ch``; the IPM (its cuts), the TS-FIM (its cuts) with the channel number
    travelling beside them in a delay line; the IM, whose R memory is read before the sample
    arrives. Both memories have a synchronous read port (so that block RAM can hold them).
    One-shot: latency ``1 + IPM.latency + TSFIM.latency + 1``, one more than
    :class:`~hdl_gen.fuzzypi.FuzzyPI`'s, the E_prev read data used as they come, R_prev read
    one edge ahead, both memories written in the cycle the new value is computed. Pipelined
    (:attr:`registered_reads`): a second input register takes the E_prev read data, so latency
    ``2 + IPM.latency + TSFIM.latency + 1``; R_prev is read four edges ahead, registered, and
    its differences to the limits registered beside it (:meth:`_deep_im`), and R is written
    one edge after it is computed, from the result's register, so that no path starts at a
    memory's output; E is written from a register too into block RAM (a path into a DP16KD
    starts at a register), as it is computed into LUT RAM; into LUT RAM in banks the R_prev
    memory holds R - vmin (:attr:`r_offset_words`), written from the result's register
    through a multiplexer without an adder; a memory of R words takes R without the clearing's
    multiplexer when R = 0 lies within channel 0's limits (during the clearing the result's
    register holds its reset value, R = 0, the word the clearing writes). Initiation interval
    1 for any order of channels.

    Forwarding: a read and a write of the same channel in the same edge return the old value,
    and a registered read misses what is written after it, so a sample whose channel wrote a
    value the read missed takes that value from registers beside the memory instead (the
    newest first): for the IPM the E of the last cycle (pipelined: of the last two, into block RAM three), for
    the IM the R of the last cycle (pipelined: of the last five). Any order is exact: the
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
        (:func:`golden.general.plan.make_channel_plans`), which may differ in kp, ki, vmin,
        vmax (:func:`channel_plans`).
    channels : int
        C, 2 .. 4096 (:data:`CHANNELS_RANGE`; one channel is :class:`~hdl_gen.fuzzypi.FuzzyPI`).
    arch, stages, divider, rules, target, reset :
        As for :class:`~hdl_gen.fuzzypi.FuzzyPI` (``reset`` for the TS-FIM's and the IPM's
        data registers, and for the registers of the core that are only read beside a valid
        bit: the input registers, the channel tags, the forwarding's and the IM's data; the
        valid bits, the last result's register, ``out_ch``, the memories and their clearing
        always reset). Placed for a clock (``reset="control"``) ``rst`` is thus a net to
        about a hundred flip-flops at C = 1,024, not 660.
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
                 rules="all", target=None, reset="all", forwarding=True, pi_fields=None):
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
        # the IM's and the forwarding's data registers (read only beside a valid bit) reset
        # as the IPM's and the TS-FIM's
        self._reset = check_reset(reset)
        # (gain fields, --tunable all: one gain lane, its factor the channel's field)
        self._gains = ipm_gains(plan.ipm if pi_fields is not None else [p.ipm for p in plans])
        init = None
        if pi_fields is not None:
            if pi_fields.limits:
                raise ValueError("pi_fields: a channel core's limits are not fields")
            init = {}
            for c in range(pi_fields.sets):
                kp, ki = pi_fields.names(c)
                init.update({kp: plans[c].ipm.kp_q, ki: plans[c].ipm.ki_q})
        # a retunable TS-FIM (one set of its parameters for every channel) takes its samples
        # after the input register(s) and the IPM (its bank bit is the bank of the edge
        # that accepted the sample, docs/tunable.md)
        self._build_parts(plan, arch=arch, stages=stages, divider=divider, rules=rules,
                          target=target, reset=self._reset, ipm_state="port",
                          gains=self._gains,
                          input_edges=lambda ipm, ts: 1 + int(_registered_reads(ipm, ts)),
                          pi_fields=pi_fields, pi_init=init)
        # a one-shot core's IM; a pipelined one builds its own (_deep_im), also latency 1
        self._im = None if self.registered_reads else IM(
            plan=self._im_plan.im, state="port",
            limits="const" if self._im_plan.uniform else "port")
        ch = unsigned(channel_bits(channels))
        super().__init__(self._with_bus({
            "in_valid": In(1),
            "in_ch": In(ch),
            "ysp": In(plan.ipm.y.shape()),
            "y": In(plan.ipm.y.shape()),
            "out_valid": Out(1),
            "out_ch": Out(ch),
            "r": Out(self._im_plan.im.r.shape()),
            "in_ready": Out(1),
        }))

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
        return _registered_reads(self._ipm.latency, self._tsfimm.latency)

    @property
    def latency(self):
        """Clock edges from a sample to its r: input register (1; 2 with
        :attr:`registered_reads`) + IPM + TS-FIMM + IM (1)."""
        return 1 + int(self.registered_reads) + self._ipm.latency + self._tsfimm.latency + 1

    def im_loop_delay(self, target):
        """Estimated delay (ns, register included, :mod:`hdl_gen.timing`'s model of ``target``)
        of the IM's one-cycle loop for a channel that follows itself, which no cut shortens:
        pipelined, the register of R_prev's pair, the adder U + P (:attr:`im_pair_shape`'s
        width), the multiplexer on P's signs and the one that loads the register (two LUT levels). None
        for a one-shot core (its IM is :class:`hdl_gen.im.IM` on the memory's read)."""
        if not self.registered_reads:
            return None
        from .timing import model

        d = model(target)
        return d.add(self.im_pair_shape.width) + d.lut(2) + d.reg_ns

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
            lc = data_register(ch.shape(), name=f"{name}_last{k}_ch", reset=self._reset)
            lx = data_register(shape, name=f"{name}_last{k}", reset=self._reset)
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
        m.submodules.ipm = ipm = self._ipm
        m.submodules.tsfimm = ts = self._tsfimm
        clearing, clear_addr = self._clearing(m)
        e_rd, e_wr = self._memory(m, "e_prev_mem", self._plan.ipm.e.shape())
        r_rd, r_wr = self._memory(m, "r_prev_mem", self.r_word_shape)
        tags = self._input_ipm(m, ipm, e_rd, e_wr, clearing, clear_addr)

        # VD = TSFIM(X0, X1), the channel number beside the IPM and the TS-FIM
        m.d.comb += [ts.x0.eq(ipm.x0), ts.x1.eq(ipm.x1), ts.in_valid.eq(ipm.out_valid)]
        # (pipelined: and its valid bit, a copy of the IPM's and the TS-FIM's, whose value
        # one edge before the IM the forwarding uses)
        valids = [ipm.in_valid]
        for k in range(ipm.latency + ts.latency):
            reg = data_register(self.in_ch.shape(), name=f"ch_d{k + 1}", reset=self._reset)
            m.d.sync += reg.eq(tags[-1])
            tags.append(reg)
            if self.registered_reads:
                val = Signal(name=f"valid_d{k + 1}")
                m.d.sync += val.eq(valids[-1])
                valids.append(val)
        if self.registered_reads:
            self._deep_im(m, ts, tags, valids, r_rd, r_wr, clearing, clear_addr)
        else:
            self._oneshot_im(m, ts, tags, r_rd, r_wr, clearing, clear_addr)
        self._connect_bus(m)
        return m

    def _clearing(self, m):
        """After reset, address ``clear_addr`` <- 0 in both memories, C cycles:
        ``(clearing, clear_addr)``; ``in_ready`` is ``~clearing``."""
        C = self._channels
        clearing = Signal(init=1, name="clearing")
        clear_addr = Signal(range(C), name="clear_addr")
        with m.If(clearing):
            m.d.sync += clear_addr.eq(clear_addr + 1)
            with m.If(clear_addr == C - 1):
                m.d.sync += clearing.eq(0)
        m.d.comb += self.in_ready.eq(~clearing)
        return clearing, clear_addr

    def _input_ipm(self, m, ipm, e_rd, e_wr, clearing, clear_addr):
        """The input register(s), the E_prev memory's read, write and forwarding, and the
        IPM's inputs: the list of the channel tags so far, ``in_ch`` first, the IPM's last."""
        plan = self._plan
        C = self._channels
        ch_shape = self.in_ch.shape()
        # the input register; E_prev[in_ch] is read by the same edge
        v1 = Signal(name="in_r_valid")
        ch1 = data_register(ch_shape, name="in_r_ch", reset=self._reset)
        ysp1 = data_register(self.ysp.shape(), name="in_r_ysp", reset=self._reset)
        y1 = data_register(self.y.shape(), name="in_r_y", reset=self._reset)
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
            ch2 = data_register(ch_shape, name="in_r2_ch", reset=self._reset)
            ysp2 = data_register(self.ysp.shape(), name="in_r2_ysp", reset=self._reset)
            y2 = data_register(self.y.shape(), name="in_r2_y", reset=self._reset)
            m.d.sync += [v2.eq(v1), ch2.eq(ch1), ysp2.eq(ysp1), y2.eq(y1)]
            v1, ch1, ysp1, y1 = v2, ch2, ysp2, y2
            tags.append(ch2)

        # E = YSP - Y, ED = E - E_prev[ch]. A write and a read of one address at the same
        # edge read the old value, so the E of a sample of the same channel written since the
        # read comes from the registers beside the memory: the last cycle's (and, with
        # registered reads, the one before), the newest first
        # (pipelined into block RAM: E is written one edge after it is computed, from a
        # register, so that the path into the DP16KD starts at a register: the read misses
        # one more cycle; a LUT RAM takes E as it is computed)
        e_reg = self.registered_reads and self.state_memory == "bram"
        e_prev = self._forward(m, "e", v1, ch1, ipm.e, e_prev,
                               depth=1 + int(self.registered_reads) + int(e_reg),
                               shape=plan.ipm.e.shape(),
                               ahead=tags[-2] if self.registered_reads else None)
        wv, wc, we = v1, ch1, ipm.e
        if e_reg:
            wv = Signal(name="e_w_valid")
            wc = data_register(ch_shape, name="e_w_ch", reset=self._reset)
            we = data_register(plan.ipm.e.shape(), name="e_w", reset=self._reset)
            m.d.sync += [wv.eq(v1), wc.eq(ch1), we.eq(ipm.e)]
        for port, index in (("x0_sel", self._gains.x0_index), ("x1_sel", self._gains.x1_index)):
            if hasattr(ipm, port):
                # the channel's own gain (per-channel kp, ki): its index, read by the tag
                sel = getattr(ipm, port)
                m.d.comb += sel.eq(_table(index, ch1, sel.shape()))
        if self._pi is not None:
            # --tunable all: the gain fields (the channel's own, or one pair for all), by the
            # bank bit of the sample's acceptance (the input registers' edges ago)
            from .mux import select
            from .tunable import Params

            ts = self._tsfimm
            params = Params(ts.regbank, ts.params.select)
            params.bit = params.sample_bit(m, edges=len(tags) - 1, name="bank_ipm")
            for port, j in (("kp", 0), ("ki", 1)):
                fields = [params.get(self._pi.names(c)[j]) for c in range(self._pi.sets)]
                m.d.comb += getattr(ipm, port).eq(select(ch1, fields) if len(fields) > 1
                                                  else fields[0])
        m.d.comb += [
            ipm.ysp.eq(ysp1),
            ipm.y.eq(y1),
            ipm.in_valid.eq(v1),
            ipm.e_prev.eq(e_prev),
            # E_prev[ch] <- E on a valid sample
            e_wr.addr.eq(Mux(clearing, clear_addr, wc)),
            e_wr.data.eq(Mux(clearing, 0, we)),
            e_wr.en.eq(clearing | wv),
        ]
        return tags

    def _oneshot_im(self, m, ts, tags, r_rd, r_wr, clearing, clear_addr):
        """The IM of a one-shot core: :class:`hdl_gen.im.IM` on R_prev[ch], read one edge
        before the sample reaches it, forwarded from the last cycle's result."""
        im_ch = tags[-1]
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

    def _deep_im(self, m, ts, tags, valids, r_rd, r_wr, clearing, clear_addr):
        """The IM of a pipelined core: R = sat(U + R_prev[ch], vmin[ch], vmax[ch]) with the
        comparisons beside the adder (:class:`hdl_gen.im.IM`'s parallel form, per channel),
        its one-cycle loop a register, an adder and a multiplexer.

        A result is kept as its pair (P1, P2) = (V - vmax - 1, V - vmin) *before* the
        saturation, whose two signs say whether V > vmax or V < vmin (``r_v``); V itself is
        P1 + vmax + 1, and R = sat(V) is derived from the pair in the next cycle (the port
        ``r``, and the memory's write), so that the loop and the forwarding carry two words,
        not three. R_prev[ch] is read four edges before the sample reaches the IM (cycle t),
        registered, and its pair registered beside it. The read misses the results of cycles
        t - 5 .. t - 1, forwarded as their unsaturated pairs (:meth:`_r_forwarded`) into the
        register ``r_p``, the sample's R_prev. In cycle t two sums are computed side by side,
        U + P and U + (the pair of vmax or vmin, by P's signs), and a multiplexer on P's signs
        chooses (:meth:`_im_sums`): the arithmetic of the paper's form, exactly."""
        cim = self._im_plan
        plan = cim.im
        im_ch = tags[-1]
        valid = ts.out_valid
        r_shape = plan.r.shape()
        d_shape = self.im_pair_shape
        pre, now, last = self._im_limits(m, tags, valid, d_shape)
        names = ("p1", "p2")

        # R_prev[ch]: read in cycle t - 4 (its data in t - 2, from the memory's register),
        # its pair P1 = R_prev - vmax - 1, P2 = R_prev - vmin registered (t - 2); a memory of
        # words S = R_prev - vmin (:attr:`r_offset_words`) holds P2 itself, and P1 = S + k2
        # (k2 = vmin - vmax - 1)
        m.d.comb += r_rd.addr.eq(tags[-5])
        r_q0 = r_rd.data
        mem = tuple(data_register(d_shape, name=f"r_prev_{n}", reset=self._reset)
                    for n in names)
        if self.r_offset_words:
            m.d.sync += [mem[0].eq(r_q0 + pre["k2"]), mem[1].eq(r_q0)]
        else:
            m.d.sync += [mem[0].eq(r_q0 - pre["vmax1"]), mem[1].eq(r_q0 - pre["vmin"])]

        # the last result before its saturation, loaded on a valid sample; it resets to the
        # pair of V = 0 (with the limits ``last`` reset to: channel 0's), so that R = 0;
        # R = sat(V) with the limits of its channel, V = P1 + vmax + 1
        res = tuple(Signal(d_shape, name=f"r_v_{n}", init=-i)
                    for n, i in zip(names, (last["vmax1"].init, last["vmin"].init)))
        v = Signal(r_shape, name="r_v_v")
        r = Signal(r_shape, name="r_sat")
        m.d.comb += [v.eq(res[0] + last["vmax1"].value),
                     r.eq(Mux(~res[0][-1], last["vmax"].value,
                              Mux(res[1][-1], last["vmin"].value, v)))]

        hist = self._r_history(m, valid, im_ch, res, names)
        prev = tuple(data_register(d_shape, name=f"r_p_{n}", reset=self._reset)
                     for n in names)
        same, cand = self._r_forwarded(m, tags, valids, hist, mem, names)
        # one limits for all channels: "R_prev over vmax" also as a register of its own, so
        # that each bit of the limit's pair is a constant or a register (no LUT before the
        # adder)
        p_over = data_register(1, name="r_p_over", reset=self._reset) if cim.uniform else None
        nxt = self._im_sums(m, ts.vd, now, prev, p_over, d_shape)
        # R_prev of the next cycle's sample: this result if it is the channel's, else cand
        for sel, src in ((same, nxt), (~same, cand)):
            with m.If(sel):
                m.d.sync += [p.eq(n) for p, n in zip(prev, src)]
                if p_over is not None:
                    m.d.sync += p_over.eq(~src[0][-1])
        with m.If(valid):
            m.d.sync += [x.eq(n) for x, n in zip(res, nxt)] + [self.out_ch.eq(im_ch)]
        m.d.sync += self.out_valid.eq(valid)
        # R_prev[ch] <- R one edge after the result (from its register ``r_v``); as S = R -
        # vmin = sat(P2) (vmax - vmin over the limit, 0 under it, else P2) a multiplexer on
        # the register's bits and the limits, no adder between the register and the memory,
        # and the clearing writes the S of R = 0, -vmin of the channel it clears
        if self.r_offset_words:
            w_data = Mux(clearing, self._clear_word(m, clearing, clear_addr),
                         Mux(~res[0][-1], last["k1"].value, Mux(res[1][-1], 0, res[1])))
        elif cim.vmin_q[0] <= 0 <= cim.vmax_q[0]:
            # while the memory is cleared no valid sample has reached the IM since the reset,
            # so the result's register holds its reset value and R = sat(0) = 0 with channel
            # 0's limits (``last`` resets to them): R itself is the word the clearing writes,
            # no multiplexer between the saturation and the memory
            w_data = r
        else:
            w_data = Mux(clearing, 0, r)
        m.d.comb += [
            self.r.eq(r),
            r_wr.addr.eq(Mux(clearing, clear_addr, hist[0][1])),
            r_wr.data.eq(w_data),
            r_wr.en.eq(clearing | hist[0][0]),
        ]

    def _clear_word(self, m, clearing, clear_addr):
        """The word the clearing writes into the R_prev memory of a pipelined core at
        ``clear_addr``: -vmin of that channel (the S of R_prev = 0). One limits for all
        channels: a constant; else a register holding the table's entry of ``clear_addr``
        (loaded with the next address's entry as the clearing steps on)."""
        cim = self._im_plan
        shape = self.r_word_shape
        vals = [-int(v) for v in cim.vmin_q]
        if cim.uniform:
            return Const(vals[0], shape)
        word = Signal(shape, name="r_clear_word", init=vals[0])
        nxt = Signal(clear_addr.shape(), name="r_clear_next")
        m.d.comb += nxt.eq(clear_addr + 1)
        with m.If(clearing):
            m.d.sync += word.eq(_table(vals, nxt, shape))
        return word

    @property
    def r_offset_words(self) -> bool:
        """The R_prev memory holds S = R - vmin rather than R: a pipelined core whose state
        is LUT RAM in banks (:data:`hdl_gen.bram.LUTRAM_BANK` < C <= :data:`LUTRAM_MAX_CHANNELS`).
        S is the saturated P2 of the result's register, a multiplexer where R = sat(V) needs
        the adder V = P1 + vmax + 1 first; the write data go to every bank, and R's write was
        the slowest routed path of such a core on ECP5 (reports/synth_channels_notes.md, which
        also gives why block RAM and one bank keep R)."""
        from .bram import LUTRAM_BANK

        return self.registered_reads and self.state_memory == "lutram" and \
            self._channels > LUTRAM_BANK

    @property
    def r_word_shape(self):
        """Shape of a word of the R_prev memory: R; with :attr:`r_offset_words` S = R - vmin,
        the range it takes for R in [vmin, vmax] and for R = 0 (a cleared word) in every
        channel."""
        cim = self._im_plan
        if not self.r_offset_words:
            return cim.im.r.shape()
        vals = [v for lo, hi in zip(cim.vmin_q, cim.vmax_q) for v in (0, hi - lo, -lo)]
        return Shape.cast(range(min(vals), max(vals) + 1))

    @property
    def im_pair_shape(self):
        """Shape of P1 = V - vmax - 1 and P2 = V - vmin (and of the limits' constants) in a
        pipelined core's IM: the range they take for V = U + R_prev in every channel
        (``v``'s range, U's with the channel's limits) and for R_prev itself."""
        cim = self._im_plan
        u = cim.im.u
        lo = hi = 0
        for vmin, vmax in zip(cim.vmin_q, cim.vmax_q):
            vals = (u.min_int + vmin - vmax - 1, u.max_int - 1,     # P1 of V
                    u.min_int, u.max_int + vmax - vmin,             # P2 of V
                    vmin - vmax - 1, vmax - vmin,                   # the pairs of R_prev
                    vmin, vmax + 1)                                 # the table's constants
            lo, hi = min(lo, *vals), max(hi, *vals)
        return Shape.cast(range(lo, hi + 1))

    def _im_limits(self, m, tags, valid, d_shape):
        """The channel's limits and the constants of a saturated result, ``(pre, now, last)``
        dicts of vmax, vmin, vmax1 = vmax + 1, k1 = vmax - vmin, k2 = vmin - vmax - 1: from the
        table (or the plan's constants), read by the tag three edges ahead of the IM and
        registered (``pre``, for the pair of R_prev in cycle t - 2), passed on to cycle t
        (``now``), and vmax, vmin, vmax1 kept with the last valid result (``last``, for its
        saturation; registers that always reset, to channel 0's)."""
        cim = self._im_plan
        consts = {"vmax": [int(v) for v in cim.vmax_q], "vmin": [int(v) for v in cim.vmin_q]}
        consts["vmax1"] = [hi + 1 for hi in consts["vmax"]]
        consts["k1"] = [hi - lo for hi, lo in zip(consts["vmax"], consts["vmin"])]
        consts["k2"] = [lo - hi - 1 for hi, lo in zip(consts["vmax"], consts["vmin"])]
        pre, now, last = {}, {}, {}
        kept = ("vmax", "vmin", "vmax1") + (("k1",) if self.r_offset_words else ())
        for key, vals in consts.items():
            if cim.uniform:
                pre[key] = now[key] = Const(vals[0], d_shape)
                if key in kept:
                    last[key] = _Fixed(Const(vals[0], d_shape), vals[0])
                continue
            pre[key] = data_register(d_shape, name=f"im_pre_{key}", reset=self._reset)
            mid = data_register(d_shape, name=f"im_mid_{key}", reset=self._reset)
            now[key] = data_register(d_shape, name=f"im_{key}", reset=self._reset)
            m.d.sync += [pre[key].eq(_table(vals, tags[-4], d_shape)), mid.eq(pre[key]),
                         now[key].eq(mid)]
            if key in kept:
                reg = Signal(d_shape, name=f"im_last_{key}", init=vals[0])
                with m.If(valid):
                    m.d.sync += reg.eq(now[key])
                last[key] = _Fixed(reg, vals[0])
        return pre, now, last

    def _r_history(self, m, valid, im_ch, res, names):
        """The last three results, ``[(valid, channel, pair)]`` (h1: the result of cycle t'
        - 1 .. h3: t' - 3, in cycle t'), their pairs unsaturated: h1's is ``res``, the
        others registers (h3 without its valid and channel, which are not needed)."""
        hv = Signal(name="r_h1_valid")
        hc = data_register(im_ch.shape(), name="r_h1_ch", reset=self._reset)
        m.d.sync += [hv.eq(valid), hc.eq(im_ch)]
        last = (hv, hc, res)
        hist = [last]
        for k in (2, 3):
            hv = hc = None
            if k < 3:
                hv = Signal(name=f"r_h{k}_valid")
                hc = data_register(im_ch.shape(), name=f"r_h{k}_ch", reset=self._reset)
                m.d.sync += [hv.eq(last[0]), hc.eq(last[1])]
            hx = tuple(data_register(v.shape(), name=f"r_h{k}_{n}", reset=self._reset)
                       for v, n in zip(res, names))
            m.d.sync += [h.eq(v) for h, v in zip(hx, last[2])]
            last = (hv, hc, hx)
            hist.append(last)
        return hist

    def _r_forwarded(self, m, tags, valids, hist, mem, names):
        """For the sample at the IM in cycle t, in cycle t - 1: ``(same, cand)``, whether
        the sample at the IM then is valid and of its channel (a register: its result is
        R_prev), and else the newest of its channel's results of cycles t - 5 .. t - 2 the
        memory's read missed (each is written one edge after it), else the memory's pair.

        The matches are comparisons of channel tags, made early and registered: in cycle t -
        3 with the results of t - 3 .. t - 5 (``r_hit3`` .. ``r_hit5``), which choose in t - 2
        the register ``r_old`` among those results; in t - 2 with the result of t - 2
        (``r_hit2``) and the sample of t - 1 (``r_same``); in t - 1 ``cand`` is the result of
        t - 2 (``r_v`` then), ``r_old``, or the memory's: one multiplexer on registers."""
        fwd = self._forwarding
        (hv1, hc1, res), (hv2, hc2, h2), (_, _, h3) = hist
        hits = {}
        for k, (hv, hc, tag) in ((3, (valids[-1], tags[-1], tags[-4])),
                                 (4, (hv1, hc1, tags[-4])), (5, (hv2, hc2, tags[-4])),
                                 (2, (valids[-1], tags[-1], tags[-3])),
                                 ("same", (valids[-2], tags[-2], tags[-3]))):
            name = "r_same" if k == "same" else f"r_hit{k}"
            hits[k] = Signal(name=name)
            m.d.sync += hits[k].eq(hv & (hc == tag) if fwd else 0)
        # cycle t - 2: the results of t - 3 (``r_v`` then), t - 4, t - 5 (h2, h3 then)
        old = tuple(data_register(v.shape(), name=f"r_old_{n}", reset=self._reset)
                    for v, n in zip(res, names))
        hit_old = Signal(name="r_hit_old")
        m.d.sync += [o.eq(Mux(hits[3], a, Mux(hits[4], b, c)))
                     for o, a, b, c in zip(old, res, h2, h3)]
        m.d.sync += hit_old.eq(hits[3] | hits[4] | hits[5])
        # cycle t - 1: the result of t - 2 (``r_v`` then), else those, else the memory's
        cand = tuple(Mux(hits[2], a, Mux(hit_old, o, x)) for a, o, x in zip(res, old, mem))
        return hits["same"], cand

    def _im_sums(self, m, vd, now, prev, p_over, d_shape):
        """The unsaturated pair (U + R_prev - vmax - 1, U + R_prev - vmin) of the sample at
        the IM, ``prev`` its R_prev's pair (unsaturated when it is the last result): U + prev
        if prev lies within the limits, else U + the pair of vmax (prev over: (-1, vmax -
        vmin)) or of vmin (under: (vmin - vmax - 1, 0)), two sums side by side and a
        multiplexer on prev's signs, so that the loop through ``prev`` is one adder and one
        multiplexer. ``p_over``: None, or a register equal to "prev over" (one limits for all
        channels): each bit of the limit's pair is then a constant, ``p_over`` or prev's sign
        bit (its inverse)."""
        plan = self._im_plan.im
        u = vd
        if plan.u_shift or plan.u_offset:
            u = Signal(plan.u.shape(), name="u")
            m.d.comb += u.eq((vd << plan.u_shift) + plan.u_offset)
        over, under = ~prev[0][-1], prev[1][-1]
        pairs = ((-1, now["k2"]), (now["k1"], 0))
        if p_over is None:
            limit = tuple(Mux(over, a, b) for a, b in pairs)
        else:
            limit = tuple(_select_const(a, b, p_over, prev[0][-1], d_shape) for a, b in pairs)
        sums = {}
        for key, add in (("p", prev), ("lim", limit)):
            sums[key] = tuple(Signal(d_shape, name=f"v{n}_{key}")
                              for n in ("_minus_vmax1", "_minus_vmin"))
            m.d.comb += [x.eq(u + a) for x, a in zip(sums[key], add)]
        return tuple(Mux(over | under, a, b) for a, b in zip(sums["lim"], sums["p"]))


class _Fixed:
    """A limit of the last result: ``value`` (a register or a constant) and the value it
    has after reset (``init``)."""

    def __init__(self, value, init):
        self.value, self.init = value, init
