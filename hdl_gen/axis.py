"""AXI4-Stream wrapper of a flat-port core: back-pressure by credits and an output FIFO.

The generated cores (:class:`~hdl_gen.general.GeneralTSFIM`, :class:`~hdl_gen.fuzzypi.FuzzyPI`,
:class:`~hdl_gen.channels.ChannelFuzzyPI`, :class:`~hdl_gen.general.GeneralTSFIM` with any number of
inputs and outputs) take a sample on every clock and cannot stall: their
registers load on every edge. :class:`AxisWrapper` gives them an AXI4-Stream slave for the
inputs and a master for the outputs without touching the core: the core runs free, its results
go into a FIFO, and the slave accepts a sample only when the FIFO is sure to have room for it
and for every sample already in flight (a credit counter). See ``docs/axis.md``.

``tdata`` layout (:func:`tdata_layout`): each port sign-extended to a whole number of bytes,
the first port in the lowest bytes, the next above it; ``tlast`` travels with its sample.
"""

from __future__ import annotations

from amaranth.hdl import Cat, ClockDomain, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.fifo import SyncFIFO
from amaranth.lib.wiring import In, Out

__all__ = ["INTERFACES", "AXIS_PORTS", "FIFO_SLACK", "AxisWrapper", "tdata_layout", "fifo_depth",
           "check_interface", "wrap", "header_lines"]

#: Values of the generator option ``interface``: today's flat ports, or AXI4-Stream.
INTERFACES = ("flat", "axis")

#: Ports of an ``--interface axis`` top, in order: (name, direction, meta format).
AXIS_PORTS = (("aclk", "in", "clock"), ("aresetn", "in", "reset_n"),
              ("s_axis_tdata", "in", "tdata"), ("s_axis_tvalid", "in", "bit"),
              ("s_axis_tready", "out", "bit"), ("s_axis_tlast", "in", "bit"),
              ("m_axis_tdata", "out", "tdata"), ("m_axis_tvalid", "out", "bit"),
              ("m_axis_tready", "in", "bit"), ("m_axis_tlast", "out", "bit"))

#: Entries of the output FIFO beyond the core's latency (see :func:`fifo_depth`).
FIFO_SLACK = 2


def fifo_depth(latency: int) -> int:
    """Entries of the output FIFO for a core of ``latency`` clocks: ``latency + 2``.

    A sample holds a credit from the edge that accepts it to the edge that pops it from the
    FIFO: ``latency`` edges in the core, one to be written into the FIFO, one for the first
    edge at which it can be read. With ``m_axis_tready`` high, ``latency + 1`` samples hold a
    credit at any time, so ``latency + 2`` credits let a new sample in on every clock.
    """
    return int(latency) + FIFO_SLACK


