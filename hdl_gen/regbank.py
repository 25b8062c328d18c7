"""The register bank of a retunable core: an AXI4-Lite slave with a shadow bank and an atomic commit.

:class:`RegisterBank` holds a core's tunable parameters (:class:`hdl_gen.regmap.Field`) at the
addresses of :func:`hdl_gen.regmap.layout`. Writes go to a shadow bank; a write of 1 to the
commit register copies the whole shadow bank into the active bank at one clock edge, the edge
of the commit's write response. ``docs/regbank.md`` states the contract; the docstring of
:class:`RegisterBank` gives the cycle-level rules.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Mux, ResetSignal, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl_gen.regmap import DATA_WIDTH, layout

__all__ = ["RESP_OKAY", "RESP_SLVERR", "AXIL_PORTS", "RegisterBank"]

#: AXI response codes.
RESP_OKAY = 0b00
RESP_SLVERR = 0b10

#: The AXI4-Lite slave ports, in order: (name, direction, width or "addr").
AXIL_PORTS = (("s_axil_awaddr", "in", "addr"), ("s_axil_awvalid", "in", 1),
              ("s_axil_awready", "out", 1),
              ("s_axil_wdata", "in", DATA_WIDTH), ("s_axil_wstrb", "in", DATA_WIDTH // 8),
              ("s_axil_wvalid", "in", 1), ("s_axil_wready", "out", 1),
              ("s_axil_bresp", "out", 2), ("s_axil_bvalid", "out", 1), ("s_axil_bready", "in", 1),
              ("s_axil_araddr", "in", "addr"), ("s_axil_arvalid", "in", 1),
              ("s_axil_arready", "out", 1),
              ("s_axil_rdata", "out", DATA_WIDTH), ("s_axil_rresp", "out", 2),
              ("s_axil_rvalid", "out", 1), ("s_axil_rready", "in", 1))


class RegisterBank(wiring.Component):
    """AXI4-Lite slave holding a shadow bank and an active bank of tunable parameters.

    Parameters
    ----------
    fields : sequence of hdl_gen.regmap.Field
        The parameters, placed by :func:`hdl_gen.regmap.layout` (commit register at 0, then
        the fields' words from address 4, a field wider than 32 bits on consecutive words,
        low word first).
    addr_width : int or None
        Width of ``s_axil_awaddr`` and ``s_axil_araddr``: from the narrowest that holds the map
        to 32; None: the narrowest.
    switch_interval : int
        At least this many clock edges between two switches, 1 to 65536 (default 1: no limit
        beyond the bus's own, which allows a switch every second edge). A commit that comes
        sooner has its response held back (BVALID rises later). A pipelined core of latency
        L sets it to L (see "Pipelined cores" below).

    Ports
    -----
    ``clk``, ``rst``
        The core's ``sync`` domain; ``rst`` (synchronous, active high) resets only the bus
        handshake state, never the banks.
    ``s_axil_*``
        The AXI4-Lite slave of :data:`AXIL_PORTS` (no AWPROT/ARPROT).
    ``active_<field>`` (out, the field's width and signedness)
        The active bank: the parameters of a sample accepted at the next edge.
    ``previous_<field>`` (out)
        The active bank as it was before the last switch (the power-up values until then).
    ``bank`` (out, 1 bit)
        Toggles at every switch (0 at power-up); ``active_*`` belong to bank ``bank``,
        ``previous_*`` to bank ``~bank``.
    ``committed`` (out, 1 bit)
        High for exactly one cycle: the cycle after a switch edge, i.e. the first cycle in which
        ``active_*`` show the new values.

    Bus behaviour
    -------------
    Byte addresses; bits 1..0 of an address are ignored (every register is a 4-aligned
    word). A write is *accepted* at the edge at which the later of its two halves (AW and W,
    in either order or together) completes its handshake; the shadow bank changes at that edge
    (only the byte lanes whose WSTRB bit is set; bits above a field's width are ignored) and
    the response (BVALID) follows in the next cycle. A read returns, in the cycle after its AR
    handshake, the shadow bank as it was before that edge. Mapped addresses answer OKAY;
    unmapped ones SLVERR (the write is ignored, the read returns 0). One write and one read are
    served at a time: AWREADY and WREADY are low from the acceptance of a write until its B
    handshake, ARREADY is low while RVALID is high. BREADY and RREADY may be held low for any
    time. The commit register reads 0.

    Atomic commit
    -------------
    A write to the commit register with byte lane 0 enabled and bit 0 set is a *commit*. Its
    *switch edge* is the edge at which its response handshake completes (BVALID and BREADY both
    high): at that edge the active bank takes the whole shadow bank, ``previous_*`` take the
    old active bank, and ``bank`` toggles. A sample accepted by the core at a rising edge up to
    and including the switch edge sees the old ``active_*`` (the values before that edge), every
    sample accepted at a later edge the new ones. While BVALID waits for BREADY the active bank
    does not change. An image may write only the words that change; a commit with nothing
    written since the last one leaves ``active_*`` as they are (``bank``, ``previous_*`` and
    ``committed`` still move). Nothing happens to the banks at an edge at which ``rst`` is high:
    a commit whose response is pending when ``rst`` comes is dropped (the shadow bank keeps what
    was written; commit again). The banks, the shadow bank and ``bank`` are reset-less registers
    with the fields' ``init`` as their Verilog initial values.

    Pipelined cores
    ---------------
    A core that reads every parameter in the cycle in which it accepts a sample uses
    ``active_*`` only. A core of latency L whose stages read parameters up to L - 1 cycles after
    the sample was accepted carries one bit with each sample: the value of ``bank`` in the cycle
    in which the sample was accepted. A stage holding a sample with bit ``b`` uses
    ``active_<f>`` when ``b == bank`` and ``previous_<f>`` otherwise. This is exact as long as a
    sample sees at most one switch in flight, which ``switch_interval = L`` guarantees: any two
    switch edges are then at least L edges apart. Unused ``previous_*`` cost nothing after
    synthesis.
    """

    def __init__(self, fields, addr_width: int | None = None, *, switch_interval: int = 1):
        self.regmap = layout(fields, addr_width)
        assert self.regmap.commit_addr == 0 and [r.addr for r in self.regmap.registers] == \
            list(range(4, 4 * len(self.regmap.registers) + 4, 4))
        if isinstance(switch_interval, bool) or not isinstance(switch_interval, int) \
                or not 1 <= switch_interval <= 65536:
            raise ValueError(f"switch_interval must be an integer in [1, 65536], "
                             f"not {switch_interval!r}")
        self.switch_interval = switch_interval
        aw = self.regmap.addr_width
        members = {}
        for name, direction, width in AXIL_PORTS:
            shape = aw if width == "addr" else width
            members[name] = In(shape) if direction == "in" else Out(shape)
        for f in self.regmap.fields:
            shape = signed(f.width) if f.signed else unsigned(f.width)
            members[f"active_{f.name}"] = Out(shape, init=f.init)
            members[f"previous_{f.name}"] = Out(shape, init=f.init)
        members["bank"] = Out(1)
        members["committed"] = Out(1)
        super().__init__(members)

    @property
    def fields(self) -> tuple:
        """The fields, in map order."""
        return self.regmap.fields

    def elaborate(self, platform):
        m = Module()
        rmap = self.regmap
        aw = rmap.addr_width
        rst = ResetSignal("sync", allow_reset_less=True)

        # --- the banks: reset-less, the fields' init as initial value ---------------------------
        shadow, active, previous = {}, {}, {}
        for f in rmap.fields:
            shadow[f.name] = Signal(f.width, name=f"shadow_{f.name}", init=f.init_bits,
                                    reset_less=True)
            active[f.name] = Signal(f.width, name=f"bank_active_{f.name}", init=f.init_bits,
                                    reset_less=True)
            previous[f.name] = Signal(f.width, name=f"bank_previous_{f.name}",
                                      init=f.init_bits, reset_less=True)
            m.d.comb += [getattr(self, f"active_{f.name}").eq(active[f.name]),
                         getattr(self, f"previous_{f.name}").eq(previous[f.name])]
        bank = Signal(name="bank_select", reset_less=True)
        committed = Signal(name="committed_r")
        m.d.comb += [self.bank.eq(bank), self.committed.eq(committed)]

        # --- write channel -----------------------------------------------------------------------
        aw_held, aw_addr = Signal(name="aw_held"), Signal(aw, name="aw_addr")
        w_held, w_data = Signal(name="w_held"), Signal(DATA_WIDTH, name="w_data")
        w_strb = Signal(DATA_WIDTH // 8, name="w_strb")
        bvalid, bresp = Signal(name="bvalid"), Signal(2, name="bresp")
        commit_wait = Signal()      # a commit accepted, its response held for switch_interval
        commit_resp = Signal()      # the response on B is a commit's
        busy = bvalid | commit_wait
        m.d.comb += [self.s_axil_awready.eq(~aw_held & ~busy),
                     self.s_axil_wready.eq(~w_held & ~busy),
                     self.s_axil_bvalid.eq(bvalid), self.s_axil_bresp.eq(bresp)]
        aw_fire = self.s_axil_awvalid & self.s_axil_awready
        w_fire = self.s_axil_wvalid & self.s_axil_wready
        addr = Mux(aw_held, aw_addr, self.s_axil_awaddr)
        data = Mux(w_held, w_data, self.s_axil_wdata)
        strb = Mux(w_held, w_strb, self.s_axil_wstrb)
        accept = (aw_held | aw_fire) & (w_held | w_fire) & ~rst

        # the guard of switch_interval: ``since`` is, in the cycle before an edge R, the number
        # of edges from the last switch to R (1 in the cycle after it), saturating at
        # switch_interval - 1; a commit's BVALID may rise at R once it has saturated, so that
        # its B handshake, at R + 1 or later, is switch_interval edges after the last switch.
        # Reset-less, so that the spacing holds across a reset.
        gap_ok = Signal()
        if self.switch_interval > 2:
            cap = self.switch_interval - 1
            since = Signal(range(cap + 1), name="since_switch", init=cap, reset_less=True)
            m.d.comb += gap_ok.eq(since == cap)
        else:
            since = None
            m.d.comb += gap_ok.eq(1)

        # the reset-less registers take a plain expression (no process) so that their next
        # value is a continuous assignment, defined from time 0 in every simulator
        word_index = addr[2:]
        for f in rmap.fields:
            sh, pieces = shadow[f.name], []
            for i, r in enumerate(rmap.words_of(f.name)):
                hit = accept & (word_index == r.addr >> 2)
                for lane in range(DATA_WIDTH // 8):
                    lo, hi = 8 * lane, min(8 * lane + 8, r.bits)
                    if lo < hi:
                        at = DATA_WIDTH * i
                        pieces.append(Mux(hit & strb[lane], data[lo:hi], sh[at + lo:at + hi]))
            m.d.sync += sh.eq(Cat(*pieces))
        # the map is words 0 (commit) .. n, contiguous (hdl_gen.regmap.layout)
        is_commit = Signal()
        mapped = Signal()
        m.d.comb += [is_commit.eq((word_index == rmap.commit_addr >> 2) & strb[0] & data[0]),
                     mapped.eq(word_index <= rmap.registers[-1].addr >> 2)]
        with m.If(accept):
            m.d.sync += [aw_held.eq(0), w_held.eq(0),
                         bresp.eq(Mux(mapped, RESP_OKAY, RESP_SLVERR))]
            with m.If(is_commit & ~gap_ok):
                m.d.sync += commit_wait.eq(1)
            with m.Else():
                m.d.sync += [bvalid.eq(1), commit_resp.eq(is_commit)]
        with m.Else():
            with m.If(aw_fire):
                m.d.sync += [aw_held.eq(1), aw_addr.eq(self.s_axil_awaddr)]
            with m.If(w_fire):
                m.d.sync += [w_held.eq(1), w_data.eq(self.s_axil_wdata),
                             w_strb.eq(self.s_axil_wstrb)]
        with m.If(commit_wait & gap_ok):
            m.d.sync += [commit_wait.eq(0), bvalid.eq(1), commit_resp.eq(1)]

        switch = bvalid & self.s_axil_bready & commit_resp & ~rst
        with m.If(bvalid & self.s_axil_bready):
            m.d.sync += [bvalid.eq(0), commit_resp.eq(0)]
        m.d.sync += [committed.eq(switch), bank.eq(bank ^ switch)]
        for f in rmap.fields:
            m.d.sync += [active[f.name].eq(Mux(switch, shadow[f.name], active[f.name])),
                         previous[f.name].eq(Mux(switch, active[f.name], previous[f.name]))]
        if since is not None:
            m.d.sync += since.eq(Mux(switch, 1, Mux(since == cap, cap, since + 1)))

        self._read_channel(m, shadow)
        return m

    def _read_channel(self, m, shadow):
        """AR and R: the shadow bank's words read back, 0 at the commit address, SLVERR past
        the map."""
        rmap = self.regmap
        rvalid, rdata = Signal(name="rvalid"), Signal(DATA_WIDTH, name="rdata")
        rresp = Signal(2, name="rresp")
        m.d.comb += [self.s_axil_arready.eq(~rvalid), self.s_axil_rvalid.eq(rvalid),
                     self.s_axil_rdata.eq(rdata), self.s_axil_rresp.eq(rresp)]
        with m.If(self.s_axil_arvalid & ~rvalid):
            m.d.sync += rvalid.eq(1)
            with m.Switch(self.s_axil_araddr[2:]):
                with m.Case(rmap.commit_addr >> 2):
                    m.d.sync += [rresp.eq(RESP_OKAY), rdata.eq(0)]
                for r in rmap.registers:
                    with m.Case(r.addr >> 2):
                        f = rmap.field(r.field)
                        lsb = DATA_WIDTH * rmap.words_of(r.field).index(r)
                        word = shadow[r.field][lsb:lsb + r.bits]
                        if f.signed and r.bits < DATA_WIDTH:
                            word = word.as_signed()      # sign-extended by the assignment
                        m.d.sync += [rresp.eq(RESP_OKAY), rdata.eq(word)]
                with m.Default():
                    m.d.sync += [rresp.eq(RESP_SLVERR), rdata.eq(0)]
        with m.Elif(rvalid & self.s_axil_rready):
            m.d.sync += rvalid.eq(0)
