"""Stream a top through its Verilated library and compare every cycle with the golden model.

For every output cycle ``c`` the expectation is that of the input cycle ``c - latency + 1``
(:mod:`tb.bulk.verilated`): ``out_valid`` equal to that cycle's ``in_valid`` (0 during and
right after the reset) and every output equal to the golden response
(:func:`tb.bulk.golden_side.respond`). A cycle where ``out_valid`` or any output differs is one
mismatch; every one is counted.

A reset in mid-stream (a chunk of ``rst = 1`` cycles, :mod:`tb.bulk.stimulus`) drops the samples
in flight: from its first cycle the outputs are those of reset (``out_valid`` 0, every output
0) until the first new result, and the golden model starts again from its reset state. A
``--channels C`` Fuzzy-PI's ``in_ready`` is compared on every cycle too, with no latency: 0 from
the edge of a reset cycle for C cycles (the clearing of its state), 1 otherwise; a sample
presented while it is 0 is not taken.

The simulator runs chunk after chunk in a thread (ctypes releases the GIL); the golden model of
a stateless top (the TS-FIMM) runs on the chunks meanwhile in a pool of threads (numpy releases
the GIL in its array operations), that of a controller (its state goes from chunk to chunk) in
the main thread.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import dataclasses
import os
import time

import numpy as np

from tb.bulk.golden_side import GoldenConfig, respond
from tb.bulk.stimulus import chunks

__all__ = ["Mismatch", "BulkResult", "check_stream", "NOMINAL_RATE", "duration",
           "estimate_line", "eta_line"]

#: Samples per second the harness checks a TS-FIMM at on a quiet 2-core machine
#: (reports/bench_sim.md: 295,000 .. 386,000 at N = 16); the estimate before a stream starts.
NOMINAL_RATE = 300_000


def duration(seconds: float) -> str:
    """``seconds`` in words: ``42 s``, ``7 min 5 s``, ``3 h 12 min``."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60} s"
    return f"{s // 3600} h {s % 3600 // 60} min"


def estimate_line(samples: int, kind: str, rate: float = NOMINAL_RATE) -> str:
    """The notice before a stream: its size and the time it takes at ``rate`` samples/s."""
    return (f"{samples:,} {kind} samples; at about {rate:,.0f} samples/s (a quiet machine, "
            f"reports/bench_sim.md) that is about {duration(samples / rate)}")


def eta_line(checked: int, samples: int, mismatches: int, elapsed: float) -> str:
    """A progress line: samples checked so far, the measured rate and the time left at it."""
    rate = checked / elapsed if elapsed > 0 else 0.0
    left = (f", about {duration((samples - checked) / rate)} left" if rate > 0
            else "")
    return (f"{checked:,} of {samples:,} samples checked ({100 * checked / samples:.1f} %), "
            f"{mismatches} mismatches so far; {rate:,.0f} samples/s{left}")


def _respond_stateless(cfg, valid, inputs):
    return respond(cfg, valid, inputs)[0]


@dataclasses.dataclass
class Mismatch:
    """One mismatching output cycle."""

    cycle: int
    sample_cycle: int
    inputs: dict
    expected: dict
    got: dict

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def describe(self) -> str:
        ins = ", ".join(f"{k}={v}" for k, v in self.inputs.items())
        exp = ", ".join(f"{k}={v}" for k, v in self.expected.items())
        got = ", ".join(f"{k}={v}" for k, v in self.got.items())
        return (f"cycle {self.cycle}: inputs of cycle {self.sample_cycle} ({ins}); "
                f"expected {exp}; got {got}")


@dataclasses.dataclass
class BulkResult:
    samples: int
    cycles: int
    mismatches: int
    first: list
    seconds: float
    sim_seconds: float
    cpu_seconds: float = 0.0

    @property
    def samples_per_s(self) -> float:
        return self.samples / self.seconds if self.seconds > 0 else 0.0


