"""A state memory whose read data come from a register: one write port, one read port,
read latency 2.

The channel core (:class:`hdl_gen.channels.ChannelFuzzyPI`, pipelined) keeps each channel's
E_prev and R_prev in such a memory, so that no path of the core starts at a memory's output:

- ``ecp5`` block RAM (inside :func:`hdl_gen.dsp.primitives`, as the generator converts to
  Verilog): DP16KD primitives with the read port's own output register (``REGMODE_B =
  "OUTREG"``), which Yosys's block-RAM inference never sets. Port A writes, port B reads; both
  ports have the width of one configuration (18 bits for up to 1,024 words, 9 for 2,048, 4 for
  4,096, 2 for 8,192, 1 for 16,384), ``ceil(width / W)`` primitives side by side. Yosys has
  no simulation model of the primitive: the generator writes ``hdl_gen/models/DP16KD.v``
  beside the Verilog (:func:`hdl_gen.dsp.sim_models`).
- elsewhere (another target, LUT RAM, ``amaranth.sim``): an
  :class:`amaranth.lib.memory.Memory` with a synchronous read port and a register after it,
  cycle for cycle the same; a LUT RAM of more than 16 words as banks of 16, each read without
  a clock and registered, then the chosen bank's word registered (the same cycles again).
"""

from __future__ import annotations

from amaranth.hdl import ClockSignal, Const, Instance, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.validate import check_int

__all__ = ["STYLES", "RAM_STYLE", "LATENCY", "DP16KD_CONFIGS", "dp16kd_config", "RegisteredRAM"]

#: Where the words live: LUT RAM (distributed) or block RAM.
STYLES = ("lutram", "bram")
#: Clock edges from ``r_addr`` to ``r_data``.
LATENCY = 2
#: DP16KD configurations, (data width, words), widest first.
DP16KD_CONFIGS = ((18, 1024), (9, 2048), (4, 4096), (2, 8192), (1, 16384))
#: Words of one bank of a LUT RAM (:meth:`RegisteredRAM._lutram_banks`): a DPR16X4's 16.
LUTRAM_BANK = 16
#: ``ram_style`` of an inferred memory, by style (read by Yosys and Vivado).
RAM_STYLE = {"lutram": "distributed", "bram": "block"}


def dp16kd_config(depth: int) -> tuple:
    """``(W, address shift)`` of the DP16KD configuration that holds ``depth`` words."""
    for k, (w, words) in enumerate(DP16KD_CONFIGS):
        if depth <= words:
            return w, 4 - k
    raise ValueError(f"depth must be at most {DP16KD_CONFIGS[-1][1]}, not {depth}")


