"""The registered top of a combinational binary32 unit (:mod:`hdl_gen.float32`).

:class:`RegisteredUnit` adds a valid strobe and an output register to FP2F, FDiv or F2FP, so
that the generator writes them with the same stream contract as the TS-FIMM and the Fuzzy-PI
tops (``in_valid`` -> ``out_valid``, output 0 while ``out_valid`` is 0).
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["RegisteredUnit"]


class RegisteredUnit(wiring.Component):
    """A combinational binary32 unit with a valid strobe and an output register (latency 1).

    ``out_valid`` and every output are loaded on each clock from ``in_valid`` and the unit's
    outputs; an output is 0 on every cycle where ``out_valid`` is 0 (as the TS-FIMM's ``vd``).
    This is the top the generator writes for ``fp2f``, ``fdiv`` and ``f2fp``, so a testbench
    samples them like the other tops.

    Parameters
    ----------
    unit : wiring.Component
        The unit, with a ``latency`` of 0 and a flat signature of ``In``/``Out`` ports.

    Attributes
    ----------
    in_valid : In(1)
    <the unit's inputs>
    out_valid : Out(1)
    <the unit's outputs>

    Notes
    -----
    Latency ``unit.latency + 1``. Cost: the unit and one register per output bit.
    """

    def __init__(self, *, unit):
        if not isinstance(unit, wiring.Component):
            raise TypeError(f"unit must be an amaranth wiring.Component, not {unit!r}")
        if unit.latency != 0:
            raise ValueError(f"unit must be combinational (latency 0), not {unit.latency}")
        self._unit = unit
        members = {"in_valid": In(1)}
        outs = {}
        for name, member in unit.signature.members.items():
            if not member.is_port or member.dimensions:
                raise ValueError(f"unit port {name!r} must be a plain port")
            if name in ("in_valid", "out_valid"):
                raise ValueError(f"unit port {name!r} clashes with the strobes")
            if member.flow == In:
                members[name] = In(member.shape)
            else:
                outs[name] = Out(member.shape)
        members["out_valid"] = Out(1)
        members.update(outs)
        self._outputs = tuple(outs)
        super().__init__(members)

    @property
    def unit(self):
        return self._unit

    @property
    def latency(self) -> int:
        """Clock cycles from the inputs to the outputs: the unit's latency + 1."""
        return self._unit.latency + 1

    def elaborate(self, platform):
        m = Module()
        m.submodules.unit = unit = self._unit
        for name, member in unit.signature.members.items():
            if member.flow == In:
                m.d.comb += getattr(unit, name).eq(getattr(self, name))
        # output register: result = in_valid ? unit(inputs) : 0
        m.d.sync += self.out_valid.eq(self.in_valid)
        for name in self._outputs:
            m.d.sync += getattr(self, name).eq(Mux(self.in_valid, getattr(unit, name), 0))
        return m
