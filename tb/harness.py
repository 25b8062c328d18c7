"""A cocotb testbench for any valid-strobed streaming design: clock, reset, driver, golden-model
alignment and an in-order checker that compares every output on every cycle.

The design under test has a clock ``clk``, a synchronous active-high reset ``rst``, an input
strobe ``in_valid`` with data inputs, and an output strobe ``out_valid`` with data outputs. Its
cycle-level contract (``docs/numerics.md``, "Cycle-level behaviour") is what the checker
enforces:

- the sample presented in cycle s (sampled by the rising edge that ends cycle s) appears on the
  outputs in cycle s + latency, with ``out_valid = 1`` when it was valid;
- a reset in cycle m clears every register at the edge that ends cycle m, so the outputs of cycles
  m + 1 .. m + latency are the reset values (0) and the samples still in flight are lost;
- any state of the design (e.g. the Fuzzy-PI accumulator) restarts from 0 after a reset.

The expected outputs are computed before the simulation from the whole stimulus: the stimulus is
cut at its reset cycles, the golden ``model`` is applied to each reset-free segment (it maps the
per-cycle inputs of a segment, ``in_valid`` included, to the per-cycle outputs the design must
produce ``latency`` cycles later, ``out_valid`` included), and the result is shifted by the
latency that the generator's meta data states. Outputs are sampled after
``await RisingEdge(clk); await ReadOnly()``.

Typical use in a cocotb test::

    tb = TB.from_meta(dut, meta, model=my_model)
    await tb.start()                       # clock and reset
    result = await tb.run(Stimulus({"x0": a, "x1": b}), name="random")
    result.assert_ok()                     # no mismatch, and every valid input came out
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge

from golden.formats import Q

__all__ = ["CLOCK_PERIOD_NS", "Port", "Stimulus", "Expected", "StreamResult",
           "expected_outputs", "Driver", "Checker", "TB", "ports_from_meta"]

#: Clock period of every bench, in ns.
CLOCK_PERIOD_NS = 10


@dataclasses.dataclass(frozen=True)
class Port:
    """One data port of the design under test.

    Attributes
    ----------
    name : str
    width : int
    signed : bool
        Outputs are read with ``.value.to_signed()`` when true, ``.to_unsigned()`` otherwise.
    """

    name: str
    width: int
    signed: bool

    @property
    def min_int(self) -> int:
        return Q(self.width, 0, self.signed).min_int

    @property
    def max_int(self) -> int:
        return Q(self.width, 0, self.signed).max_int


def _as_int_array(name, values, length=None):
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise ValueError(f"stimulus {name!r} must be one-dimensional, not shape {arr.shape}")
    if arr.dtype.kind not in "iub" and arr.dtype != object:
        raise TypeError(f"stimulus {name!r} must hold integers, not {arr.dtype}")
    if arr.dtype.kind == "b":
        arr = arr.astype(np.int64)
    if length is not None and len(arr) != length:
        raise ValueError(f"stimulus {name!r} has {len(arr)} cycles, the others {length}")
    return arr


class Stimulus:
    """What the driver presents on each cycle: ``rst``, ``in_valid`` and every data input.

    Parameters
    ----------
    data : mapping of str to array of int
        One array per data input, all of the same length (one entry per cycle).
    valid : array of int, optional
        ``in_valid`` per cycle; default all 1 (one sample per clock).
    rst : array of int, optional
        ``rst`` per cycle; default all 0.
    """

    def __init__(self, data: Mapping[str, Sequence[int]], *, valid=None, rst=None):
        if not data:
            raise ValueError("stimulus needs at least one data input")
        self.data = {}
        length = None
        for name, values in data.items():
            arr = _as_int_array(name, values, length)
            length = len(arr)
            self.data[name] = arr
        self.length = length
        self.valid = (np.ones(length, dtype=np.int64) if valid is None
                      else _as_int_array("in_valid", valid, length).astype(np.int64))
        self.rst = (np.zeros(length, dtype=np.int64) if rst is None
                    else _as_int_array("rst", rst, length).astype(np.int64))
        for name, arr in (("in_valid", self.valid), ("rst", self.rst)):
            if not np.isin(arr, (0, 1)).all():
                raise ValueError(f"stimulus {name!r} must be 0 or 1 on every cycle")

    def __len__(self) -> int:
        return self.length

    @classmethod
    def idle(cls, length: int, names: Sequence[str]) -> "Stimulus":
        """``length`` cycles with ``in_valid = 0`` and every data input 0."""
        zeros = np.zeros(length, dtype=np.int64)
        return cls({n: zeros for n in names}, valid=zeros)

    def __add__(self, other: "Stimulus") -> "Stimulus":
        if set(self.data) != set(other.data):
            raise ValueError(f"cannot join stimuli with inputs {sorted(self.data)} and "
                             f"{sorted(other.data)}")
        cat = lambda a, b: np.concatenate([a, b]) if a.dtype == b.dtype else \
            np.concatenate([a.astype(object), b.astype(object)])
        return Stimulus({k: cat(v, other.data[k]) for k, v in self.data.items()},
                        valid=np.concatenate([self.valid, other.valid]),
                        rst=np.concatenate([self.rst, other.rst]))

    def inputs_at(self, cycle: int) -> dict:
        """The values driven in ``cycle`` (for reports)."""
        out = {"rst": int(self.rst[cycle]), "in_valid": int(self.valid[cycle])}
        out.update({k: int(v[cycle]) for k, v in self.data.items()})
        return out


@dataclasses.dataclass
class Expected:
    """Per-cycle expected outputs of a stimulus.

    Attributes
    ----------
    outputs : dict of str to list of int
        ``out_valid`` and every data output, one value per cycle.
    source : list of int
        Input cycle whose sample each output cycle shows, -1 for reset values.
    valid_in : int
        Valid samples in the stimulus.
    flushed : int
        Valid samples lost to a reset (presented with ``rst = 1`` or still in flight).
    """

    outputs: dict
    source: list
    valid_in: int
    flushed: int

    @property
    def valid_out(self) -> int:
        """Valid outputs the design must produce (counted from the stimulus alone)."""
        return self.valid_in - self.flushed


def expected_outputs(stim: Stimulus, *, model: Callable, latency: int, outputs: Sequence[str],
                     reset_values: Mapping[str, int] | None = None) -> Expected:
    """Expected outputs on every cycle of ``stim``, see the module docstring.

    Before cycle 0 the design is taken to be in reset (cycles 0 .. latency - 1 show the reset
    values). ``model(segment)`` receives a dict with ``"in_valid"`` and each data input of one
    reset-free segment and returns a dict with ``"out_valid"`` and each name in ``outputs``,
    one value per input cycle of the segment.
    """
    if latency < 1:
        raise ValueError(f"latency must be at least 1 for a registered top, not {latency}")
    n = len(stim)
    names = ["out_valid"] + list(outputs)
    reset_values = {k: 0 for k in names} | dict(reset_values or {})
    exp = {k: [int(reset_values[k])] * n for k in names}
    source = [-1] * n
    # last reset cycle at or before each cycle (-1: the reset before the stimulus)
    rst_idx = np.where(stim.rst == 1, np.arange(n), -1)
    last_rst = np.maximum.accumulate(np.concatenate([[-1], rst_idx]))[1:]
    starts = [0] + [int(m) + 1 for m in np.flatnonzero(stim.rst)]
    ends = [int(m) for m in np.flatnonzero(stim.rst)] + [n]
    for a, b in zip(starts, ends):
        if b <= a:
            continue
        seg = {"in_valid": stim.valid[a:b]} | {k: v[a:b] for k, v in stim.data.items()}
        got = model(seg)
        missing = [k for k in names if k not in got]
        if missing:
            raise KeyError(f"the model returned no {missing}")
        for k in names:
            if len(got[k]) != b - a:
                raise ValueError(f"the model returned {len(got[k])} values of {k!r} for a "
                                 f"segment of {b - a} cycles")
        for k in names:
            vals = [int(v) for v in got[k]]
            col = exp[k]
            for s in range(a, min(b, n - latency)):
                c = s + latency
                if last_rst[c - 1] < s:       # no reset in cycles s .. c - 1
                    col[c] = vals[s - a]
        for s in range(a, min(b, n - latency)):
            if last_rst[s + latency - 1] < s:
                source[s + latency] = s
    valid_in = int(stim.valid.sum())
    shown = sum(1 for s in source if s >= 0 and stim.valid[s])
    return Expected(outputs=exp, source=source, valid_in=valid_in, flushed=valid_in - shown)


@dataclasses.dataclass
class StreamResult:
    """Outcome of checking one stimulus.

    Attributes
    ----------
    name : str
    cycles : int
        Cycles driven and checked.
    valid_in : int
        Valid samples presented.
    expected_valid_out : int
        Valid outputs that should appear (``valid_in`` minus those lost to a reset).
    checked_valid : int
        Cycles with ``out_valid = 1`` observed, each compared with the golden model.
    compared : int
        Output values compared (cycles times outputs, ``out_valid`` included).
    mismatches : int
        Cycles on which some output differed.
    reports : list of str
        The first mismatches, with cycle, inputs, expected and observed values.
    observed : dict of str to list of int
        Every output on every cycle.
    seconds : float
        Simulated wall time.
    """

    name: str
    cycles: int
    valid_in: int
    expected_valid_out: int
    checked_valid: int = 0
    compared: int = 0
    mismatches: int = 0
    reports: list = dataclasses.field(default_factory=list)
    observed: dict = dataclasses.field(default_factory=dict)
    seconds: float = 0.0

    @property
    def samples_per_second(self) -> float:
        return self.cycles / self.seconds if self.seconds > 0 else 0.0

    def record(self) -> dict:
        """The counts as a JSON-ready dict."""
        return {"stream": self.name, "cycles": self.cycles, "valid_in": self.valid_in,
                "expected_valid_out": self.expected_valid_out,
                "checked_valid": self.checked_valid, "compared": self.compared,
                "mismatches": self.mismatches, "seconds": round(self.seconds, 3)}

    def assert_ok(self) -> None:
        """Fail on any mismatch, and unless every expected valid output was seen and checked."""
        assert self.mismatches == 0, (
            f"{self.name}: {self.mismatches} of {self.cycles} cycles differ from the golden "
            f"model; first ones:\n" + "\n".join(self.reports))
        assert self.valid_in > 0, f"{self.name}: the stimulus holds no valid sample"
        assert self.checked_valid == self.expected_valid_out, (
            f"{self.name}: {self.checked_valid} valid outputs seen, "
            f"{self.expected_valid_out} expected")


class Driver:
    """Presents a :class:`Stimulus` on the design's inputs, one cycle per rising edge."""

    def __init__(self, dut, inputs: Sequence[Port], *, clock="clk", reset="rst",
                 in_valid="in_valid"):
        self._clk = getattr(dut, clock)
        self._rst = getattr(dut, reset)
        self._valid = getattr(dut, in_valid)
        self._ports = [(p, getattr(dut, p.name)) for p in inputs]

    def idle(self, *, rst: int = 0) -> None:
        """Drive ``in_valid = 0``, every data input 0 and ``rst``."""
        self._rst.value = rst
        self._valid.value = 0
        for _, handle in self._ports:
            handle.value = 0

    async def run(self, stim: Stimulus) -> None:
        """Drive cycle c, then wait for the edge that ends it; returns after the last edge."""
        cols = []
        for port, handle in self._ports:
            values = stim.data[port.name]
            lo, hi = int(np.min(values)), int(np.max(values))
            if lo < port.min_int or hi > port.max_int:
                raise ValueError(f"stimulus {port.name!r} spans [{lo}, {hi}], outside the "
                                 f"port's range [{port.min_int}, {port.max_int}]")
            cols.append((handle, [int(v) for v in values]))
        valid = [int(v) for v in stim.valid]
        rst = [int(v) for v in stim.rst]
        edge = RisingEdge(self._clk)
        prev_valid = prev_rst = None
        for c in range(len(stim)):
            if rst[c] != prev_rst:
                self._rst.value = prev_rst = rst[c]
            if valid[c] != prev_valid:
                self._valid.value = prev_valid = valid[c]
            for handle, values in cols:
                handle.value = values[c]
            await edge


