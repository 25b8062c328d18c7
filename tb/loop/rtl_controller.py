"""The generated three-joint Fuzzy-PI top seen from cocotb, one closed-loop sample at a time.

One sample n of the loop on the clock of the top (``docs/fuzzypi.md``, "Cycle behaviour")::

    falling edge of cycle c        ysp0..2, y0..2 <- sample n, in_valid <- 1
    rising edge ending cycle c     the top takes the sample; in_valid <- 0
    cycles c+1 .. c+latency-1      out_valid = 0, r0..2 hold r(n-1)
    cycle c + latency              out_valid = 1, r0..2 = r(n)   (read after ReadOnly)

The next sample is driven on the falling edge of cycle c + latency, so the loop clocks
``latency`` cycles per plant sample (1 one-shot, 5 pipelined for the paper's cuts): the
controller's latency is on its own clock, and the plant sees r(n) over the step n -> n+1
exactly as in the sample-level golden loop. The latency is the generator's (``meta``), never a
constant here.
"""

from __future__ import annotations

from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

from tb.harness import TB, ports_from_meta

__all__ = ["JOINTS", "RTLController"]

#: Joints of the arm (ports ysp0..2, y0..2, r0..2).
JOINTS = 3


def _no_model(segment):
    raise RuntimeError("the closed loop computes its expectation in lockstep, not per stream")


class RTLController:
    """Drive a generated ``fuzzypi3`` top with one valid sample and read its three torques.

    Parameters
    ----------
    dut : cocotb handle
        The top level.
    meta : dict
        The generator's meta data of that top (design, latency, ports).
    """

    def __init__(self, dut, meta: dict):
        if meta.get("design") != "fuzzypi3":
            raise ValueError(f"meta must describe a fuzzypi3 top, not {meta.get('design')!r}")
        latency = int(meta["latency"])
        if latency < 1:
            raise ValueError(f"the top's latency must be at least 1, not {latency}")
        inputs, outputs = ports_from_meta(meta)
        names = {p.name for p in inputs} | {p.name for p in outputs}
        wanted = {f"{k}{j}" for k in ("ysp", "y", "r") for j in range(JOINTS)}
        if names != wanted:
            raise ValueError(f"a fuzzypi3 top has ports {sorted(wanted)}, not {sorted(names)}")
        by_name = {p.name: p for p in inputs + outputs}
        self._dut = dut
        self._latency = latency
        self._tb = TB(dut, inputs=inputs, outputs=outputs, latency=latency, model=_no_model)
        self._clk = dut.clk
        self._valid = dut.in_valid
        self._out_valid = dut.out_valid
        self._ysp = [(by_name[f"ysp{j}"], getattr(dut, f"ysp{j}")) for j in range(JOINTS)]
        self._y = [(by_name[f"y{j}"], getattr(dut, f"y{j}")) for j in range(JOINTS)]
        self._r = [getattr(dut, f"r{j}") for j in range(JOINTS)]
        self._held = (0,) * JOINTS
        self._cycles = 0

    @property
    def latency(self) -> int:
        """Rising edges from a sample to its torques (the generator's meta data)."""
        return self._latency

    @property
    def clocks_per_sample(self) -> int:
        """Clock cycles the loop spends on one plant sample: the latency."""
        return self._latency

    @property
    def last(self) -> tuple:
        """The torques of the last result (0 after the reset)."""
        return self._held

    @property
    def cycles(self) -> int:
        """Clock cycles run since the reset."""
        return self._cycles

    def _read_r(self) -> tuple:
        try:
            return tuple(h.value.to_signed() for h in self._r)
        except ValueError as exc:
            raise AssertionError(f"r0..r2 hold X or Z bits after {self._cycles} cycles: "
                                 f"{[str(h.value) for h in self._r]}") from exc

    async def start(self) -> None:
        """Clock and reset (:meth:`tb.harness.TB.start`); then r = 0 and out_valid = 0."""
        await self._tb.start()
        await ReadOnly()
        assert int(self._out_valid.value) == 0, "out_valid is not 0 after the reset"
        assert self._read_r() == self._held, f"r0..r2 are {self._read_r()} after the reset, not 0"

    async def sample(self, ysp, y) -> tuple:
        """Present one valid sample and return its torques r(n) (3 raw [sG.N] ints).

        Checks the cycle contract on the way: ``out_valid`` is 0 and ``r`` holds the previous
        torques for ``latency - 1`` cycles, then ``out_valid`` is 1.
        """
        await FallingEdge(self._clk)
        for (port, handle), value in zip(self._ysp + self._y, tuple(ysp) + tuple(y)):
            if not port.min_int <= value <= port.max_int:
                raise ValueError(f"{port.name} must be in [{port.min_int}, {port.max_int}], "
                                 f"not {value}")
            handle.value = value
        self._valid.value = 1
        edge = RisingEdge(self._clk)
        await edge
        self._valid.value = 0
        self._cycles += 1
        for k in range(1, self._latency):
            await ReadOnly()
            assert int(self._out_valid.value) == 0, (
                f"out_valid is 1 {k} cycle(s) after the sample, before the latency "
                f"{self._latency} (cycle {self._cycles})")
            held = self._read_r()
            assert held == self._held, (
                f"r0..r2 changed to {held} {k} cycle(s) after the sample, before its result; "
                f"they must hold {self._held} (cycle {self._cycles})")
            await edge
            self._cycles += 1
        await ReadOnly()
        assert int(self._out_valid.value) == 1, (
            f"out_valid is 0 {self._latency} cycle(s) after the sample (the meta latency), "
            f"cycle {self._cycles}")
        self._held = self._read_r()
        return self._held
