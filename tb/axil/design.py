"""The top the register-bank bench simulates: a :class:`~hdl_gen.regbank.RegisterBank` and a probe pipeline.

:class:`RegBankDemo` instantiates the bank with :data:`DEMO_FIELDS` (signed and unsigned, 5,
17, 32 and 40 bits) and forwards all its ports. Beside it, a probe pipeline of latency
:data:`PROBE_LATENCY` uses the two banks the way ``docs/regbank.md`` tells a pipelined core to:
every clock it accepts a sample that carries the value of ``bank``; the sample's last stage
reads ``active_<f>`` when its bit equals ``bank`` and ``previous_<f>`` otherwise, and registers
it on ``probe_<f>``. In the cycle after edge ``n``, ``probe_<f>`` must therefore equal the
``active_<f>`` of the cycle before edge ``n - PROBE_LATENCY`` (the parameter in force when the
sample was accepted). The bank's ``switch_interval`` is the probe's latency.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import Out

from hdl_gen.regbank import RegisterBank
from hdl_gen.regmap import Field

__all__ = ["DEMO_FIELDS", "DEMO_ADDR_WIDTH", "PROBE_LATENCY", "TOP_NAME", "RegBankDemo",
           "demo_design"]

#: The fields of the bench's bank.
DEMO_FIELDS = (Field("s5", 5, signed=True, init=-11),
               Field("u5", 5, signed=False, init=21),
               Field("u17", 17, signed=False, init=0x1A5A5),
               Field("s32", 32, signed=True, init=-123456789),
               Field("s40", 40, signed=True, init=-(1 << 38) + 12345),
               Field("u40", 40, signed=False, init=0xF0_1234_5678))
#: Address ports of the bench's bank (the map takes 10 words: 40 bytes of 256).
DEMO_ADDR_WIDTH = 8
#: Latency of the probe pipeline, and the bank's ``switch_interval``.
PROBE_LATENCY = 4
#: Verilog module name of the top.
TOP_NAME = "regbank_demo"


class RegBankDemo(wiring.Component):
    """The bank's ports, plus ``probe_<field>`` (see the module's docstring).

    Parameters
    ----------
    fields : sequence of hdl_gen.regmap.Field
    addr_width : int
    latency : int
        Latency of the probe pipeline (at least 1), also the bank's ``switch_interval``.
    """

    def __init__(self, fields=DEMO_FIELDS, addr_width=DEMO_ADDR_WIDTH, latency=PROBE_LATENCY):
        self.latency = int(latency)
        self.regbank = RegisterBank(fields, addr_width, switch_interval=self.latency)
        members = dict(self.regbank.signature.members.items())
        for f in self.regbank.fields:
            members[f"probe_{f.name}"] = Out(signed(f.width) if f.signed else unsigned(f.width),
                                             init=f.init)
        super().__init__(members)

    def elaborate(self, platform):
        m = Module()
        m.submodules.regbank = bank = self.regbank
        for name, member in bank.signature.members.items():
            if member.flow == wiring.In:
                m.d.comb += getattr(bank, name).eq(getattr(self, name))
            else:
                m.d.comb += getattr(self, name).eq(getattr(bank, name))
        # reset-less like the banks: the probe runs on through a reset
        carried = [Signal(name=f"probe_bank_{k}", reset_less=True) for k in range(self.latency)]
        m.d.sync += carried[0].eq(bank.bank)
        for k in range(1, self.latency):
            m.d.sync += carried[k].eq(carried[k - 1])
        same = carried[-1] == bank.bank
        for f in bank.fields:
            probe = Signal.like(getattr(self, f"probe_{f.name}"), name=f"probe_r_{f.name}",
                                reset_less=True)
            m.d.sync += probe.eq(Mux(same, getattr(bank, f"active_{f.name}"),
                                     getattr(bank, f"previous_{f.name}")))
            m.d.comb += getattr(self, f"probe_{f.name}").eq(probe)
        return m


def demo_design(fields=DEMO_FIELDS, addr_width=DEMO_ADDR_WIDTH, latency=PROBE_LATENCY):
    """The Verilog of :class:`RegBankDemo` and its meta data, as a :class:`tb.launch.Design`.

    Parameters
    ----------
    fields, addr_width, latency
        As for :class:`RegBankDemo`.

    The meta data holds the register map (``regmap``, :meth:`hdl_gen.regmap.RegisterMap.to_dict`),
    the fields (``fields``: name, width, signed, init), ``probe_latency`` and
    ``switch_interval``.
    """
    from amaranth.back import verilog

    from tb.launch import Design

    top = RegBankDemo(fields, addr_width, latency)
    text = verilog.convert(top, name=TOP_NAME, emit_src=False)
    meta = {"regmap": top.regbank.regmap.to_dict(),
            "fields": [{"name": f.name, "width": f.width, "signed": f.signed, "init": f.init}
                       for f in top.regbank.fields],
            "probe_latency": top.latency, "switch_interval": top.regbank.switch_interval}
    return Design(name=TOP_NAME, verilog=text, meta=meta)
