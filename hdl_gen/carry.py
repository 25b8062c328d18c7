"""An adder whose add/subtract choice sits in the carry chain's own LUTs (ECP5 CCU2C).

``s = a + (b XOR sub) mod 2^W``: the fixed divider's non-restoring step (:mod:`hdl_gen.quotient`)
adds or subtracts its divisor as the last quotient bit says, one bit ``sub`` for every operand
bit. Written as RTL, Yosys builds the XOR as one LUT per operand bit in front of the carry chain
(its ``$alu`` mapping takes only a constant inversion into the chain), a LUT level and a net
more on a step's path. Placed for ECP5 (``--fmax MHZ --target ecp5``), the adder is instantiated
as a chain of CCU2C carry cells instead, each bit's LUT4 computing ``A XOR B XOR C`` with
``C = sub`` and ``D = 1``: the INIT of Yosys's own adder mapping (``lattice/arith_map_ccu2c.v``,
where ``C`` is the constant inversion), whose carry generate (the LUT2 of ``A``, ``B``) is
``A`` and so right for any ``B XOR C``.

The primitive is instantiated only while elaborating inside :func:`hdl_gen.dsp.primitives` (as
the generator converts to Verilog); elsewhere, and for other targets, the adder is the plain
expression. A design that instantiates it gets the simulation model ``hdl_gen/models/CCU2C.v``
beside its Verilog (:func:`hdl_gen.dsp.sim_models`), for Icarus and Verilator; synthesis takes
the primitive from its own library.
"""

from __future__ import annotations

from amaranth.hdl import Const, Instance, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["TARGETS", "INIT", "MASKED_SUB_INIT", "AddSub", "MaskedSub", "masked_sub_cells",
           "fused"]

#: Targets whose carry chain takes the add/subtract choice in its own LUTs.
TARGETS = ("ecp5",)
#: The CCU2C's INIT of each half: ``A XOR B XOR C`` where ``D = 1``, ``A`` where ``C = D = 0``.
INIT = 0x96AA
#: :class:`MaskedSub`'s INIT: ``A XOR (NOT B OR C)`` where ``D = 1``, ``A`` where ``C = D = 0``.
MASKED_SUB_INIT = 0x59AA


def fused(target) -> bool:
    """Whether a design placed for ``target`` uses the carry chain's own forms: an
    :class:`AddSub` with no LUT level before its chain, and a comparison with a constant as
    the sign of a subtraction (:mod:`hdl_gen.general_timing`)."""
    return target in TARGETS


class _Chain(wiring.Component):
    """Two W-bit operands ``a``, ``b``, a one-bit ``flag`` port named by the subclass, and the
    W-bit result ``s`` of one carry chain: CCU2C cells on ECP5 inside
    :func:`hdl_gen.dsp.primitives` (``_ccu2c``), the plain expression (``_rtl``) elsewhere."""

    FLAG = None

    def __init__(self, *, width, target=None):
        if isinstance(width, bool) or not isinstance(width, int) or width < 1:
            raise ValueError(f"width must be a positive integer, not {width!r}")
        self._width = width
        self._target = target
        super().__init__({"a": In(width), "b": In(width), self.FLAG: In(1), "s": Out(width)})

    @property
    def latency(self) -> int:
        return 0

    def elaborate(self, platform):
        from .dsp import primitives_enabled

        m = Module()
        if fused(self._target) and primitives_enabled():
            self._ccu2c(m)
        else:
            m.d.comb += self.s.eq(self._rtl())
        return m