def tdata_layout(ports) -> list:
    """Byte fields of a ``tdata`` bus.

    Parameters
    ----------
    ports : sequence of (name, width)
        In bus order, the first in the lowest bytes.

    Returns
    -------
    list of dict
        ``{"name", "lsb", "bits", "width"}`` per port: the field ``tdata[lsb + bits - 1 : lsb]``
        holds the port's two's-complement value, sign-extended from ``width`` to ``bits``
        (a multiple of 8).
    """
    fields, lsb = [], 0
    for name, width in ports:
        width = int(width)
        if width < 1:
            raise ValueError(f"port {name!r} must be at least 1 bit wide, not {width}")
        bits = 8 * ((width + 7) // 8)
        fields.append({"name": name, "lsb": lsb, "bits": bits, "width": width})
        lsb += bits
    return fields


class AxisWrapper(wiring.Component):
    """AXI4-Stream slave/master around a free-running flat-port core (no stall, credits).

    ::

        s_axis_tready = credits_used < D            D = latency + 2 (FIFO entries)
        accept        = s_axis_tvalid & s_axis_tready  -> core in_valid, the sample
        core out_valid -> FIFO write (result, tlast delayed by latency)
        m_axis_tvalid = FIFO not empty,  pop = m_axis_tvalid & m_axis_tready
        credits_used += accept - pop

    A credit is held from the accepting edge to the popping edge, so the FIFO never overflows
    whatever ``m_axis_tready`` does; nothing is lost or duplicated. With ``m_axis_tready`` high
    ``latency + 1`` credits are in use and a sample enters on every clock (initiation interval
    1). ``s_axis_tready`` and ``m_axis_tvalid``/``tdata``/``tlast`` depend on registers only,
    never combinationally on the other interface. ``aresetn`` (active low, sampled on the
    rising edge of ``aclk``) clears the core, the FIFO and the credits: samples accepted but
    not yet popped are dropped; ``s_axis_tready`` is 0 during reset and rises one clock after.

    Parameters
    ----------
    core : wiring.Component
        A flat-port core with ``in_valid``/``out_valid``, a ``latency`` property and a ``sync``
        clock domain (the wrapper drives it from ``aclk`` and ``~aresetn``).
    inputs, outputs : sequence of str
        The core's data ports in ``tdata`` order (first in the lowest bytes).

    Attributes
    ----------
    aclk, aresetn : In(1)
    s_axis_tdata : In(8·Σ bytes of the inputs)
    s_axis_tvalid, s_axis_tlast : In(1)
    s_axis_tready : Out(1)
    m_axis_tdata : Out(8·Σ bytes of the outputs)
    m_axis_tvalid, m_axis_tlast : Out(1)
    m_axis_tready : In(1)

    Notes
    -----
    Latency (accepting edge to the cycle the result is on ``m_axis``): ``core.latency + 1``.
    Cost: a FIFO of ``core.latency + 2`` entries of the output width + 1 (``tlast``), a
    ``core.latency``-bit ``tlast`` delay line, a credit counter of ⌈log2(D + 1)⌉ bits and
    its comparator; the core itself is unchanged (no clock enable on its registers).
    """

    def __init__(self, *, core, inputs, outputs):
        if not isinstance(core, wiring.Component):
            raise TypeError(f"core must be an amaranth wiring.Component, not {core!r}")
        members = core.signature.members
        for strobe in ("in_valid", "out_valid"):
            if strobe not in members:
                raise ValueError(f"core must have a {strobe!r} port")
        inputs, outputs = tuple(inputs), tuple(outputs)
        if not inputs or not outputs:
            raise ValueError("inputs and outputs must each name at least one core port")
        for name, flow in [(p, In) for p in inputs] + [(p, Out) for p in outputs]:
            if name not in members or members[name].flow != flow:
                raise ValueError(f"core has no {'input' if flow == In else 'output'} "
                                 f"port {name!r}")
        latency = int(core.latency)
        if latency < 1:
            raise ValueError(f"core latency must be at least 1, not {latency}")
        self._core = core
        self._inputs = inputs
        self._outputs = outputs
        # a channel core (hdl_gen.channels): its channel tag on TID, its in_ready in TREADY
        self._tid = len(core.in_ch) if "in_ch" in members else 0
        if self._tid and ("out_ch" not in members or len(core.out_ch) != self._tid):
            raise ValueError("core has in_ch but no out_ch of the same width")
        self._channels = int(getattr(core, "channels", 0)) if self._tid else 0
        self._s_layout = tdata_layout([(p, len(getattr(core, p))) for p in inputs])
        self._m_layout = tdata_layout([(p, len(getattr(core, p))) for p in outputs])
        s_bits = sum(f["bits"] for f in self._s_layout)
        m_bits = sum(f["bits"] for f in self._m_layout)
        # a retunable core's AXI4-Lite slave (docs/tunable.md), passed through on aclk
        self._axil = tuple(p for p in members if p.startswith("s_axil_"))
        super().__init__({
            "aclk": In(1), "aresetn": In(1),
            "s_axis_tdata": In(s_bits), "s_axis_tvalid": In(1), "s_axis_tready": Out(1),
            "s_axis_tlast": In(1),
            "m_axis_tdata": Out(m_bits), "m_axis_tvalid": Out(1), "m_axis_tready": In(1),
            "m_axis_tlast": Out(1),
            **({"s_axis_tid": In(self._tid), "m_axis_tid": Out(self._tid)} if self._tid else {}),
            **{p: members[p] for p in self._axil},
        })

    @property
    def core(self):
        return self._core

    @property
    def tid_width(self) -> int:
        """Bits of ``s_axis_tid``/``m_axis_tid`` (the core's channel tag); 0: no TID."""
        return self._tid

    @property
    def core_latency(self) -> int:
        """Latency of the wrapped core."""
        return int(self._core.latency)

    @property
    def latency(self) -> int:
        """Clock edges from the edge that accepts a sample to its result on ``m_axis``."""
        return self.core_latency + 1

    @property
    def depth(self) -> int:
        """Entries of the output FIFO (and credits)."""
        return fifo_depth(self.core_latency)

    @property
    def s_layout(self) -> list:
        """:func:`tdata_layout` of ``s_axis_tdata``."""
        return [dict(f) for f in self._s_layout]

    @property
    def m_layout(self) -> list:
        """:func:`tdata_layout` of ``m_axis_tdata``."""
        return [dict(f) for f in self._m_layout]

    def elaborate(self, platform):
        m = Module()
        # the core's sync domain: aclk, synchronous reset while aresetn is low
        m.domains.sync = cd = ClockDomain("sync")
        m.d.comb += [cd.clk.eq(self.aclk), cd.rst.eq(~self.aresetn)]

        m.submodules.core = core = self._core
        width = sum(f["bits"] for f in self._m_layout)
        tid = self._tid
        m.submodules.fifo = fifo = SyncFIFO(width=width + tid + 1, depth=self.depth)

        used = Signal(range(self.depth + 1), name="credits_used")
        up = Signal(name="out_of_reset")          # 0 during reset, 1 from the next clock
        m.d.sync += up.eq(1)
        accept = Signal(name="accept")
        pop = Signal(name="pop")
        ready = core.in_ready if "in_ready" in self._core.signature.members else 1
        # a sample the core ignores (a channel tag >= C) takes no credit: no result comes
        counted = Signal(name="accept_counted")
        m.d.comb += [
            self.s_axis_tready.eq(up & (used < self.depth) & ready),
            accept.eq(self.s_axis_tvalid & self.s_axis_tready),
            counted.eq(accept & (self.s_axis_tid < self._channels) if tid else accept),
            pop.eq(fifo.r_rdy & self.m_axis_tready),
        ]
        with m.If(counted & ~pop):
            m.d.sync += used.eq(used + 1)
        with m.Elif(pop & ~counted):
            m.d.sync += used.eq(used - 1)

        # inputs: the low `width` bits of each byte field; the channel tag from TID
        m.d.comb += core.in_valid.eq(accept)
        if tid:
            m.d.comb += core.in_ch.eq(self.s_axis_tid)
        for f in self._s_layout:
            m.d.comb += getattr(core, f["name"]).eq(
                self.s_axis_tdata[f["lsb"]:f["lsb"] + f["width"]])

        # tlast travels beside the core, latency registers
        last = self.s_axis_tlast
        for k in range(self.core_latency):
            reg = Signal(name=f"tlast_d{k + 1}")
            m.d.sync += reg.eq(last)
            last = reg

        # outputs: sign-extended to whole bytes, into the FIFO on out_valid
        parts = []
        for f in self._m_layout:
            value = getattr(core, f["name"])
            parts.append(_sign_extend(value, f["bits"]))
        if tid:
            parts.append(core.out_ch)
        m.d.comb += [
            fifo.w_en.eq(core.out_valid),
            fifo.w_data.eq(Cat(*parts, last)),
            fifo.r_en.eq(self.m_axis_tready),
            self.m_axis_tvalid.eq(fifo.r_rdy),
            self.m_axis_tdata.eq(fifo.r_data[:width]),
            self.m_axis_tlast.eq(fifo.r_data[width + tid]),
        ]
        if tid:
            m.d.comb += self.m_axis_tid.eq(fifo.r_data[width:width + tid])
        for p in self._axil:
            # the register bank's bus; a sample accepted on s_axis is the core's sample of
            # that edge, so the commit's switch point is the s_axis handshake edge
            ours, theirs = getattr(self, p), getattr(core, p)
            m.d.comb += theirs.eq(ours) if self.signature.members[p].flow == In \
                else ours.eq(theirs)
        return m


def _sign_extend(value, bits):
    """``value`` (a signed port) sign-extended to ``bits``."""
    width = value.shape().width
    if bits == width:
        return value
    return Cat(value, value[width - 1].replicate(bits - width))


_CLOCKING = "aclk rising edge, aresetn synchronous active low"


def check_interface(design: str, interface, *, channels: int = 1) -> str:
    """Validate the generator option ``interface`` for ``design`` (``channels`` controllers:
    any number; with more than one the AXI4-Stream ports carry the channel on TID); return
    it."""
    if interface not in INTERFACES:
        raise ValueError(f"interface must be one of {', '.join(INTERFACES)}, not {interface!r}")
    if interface != "flat" and design not in ("tsfimm", "fuzzypi", "fuzzypi3"):
        raise ValueError(f"interface {interface} applies to tsfimm, fuzzypi and fuzzypi3 only, "
                         f"not to {design}")
    return interface


def _fields(layout, ports):
    by_name = {p["name"]: p for p in ports}
    out = []
    for f in layout:
        p = by_name[f["name"]]
        out.append({"name": f["name"], "lsb": f["lsb"], "msb": f["lsb"] + f["bits"] - 1,
                    "bits": f["bits"], "width": f["width"], "format": p["format"],
                    "signed": p["signed"]})
    return out


def wrap(core, name, params, ports, extra):
    """The ``interface="axis"`` top of a generated controller (used by ``generate.build``).

    Parameters
    ----------
    core : wiring.Component
        The flat top.
    name, params, ports, extra :
        Its module name, parameters, data-port meta (in order) and extra meta.

    Returns
    -------
    (AxisWrapper, str, dict, list, dict)
        The wrapper, its module name (``<name>_axis``), the parameters with
        ``interface="axis"``, the meta of every port and the extra meta with an ``axis`` entry
        (the ``tdata`` layouts, FIFO depth, core latency, clocking).
    """
    channel = ("in_ch", "out_ch", "in_ready")
    axil = [p for p in ports if p["name"].startswith("s_axil_")]
    ports = [p for p in ports if p["name"] not in channel and not p["name"].startswith("s_axil_")]
    inputs = [p["name"] for p in ports if p["direction"] == "in"]
    outputs = [p["name"] for p in ports if p["direction"] == "out"]
    top = AxisWrapper(core=core, inputs=inputs, outputs=outputs)
    widths = {"s_axis_tdata": len(top.s_axis_tdata), "m_axis_tdata": len(top.m_axis_tdata)}
    axis_ports = AXIS_PORTS
    if top.tid_width:
        widths.update(s_axis_tid=top.tid_width, m_axis_tid=top.tid_width)
        axis_ports += (("s_axis_tid", "in", "channel"), ("m_axis_tid", "out", "channel"))
    all_ports = [{"name": p, "direction": d, "width": widths.get(p, 1), "signed": False,
                  "format": f} for p, d, f in axis_ports] + axil
    extra = dict(extra)
    extra["axis"] = {
        "s_axis_tdata": _fields(top.s_layout, ports),
        "m_axis_tdata": _fields(top.m_layout, ports),
        "core_latency": top.core_latency,
        "fifo_depth": top.depth,
        "clocking": _CLOCKING,
        "tlast": "passed through with its sample",
        "flow": "credit-based: s_axis_tready = 1 while fewer than fifo_depth samples are "
                "accepted and not yet popped; the core runs free",
    }
    return top, f"{name}_axis", dict(params, interface="axis"), all_ports, extra


def header_lines(axis_meta) -> list:
    """Header comment lines of an ``interface="axis"`` top (the ``tdata`` layouts)."""
    def fields(key):
        return ", ".join(f"[{f['msb']}:{f['lsb']}] {f['name']} {f['format']} sign-extended"
                         for f in axis_meta[key])
    return [f"// s_axis_tdata: {fields('s_axis_tdata')}",
            f"// m_axis_tdata: {fields('m_axis_tdata')}",
            f"// AXI4-Stream: core latency {axis_meta['core_latency']}, output FIFO "
            f"{axis_meta['fifo_depth']} entries (credit-based back-pressure), tlast passed "
            f"through"]
