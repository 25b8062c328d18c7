"""A two-stage registered adder with valid strobes: the harness's own design under test.

``s = a + b``, latency 2 (an input register and an output register); ``s`` is 0 whenever
``out_valid`` is 0, like the generated tops.
"""

from amaranth.back import verilog
from amaranth.hdl import Module, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from tb.launch import Design

__all__ = ["Adder", "adder_design"]


class Adder(wiring.Component):
    """``s = a + b`` on ``width``-bit signed inputs, latency 2.

    Parameters
    ----------
    width : int
        Width of ``a`` and ``b``; ``s`` has one bit more.
    """

    def __init__(self, *, width=8):
        if not isinstance(width, int) or width < 2:
            raise ValueError(f"width must be an integer >= 2, not {width!r}")
        self._width = width
        super().__init__({"in_valid": In(1), "a": In(signed(width)), "b": In(signed(width)),
                          "out_valid": Out(1), "s": Out(signed(width + 1))})

    @property
    def width(self):
        return self._width

    @property
    def latency(self):
        return 2

    def elaborate(self, platform):
        m = Module()
        a = Signal(signed(self._width))
        b = Signal(signed(self._width))
        valid = Signal()
        # stage 1: register the inputs
        m.d.sync += [a.eq(self.a), b.eq(self.b), valid.eq(self.in_valid)]
        # stage 2: s = a + b, cleared on an invalid slot
        m.d.sync += [self.out_valid.eq(valid), self.s.eq(0)]
        with m.If(valid):
            m.d.sync += self.s.eq(a + b)
        return m


def adder_design(width=8) -> Design:
    """The adder as a :class:`tb.launch.Design`, with meta data shaped like the generator's."""
    top = Adder(width=width)
    text = verilog.convert(top, name="adder", emit_src=False)
    ports = {"in_valid": {"direction": "in", "width": 1, "signed": False},
             "a": {"direction": "in", "width": width, "signed": True},
             "b": {"direction": "in", "width": width, "signed": True},
             "out_valid": {"direction": "out", "width": 1, "signed": False},
             "s": {"direction": "out", "width": width + 1, "signed": True}}
    return Design(name="adder", verilog=text, meta={"latency": top.latency, "ports": ports})