def check_stream(top, cfg: GoldenConfig, *, latency: int, samples: int, kind: str, seed: int,
                 gaps: bool, jobs: int | None = None, keep: int = 5, progress=None,
                 chunk_cycles: int | None = None, input_delay: int = 0) -> BulkResult:
    """Run one stream through ``top`` (a :class:`tb.bulk.verilated.VerilatedTop`) and compare.

    Parameters
    ----------
    latency : int
        Rising edges from a sample to its outputs (the generator's meta data).
    input_delay : int
        Registers between the ports and the core (a netlist's timing wrapper, 1): the core
        sees ``rst`` that many cycles late, so ``in_ready`` changes that many cycles later
        than the core's own (the latency includes the delay already).
    samples : int
        Valid samples of the body.
    kind : {"random", "exhaustive"}
    jobs : int, optional
        Golden-model threads for a stateless top (default: the CPU count; 0: in the main
        thread).
    keep : int
        Mismatches kept with their details (the count covers them all).
    progress : callable, optional
        Called with a message now and then.
    """
    if latency < 1:
        raise ValueError(f"latency must be at least 1, not {latency}")
    top.reset()
    outs = [p.name for p in top.outputs if p.name != "in_ready"]
    ready_port = any(p.name == "in_ready" for p in top.outputs)
    clear = cfg.channels if ready_port else 0
    ins = [p.name for p in top.inputs]
    kw = {} if chunk_cycles is None else {"chunk_cycles": chunk_cycles}
    if cfg.channels > 1:
        kw["channels"] = cfg.channels
    stream = chunks(inputs=top.inputs, samples=samples, latency=latency, kind=kind,
                    design=cfg.design, seed=seed, gaps=gaps, **kw)
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    pool = None
    if not cfg.stateful and jobs > 0:
        pool = cf.ThreadPoolExecutor(max_workers=jobs)
    sim = cf.ThreadPoolExecutor(max_workers=1)
    t0 = time.perf_counter()
    c0 = time.process_time()
    sim_seconds = [0.0]

    def simulate(chunk):
        s0 = time.perf_counter()
        got = top.run(chunk.rst, chunk.valid, chunk.inputs)
        sim_seconds[0] += time.perf_counter() - s0
        return got

    # expectation of the output cycles not yet compared: latency - 1 cycles of reset state
    carry_valid = np.zeros(latency - 1, dtype=bool)
    carry_out = {k: np.zeros(latency - 1, dtype=np.int64) for k in outs}
    carry_in = {k: np.zeros(latency - 1, dtype=np.int64) for k in ins}
    carry_cycle = np.full(latency - 1, -1, dtype=np.int64)
    state = None
    count = 0
    first = []
    cycles = 0
    done_samples = 0
    pending = collections.deque()
    depth = max(2, jobs + 1)

    checked = 0
    last_reset = [-(1 << 40)]        # the last cycle the core saw rst = 1 (in_ready's expectation)
    # rst on its way to the core (the stream starts with a reset, and top.reset() before it)
    core_rst = [np.ones(input_delay, dtype=np.uint8)]

    def compare(item):
        nonlocal carry_valid, carry_out, carry_in, carry_cycle, count, cycles, checked
        chunk, sim_f, gold = item
        got = sim_f.result()
        resp = gold.result() if isinstance(gold, cf.Future) else gold
        c = chunk.cycles
        rvalid = chunk.taken
        if chunk.rst.any():
            # a reset drops the samples in flight: the outputs are those of reset, from the
            # cycle the core sees it (input_delay cycles after the ports)
            cut = int(np.flatnonzero(chunk.rst)[0]) + input_delay
            carry_valid = np.concatenate([carry_valid[:cut], np.zeros_like(carry_valid[cut:])])
            carry_out = {k: np.concatenate([v[:cut], np.zeros_like(v[cut:])])
                         for k, v in carry_out.items()}
        exp_valid = np.concatenate([carry_valid, rvalid])
        exp_out = {k: np.concatenate([carry_out[k], resp[k]]) for k in outs}
        exp_in = {k: np.concatenate([carry_in[k], chunk.inputs[k]]) for k in ins}
        src = np.concatenate([carry_cycle, chunk.start + np.arange(c, dtype=np.int64)])
        bad = got["out_valid"].astype(bool) != exp_valid[:c]
        for k in outs:
            bad |= got[k] != exp_out[k][:c]
        ready = {}
        if ready_port:
            # in_ready after the edge of cycle i: C cycles or more since the last reset cycle
            cyc = chunk.start + np.arange(c, dtype=np.int64)
            # the rst the core sees: the ports' delayed by input_delay cycles
            seen = np.concatenate([core_rst[0], chunk.rst])
            core_rst[0] = seen[c:]
            since = np.maximum.accumulate(np.where(seen[:c] == 1, cyc, last_reset[0]))
            last_reset[0] = int(since[-1])
            ready = {"in_ready": (cyc - since >= clear).astype(np.int64)}
            bad |= got["in_ready"] != ready["in_ready"]
        nbad = int(np.count_nonzero(bad))
        if nbad:
            count += nbad
            for i in np.flatnonzero(bad)[:max(0, keep - len(first))].tolist():
                first.append(Mismatch(
                    cycle=chunk.start + i, sample_cycle=int(src[i]),
                    inputs=({k: int(exp_in[k][i]) for k in ins} | {"in_valid": int(exp_valid[i])}
                            if src[i] >= 0 else {"reset": 1}),
                    expected={"out_valid": int(exp_valid[i])}
                    | {k: int(exp_out[k][i]) for k in outs}
                    | {k: int(v[i]) for k, v in ready.items()},
                    got={"out_valid": int(got["out_valid"][i])}
                    | {k: int(got[k][i]) for k in outs + list(ready)}))
        carry_valid = exp_valid[c:]
        carry_out = {k: v[c:] for k, v in exp_out.items()}
        carry_in = {k: v[c:] for k, v in exp_in.items()}
        carry_cycle = src[c:]
        cycles += c
        checked += int(np.count_nonzero(rvalid))

    try:
        last_report = time.perf_counter()
        for chunk in stream:
            sim_f = sim.submit(simulate, chunk)
            rvalid = chunk.taken
            if chunk.rst.any():
                state = None            # the controllers' state after a reset
            if pool is not None:
                gold = pool.submit(_respond_stateless, cfg, rvalid, chunk.inputs)
            else:
                gold, state = respond(cfg, rvalid, chunk.inputs, state)
            pending.append((chunk, sim_f, gold))
            done_samples += int(rvalid.sum())
            while len(pending) > depth:
                compare(pending.popleft())
            now = time.perf_counter()
            # every 5 s at first, then every tenth of the time so far (at most a minute)
            if progress and now - last_report > min(60.0, max(5.0, (now - t0) / 10)):
                last_report = now
                progress(eta_line(checked, samples, count, now - t0))
        while pending:
            compare(pending.popleft())
    finally:
        sim.shutdown(wait=True, cancel_futures=True)
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    seconds = time.perf_counter() - t0
    return BulkResult(samples=done_samples, cycles=cycles, mismatches=count, first=first,
                      seconds=seconds, sim_seconds=sim_seconds[0],
                      cpu_seconds=time.process_time() - c0)