class AddSub(_Chain):
    """``s = (a + (b XOR sub·(2^W − 1))) mod 2^W``, carry in 0.

    Parameters
    ----------
    width : int
        W, the width of ``a``, ``b`` and ``s`` (unsigned bit vectors; the caller extends).
    target : str or None
        ``"ecp5"``: a chain of ⌈W/2⌉ CCU2C cells (inside :func:`hdl_gen.dsp.primitives`);
        None or another target: the plain expression.

    Attributes
    ----------
    a, b : In(W)
    sub : In(1)
    s : Out(W)

    Notes
    -----
    Combinational (latency 0). Cost on ECP5: ⌈W/2⌉ CCU2C, no LUT4 (the RTL form: the same chain
    and W LUT4 in front of it).
    """

    FLAG = "sub"

    def _rtl(self):
        return self.a + (self.b ^ self.sub.replicate(self._width))

    def _ccu2c(self, m):
        w = self._width
        cells = (w + 1) // 2
        a = Signal(2 * cells, name="a_even")
        b = Signal(2 * cells, name="b_even")
        s = Signal(2 * cells, name="s_even")
        carry = Signal(cells + 1, name="carry")
        m.d.comb += [a.eq(self.a), b.eq(self.b), carry[0].eq(0)]
        for c in range(cells):
            ports = {"i_CIN": carry[c], "o_COUT": carry[c + 1]}
            for h in (0, 1):
                bit = 2 * c + h
                # a half beyond W (odd W) adds 0 + 0: its sum is left unused
                sub = self.sub if bit < w else Const(0, 1)
                ports.update({f"i_A{h}": a[bit], f"i_B{h}": b[bit], f"i_C{h}": sub,
                              f"i_D{h}": Const(1, 1), f"o_S{h}": s[bit]})
            m.submodules[f"ccu2c{c}"] = Instance(
                "CCU2C", p_INIT0=Const(INIT, 16), p_INIT1=Const(INIT, 16), p_INJECT1_0="NO",
                p_INJECT1_1="NO", **ports)
        # (the last COUT drives nothing, as in Yosys's own mapping of a W-bit adder)
        m.d.comb += self.s.eq(s[:w])


class MaskedSub(_Chain):
    """``s = (a − (zero ? 0 : b)) mod 2^W``: a subtraction whose subtrahend a flag reads as 0.

    ``a + (NOT b OR zero) + 1`` on the chain: each bit's LUT4 computes A ⊕ (¬B ∨ C) with
    C = ``zero`` (:data:`MASKED_SUB_INIT`; its generate is A, right for any subtrahend bit),
    and the + 1 is the carry of one more half below bit 0 (A = 1, B = 0: its LUT gives 0, so
    it passes its generate, 1). The flag costs no LUT level before the chain (a
    Fuzzy-PI's ED = E − E_prev, E_prev read as 0 after a reset: :class:`hdl_gen.ipm.IPM`).

    Parameters
    ----------
    width : int
        W, the width of ``a``, ``b`` and ``s`` (unsigned bit vectors; the caller extends).
    target : str or None
        ``"ecp5"``: a chain of ⌈(W + 1)/2⌉ CCU2C cells (inside
        :func:`hdl_gen.dsp.primitives`); None or another target: the plain expression.

    Attributes
    ----------
    a, b : In(W)
    zero : In(1)
    s : Out(W)

    Notes
    -----
    Combinational (latency 0). Cost on ECP5: ⌈(W + 1)/2⌉ CCU2C, no LUT4 (the RTL form: the
    chain and W LUT4 in front of it).
    """

    FLAG = "zero"

    def _rtl(self):
        return self.a - Mux(self.zero, 0, self.b)

    def _ccu2c(self, m):
        masked_sub_cells(m, a=self.a, b=self.b, zero=self.zero, s=self.s)


def masked_sub_cells(m, *, a, b, zero, s):
    """Add to ``m`` the CCU2C chain of :class:`MaskedSub`: ``s = (a − (zero ? 0 : b)) mod
    2^W``, W = ``len(s)``, for a caller that has its operands in its own module (so that its
    registers keep their names: :class:`hdl_gen.ipm.IPM`'s ``e_fresh``)."""
    w = len(s)
    cells = (w + 2) // 2
    carry = Signal(cells + 1, name="carry")
    out = Signal(2 * cells, name="s_all")
    m.d.comb += carry[0].eq(0)
    for c in range(cells):
        ports = {"i_CIN": carry[c], "o_COUT": carry[c + 1]}
        for h in (0, 1):
            bit = 2 * c + h - 1             # the half below bit 0 makes the carry in 1
            if bit < 0:
                ai, bi, zi = Const(1, 1), Const(0, 1), Const(0, 1)
            elif bit < w:
                ai, bi, zi = a[bit], b[bit], zero
            else:                           # beyond W: its sum is left unused
                ai, bi, zi = Const(0, 1), Const(0, 1), Const(0, 1)
            ports.update({f"i_A{h}": ai, f"i_B{h}": bi, f"i_C{h}": zi,
                          f"i_D{h}": Const(1, 1), f"o_S{h}": out[2 * c + h]})
        m.submodules[f"ed_ccu2c{c}"] = Instance(
            "CCU2C", p_INIT0=Const(MASKED_SUB_INIT, 16), p_INIT1=Const(MASKED_SUB_INIT, 16),
            p_INJECT1_0="NO", p_INJECT1_1="NO", **ports)
    m.d.comb += s.eq(out[1:w + 1])