def _read(handle, signed: bool, bit: bool):
    value = handle.value
    try:
        if bit:                  # a single bit reads as a Logic
            return int(value)
        return value.to_signed() if signed else value.to_unsigned()
    except ValueError:           # X or Z bits
        return str(value)


class Checker:
    """Compares every output with its expected value on every cycle, in order.

    Outputs are sampled in the ReadOnly phase after each rising edge; the first sample is taken
    in the ReadOnly phase of the cycle in which the driver starts (cycle 0).
    """

    def __init__(self, dut, outputs: Sequence[Port], *, clock="clk", out_valid="out_valid",
                 log=None, max_reports: int = 10):
        self._clk = getattr(dut, clock)
        self._ports = [(Port(out_valid, 1, False), getattr(dut, out_valid))]
        self._ports += [(p, getattr(dut, p.name)) for p in outputs]
        self._log = log
        self._max_reports = max_reports

    async def run(self, stim: Stimulus, expected: Expected, latency: int,
                  result: StreamResult) -> None:
        n = len(stim)
        ports = [(p.name, p.signed, p.width == 1, h, expected.outputs[p.name])
                 for p, h in self._ports]
        observed = {name: [None] * n for name, *_ in ports}
        valid_col = observed[ports[0][0]]
        edge = RisingEdge(self._clk)
        read_only = ReadOnly()
        for c in range(n):
            if c:
                await edge
            await read_only
            bad = False
            for name, signed, bit, handle, exp in ports:
                got = _read(handle, signed, bit)
                observed[name][c] = got
                if got != exp[c]:
                    bad = True
            if bad:
                result.mismatches += 1
                if len(result.reports) < self._max_reports:
                    result.reports.append(self._describe(c, stim, expected, observed, latency))
                    if self._log is not None:
                        self._log.error("%s", result.reports[-1])
            if valid_col[c] == 1:
                result.checked_valid += 1
        result.compared += n * len(ports)
        result.observed = observed

    @staticmethod
    def _describe(c, stim, expected, observed, latency) -> str:
        src = expected.source[c]
        where = (f"sample of cycle {src}: inputs {stim.inputs_at(src)}" if src >= 0 else
                 "reset values (a reset or the start lies within the latency)")
        exp = {k: v[c] for k, v in expected.outputs.items()}
        got = {k: v[c] for k, v in observed.items()}
        return f"cycle {c} (latency {latency}), {where}: expected {exp}, got {got}"