class RegisteredRAM(wiring.Component):
    """``depth`` words of ``width`` bits: ``mem[w_addr] <- w_data`` at an edge with ``w_en``;
    ``r_data`` is ``mem[r_addr]`` as it was before the edge at which ``r_addr`` was sampled,
    two edges later (:data:`LATENCY`). A read of the word written at the same edge gives the
    old word on the primitive's model and on the inferred memory alike; the channel core
    never depends on it (what a read misses, it forwards).

    Cost: ``ceil(width / W)`` DP16KD (``ecp5`` block RAM), else the memory and ``width``
    flip-flops.

    Parameters
    ----------
    width : int
        Bits of a word, 1 .. 256.
    depth : int
        Words, 2 .. 16384.
    style : str
        ``"lutram"`` or ``"bram"`` (:data:`STYLES`).
    target : str or None
        ``"ecp5"`` with ``style="bram"`` builds DP16KD primitives (when elaborated inside
        :func:`hdl_gen.dsp.primitives`); anything else the inferred memory.

    Attributes
    ----------
    w_addr : In(range(depth))
    w_data : In(width)
    w_en : In(1)
    r_addr : In(range(depth))
    r_data : Out(width)
    """

    def __init__(self, *, width, depth, style, target=None):
        self._width = check_int("width", width, 1, 256)
        self._depth = check_int("depth", depth, 2, DP16KD_CONFIGS[-1][1])
        if style not in STYLES:
            raise ValueError(f"style must be one of {', '.join(STYLES)}, not {style!r}")
        self._style = style
        self._target = target
        super().__init__({"w_addr": In(range(depth)), "w_data": In(width), "w_en": In(1),
                          "r_addr": In(range(depth)), "r_data": Out(width)})

    @property
    def latency(self) -> int:
        """Clock edges from ``r_addr`` to ``r_data``: :data:`LATENCY`."""
        return LATENCY

    @property
    def primitives(self) -> int:
        """DP16KD this memory takes on ``ecp5`` block RAM (0 otherwise)."""
        if self._style != "bram" or self._target != "ecp5":
            return 0
        w, _ = dp16kd_config(self._depth)
        return -(-self._width // w)

    def elaborate(self, platform):
        from .dsp import primitives_enabled

        m = Module()
        if self.primitives and primitives_enabled():
            self._dp16kd(m)
            return m
        if self._style == "lutram" and self._depth > LUTRAM_BANK:
            self._lutram_banks(m)
            return m
        mem = Memory(shape=self._width, depth=self._depth, init=[],
                     attrs={"ram_style": RAM_STYLE[self._style]})
        m.submodules.mem = mem
        rd, wr = mem.read_port(), mem.write_port()
        data = Signal(self._width, name="r_data_q", reset_less=True)
        m.d.comb += [rd.addr.eq(self.r_addr), wr.addr.eq(self.w_addr),
                     wr.data.eq(self.w_data), wr.en.eq(self.w_en)]
        m.d.sync += data.eq(rd.data)
        m.d.comb += self.r_data.eq(data)
        return m

    def _lutram_banks(self, m):
        """LUT RAM of more than :data:`LUTRAM_BANK` words: banks of that many, each read
        without a clock at ``r_addr`` and its word registered by the first edge (beside the
        bank number), the second edge registers the chosen bank's word: the multiplexer of
        the banks is not on the path from the address through the LUT RAM."""
        k = (LUTRAM_BANK - 1).bit_length()
        banks = -(-self._depth // LUTRAM_BANK)
        words = []
        for b in range(banks):
            mem = Memory(shape=self._width, depth=min(LUTRAM_BANK, self._depth - b * LUTRAM_BANK),
                         init=[], attrs={"ram_style": RAM_STYLE[self._style]})
            m.submodules[f"bank{b}"] = mem
            rd, wr = mem.read_port(domain="comb"), mem.write_port()
            word = Signal(self._width, name=f"r_bank{b}_q", reset_less=True)
            m.d.comb += [rd.addr.eq(self.r_addr[:len(rd.addr)]),
                         wr.addr.eq(self.w_addr[:len(wr.addr)]), wr.data.eq(self.w_data),
                         wr.en.eq(self.w_en & (self.w_addr[k:] == b))]
            m.d.sync += word.eq(rd.data)
            words.append(word)
        bank = Signal(range(banks), name="r_bank", reset_less=True)
        data = Signal(self._width, name="r_data_q", reset_less=True)
        m.d.sync += bank.eq(self.r_addr[k:])
        with m.Switch(bank):
            for b, word in enumerate(words):
                with m.Case(b):
                    m.d.sync += data.eq(word)
        m.d.comb += self.r_data.eq(data)

    def _dp16kd(self, m):
        w, shift = dp16kd_config(self._depth)
        one, zero = Const(1, 1), Const(0, 1)
        for k in range(self.primitives):
            lo = k * w
            bits = min(w, self._width - lo)
            dob = Signal(18, name=f"dob{k}")
            doa = Signal(18, name=f"doa{k}")       # port A only writes
            ports = {"i_CLKA": ClockSignal(), "i_CLKB": ClockSignal(),
                     "i_CEA": one, "i_OCEA": one, "i_WEA": self.w_en, "i_RSTA": zero,
                     "i_CEB": one, "i_OCEB": one, "i_WEB": zero, "i_RSTB": zero}
            ports.update({f"i_CS{p}{j}": zero for p in "AB" for j in range(3)})
            for p, addr in (("A", self.w_addr), ("B", self.r_addr)):
                for j in range(14):
                    if j >= shift:
                        a = j - shift
                        ports[f"i_AD{p}{j}"] = addr[a] if a < len(addr) else zero
                    else:
                        # an 18-bit port: AD1/AD0 enable the writes of its two byte lanes
                        ports[f"i_AD{p}{j}"] = one if (p == "A" and w == 18 and j < 2) \
                            else zero
            for j in range(18):
                ports[f"i_DIA{j}"] = self.w_data[lo + j] if j < bits else zero
                ports[f"i_DIB{j}"] = zero
                ports[f"o_DOA{j}"] = doa[j]
                ports[f"o_DOB{j}"] = dob[j]
            params = {"p_DATA_WIDTH_A": w, "p_DATA_WIDTH_B": w, "p_REGMODE_A": "NOREG",
                      "p_REGMODE_B": "OUTREG", "p_WRITEMODE_A": "NORMAL",
                      "p_WRITEMODE_B": "NORMAL", "p_CSDECODE_A": "0b000",
                      "p_CSDECODE_B": "0b000", "p_RESETMODE": "SYNC", "p_GSR": "AUTO"}
            m.submodules[f"ram{k}"] = Instance("DP16KD", **params, **ports)
            m.d.comb += self.r_data[lo:lo + bits].eq(dob[:bits])
