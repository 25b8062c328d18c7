"""The generated three-joint Fuzzy-PI top seen from cocotb, one closed-loop sample at a time.

The top is the three joints on one time-multiplexed core (``fuzzypi3``, ``--channels 3``,
:class:`ChannelRTLController`): joints 0, 1, 2 on three consecutive cycles, ``latency + 2``
clocks per plant sample. :func:`controller` checks a top's meta data and drives it.

One plant sample n (``docs/channels.md``): joint j's (ysp, y) is presented with ``in_ch = j`` on
cycle c + j, and its torque r_j(n) comes with ``out_valid = 1``, ``out_ch = j`` in cycle
c + j + latency; the plant sees r(n) over the step n -> n+1 exactly as in the sample-level
golden loop. The latency is the generator's (``meta``), never a constant here.
"""

from __future__ import annotations

from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

from tb.harness import TB, ports_from_meta

__all__ = ["JOINTS", "ChannelRTLController", "controller"]

#: Joints of the arm (channels 0..2 of the core).
JOINTS = 3


def _no_model(segment):
    raise RuntimeError("the closed loop computes its expectation in lockstep, not per stream")


class ChannelRTLController:
    """Drive a generated ``fuzzypi3 --channels 3`` top: per plant sample, joint j's sample on
    cycle c + j (``in_ch = j``, ``in_valid = 1``), its torque on ``r`` with ``out_valid = 1``
    and ``out_ch = j`` in cycle c + j + latency; the next plant sample starts in the cycle
    after the last torque, so a plant sample takes ``latency + 2`` clocks.

    Checks the cycle contract on the way: ``out_valid`` on exactly the three result cycles,
    ``out_ch`` the joint there, ``r`` unchanged on every other cycle, ``in_ready`` = 1.
    """

    def __init__(self, dut, meta: dict):
        if meta.get("design") != "fuzzypi3" or int(meta.get("channels", 1)) != JOINTS:
            raise ValueError(f"meta must describe a fuzzypi3 --channels {JOINTS} top, not "
                             f"{meta.get('design')!r} with {meta.get('channels', 1)} channel(s)")
        latency = int(meta["latency"])
        if latency < 1:
            raise ValueError(f"the top's latency must be at least 1, not {latency}")
        inputs, outputs = ports_from_meta(meta)
        names = {p.name for p in inputs} | {p.name for p in outputs}
        wanted = {"in_ch", "ysp", "y", "out_ch", "r", "in_ready"}
        if names != wanted:
            raise ValueError(f"a fuzzypi3 --channels 3 top has ports {sorted(wanted)}, not "
                             f"{sorted(names)}")
        by_name = {p.name: p for p in inputs + outputs}
        self._latency = latency
        self._tb = TB(dut, inputs=inputs, outputs=outputs, latency=latency, model=_no_model)
        self._clk = dut.clk
        self._valid = dut.in_valid
        self._out_valid = dut.out_valid
        self._ports = (by_name["ysp"], by_name["y"])
        self._in_ch, self._ysp, self._y = dut.in_ch, dut.ysp, dut.y
        self._out_ch, self._r, self._ready = dut.out_ch, dut.r, dut.in_ready
        self._held = (0,) * JOINTS
        self._r_now = 0
        self._cycles = 0

    @property
    def latency(self) -> int:
        return self._latency

    @property
    def clocks_per_sample(self) -> int:
        """Clock cycles per plant sample: the latency and two (three samples in a row)."""
        return self._latency + JOINTS - 1

    @property
    def last(self) -> tuple:
        return self._held

    @property
    def cycles(self) -> int:
        return self._cycles

    def _read_r(self) -> int:
        try:
            return self._r.value.to_signed()
        except ValueError as exc:
            raise AssertionError(f"r holds X or Z bits after {self._cycles} cycles: "
                                 f"{self._r.value}") from exc

    async def start(self) -> None:
        """Clock and reset, then the C cycles in which the core clears its state memories
        (``in_ready = 0``); then ``in_ready = 1``, ``out_valid = 0``, ``r = 0``."""
        await self._tb.start()
        edge = RisingEdge(self._clk)
        for k in range(JOINTS):
            await ReadOnly()
            assert int(self._ready.value) == 0, f"in_ready is 1 {k} cycle(s) after the reset"
            await edge
        await ReadOnly()
        assert int(self._ready.value) == 1, f"in_ready is 0 {JOINTS} cycles after the reset"
        assert int(self._out_valid.value) == 0, "out_valid is not 0 after the reset"
        assert self._read_r() == 0, f"r is {self._read_r()} after the reset, not 0"

    async def sample(self, ysp, y) -> tuple:
        """Present joints 0, 1, 2 of one plant sample and return their torques (3 raw ints)."""
        for port, values in zip(self._ports, (ysp, y)):
            for value in values:
                if not port.min_int <= value <= port.max_int:
                    raise ValueError(f"{port.name} must be in [{port.min_int}, "
                                     f"{port.max_int}], not {value}")
        edge = RisingEdge(self._clk)
        got = [None] * JOINTS
        for e in range(self.clocks_per_sample):
            await FallingEdge(self._clk)
            if e < JOINTS:
                self._in_ch.value, self._ysp.value, self._y.value = e, ysp[e], y[e]
                self._valid.value = 1
            else:
                self._valid.value = 0
            await edge
            self._cycles += 1
            await ReadOnly()
            j = e - (self._latency - 1)          # the joint whose torque is due now, if any
            assert int(self._ready.value) == 1, f"in_ready is 0 in cycle {self._cycles}"
            r = self._read_r()
            if 0 <= j < JOINTS:
                assert int(self._out_valid.value) == 1, (
                    f"out_valid is 0 {self._latency} cycle(s) after joint {j}'s sample (the "
                    f"meta latency), cycle {self._cycles}")
                assert int(self._out_ch.value) == j, (
                    f"out_ch is {int(self._out_ch.value)} with joint {j}'s torque, cycle "
                    f"{self._cycles}")
                got[j] = r
            else:
                assert int(self._out_valid.value) == 0, (
                    f"out_valid is 1 in cycle {self._cycles}, not a result cycle")
                assert r == self._r_now, (
                    f"r changed to {r} in cycle {self._cycles}, not a result cycle; it must "
                    f"hold {self._r_now}")
            self._r_now = r
        self._held = tuple(got)
        return self._held


def controller(dut, meta: dict):
    """The :class:`ChannelRTLController` of the top of ``meta``."""
    return ChannelRTLController(dut, meta)