class TB:
    """Clock, reset, driver and checker of one streaming design.

    Parameters
    ----------
    dut : cocotb handle
        The top level.
    inputs, outputs : sequence of Port
        Data ports (without ``in_valid`` and ``out_valid``).
    latency : int
        Rising edges from a sample to its result; read it from the generator's meta data.
    model : callable
        Golden model of one reset-free segment, see :func:`expected_outputs`.
    reset_values : mapping, optional
        Output values while the pipeline holds no result (default 0 for every output).
    """

    def __init__(self, dut, *, inputs: Sequence[Port], outputs: Sequence[Port], latency: int,
                 model: Callable, reset_values: Mapping[str, int] | None = None):
        self.dut = dut
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        self.latency = int(latency)
        self.model = model
        self.reset_values = dict(reset_values or {})
        self.log = dut._log
        self.driver = Driver(dut, self.inputs)
        self.checker = Checker(dut, self.outputs, log=self.log)
        self._clock = None

    @classmethod
    def from_meta(cls, dut, meta: Mapping, *, model: Callable, **kwargs) -> "TB":
        """Ports and latency from the generator's meta data (:func:`ports_from_meta`)."""
        inputs, outputs = ports_from_meta(meta)
        for name, info in _port_items(meta):
            if info.get("format") == "axi4-lite" and \
                    str(info.get("direction", "")).lower() in ("in", "input"):
                # a retunable core's AXI4-Lite slave, idle: the power-up parameters
                getattr(dut, name).value = 0
        return cls(dut, inputs=inputs, outputs=outputs, latency=int(meta["latency"]),
                   model=model, **kwargs)

    @property
    def input_names(self):
        return [p.name for p in self.inputs]

    async def start(self) -> None:
        """Start the clock and reset the design."""
        self._clock = Clock(self.dut.clk, CLOCK_PERIOD_NS, unit="ns")
        self._clock.start()
        await self.reset()

    async def reset(self, cycles: int = 2) -> None:
        """Hold ``rst`` for ``cycles`` edges with idle inputs; returns just after the last edge."""
        self.driver.idle(rst=1)
        edge = RisingEdge(self.dut.clk)
        for _ in range(cycles):
            await edge
        self.driver.idle(rst=0)

    def expected(self, stim: Stimulus) -> Expected:
        return expected_outputs(stim, model=self.model, latency=self.latency,
                                outputs=[p.name for p in self.outputs],
                                reset_values=self.reset_values)

    async def run(self, stim: Stimulus, *, name: str, check: bool = True) -> StreamResult:
        """Drive ``stim`` followed by ``latency + 2`` idle cycles and check every cycle.

        Must be called right after a rising edge (after :meth:`start`, :meth:`reset` or a
        previous :meth:`run`). Appends the counts to the summary file named by ``TB_SUMMARY``.
        With ``check`` (default) fails unless :meth:`StreamResult.assert_ok` passes.
        """
        stim = stim + Stimulus.idle(self.latency + 2, self.input_names)
        expected = self.expected(stim)
        result = StreamResult(name=name, cycles=len(stim), valid_in=expected.valid_in,
                              expected_valid_out=expected.valid_out)
        t0 = time.perf_counter()
        drive = cocotb.start_soon(self.driver.run(stim))
        await self.checker.run(stim, expected, self.latency, result)
        await drive
        result.seconds = time.perf_counter() - t0
        self.log.info("%s: %d cycles, %d valid in, %d valid out checked, %d mismatches, "
                      "%.0f cycles/s", name, result.cycles, result.valid_in,
                      result.checked_valid, result.mismatches, result.samples_per_second)
        summary = os.environ.get("TB_SUMMARY")
        if summary:
            with open(summary, "a") as fh:
                fh.write(json.dumps(result.record() | {"check": bool(check)}) + "\n")
        if check:
            result.assert_ok()
        return result


def ports_from_meta(meta: Mapping) -> tuple:
    """Data input and output ports (without clk, rst and the strobes) of a generated top."""
    skip = {"clk", "rst", "in_valid", "out_valid"}
    inputs, outputs = [], []
    for name, info in _port_items(meta):
        if name in skip or info.get("format") == "axi4-lite":
            # (a retunable core's AXI4-Lite slave: not a data port, TB.from_meta ties it idle)
            continue
        port = Port(name, int(info["width"]), bool(info.get("signed", False)))
        direction = str(info.get("direction", info.get("dir", ""))).lower()
        if direction in ("in", "input"):
            inputs.append(port)
        elif direction in ("out", "output"):
            outputs.append(port)
        else:
            raise ValueError(f"meta port {name!r} has no direction in/out: {info!r}")
    return inputs, outputs


def _port_items(meta):
    ports = meta["ports"]
    if isinstance(ports, Mapping):
        return list(ports.items())
    return [(p["name"], p) for p in ports]
