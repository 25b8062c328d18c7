"""cocotb tests of a generated ``--channels C`` Fuzzy-PI top (``fuzzypi --channels C``,
``fuzzypi3 --channels 3``, docs/channels.md) against the golden model, every cycle.

Expected values come from ``golden.fuzzypi.run_channels`` with one plan per channel
(``make_channel_plans`` of the v2 text the generator states, so a channel's own vmin, vmax
from ``[[fuzzypi.channels]]`` are the model's too). On every clock ``out_valid``, ``out_ch``,
``r`` and ``in_ready`` are compared: a sample taken in cycle c shows in cycle c + latency
with its channel, ``r`` and ``out_ch`` hold between results, ``in_ready`` is 0 for the C
cycles after a reset (a sample presented then is ignored) and 1 afterwards. Configuration:
:mod:`tb.config` (``TB_SEED``, ``TB_RANDOM``, ``TB_SHORT``).
"""

import json
import os
import time

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

from golden import fuzzypi as golden_fuzzypi
from tb.config import BenchConfig
from tb.harness import CLOCK_PERIOD_NS

__all__ = ["channel_stimulus"]

#: Mismatching cycles described in full (all are counted).
MAX_REPORTS = 10


def channel_stimulus(rng, count: int, channels: int, y_lo: int, y_hi: int) -> dict:
    """``count`` cycles of a channel-tagged stream: segments of random channels, back-to-back
    repeats of one channel, round-robin and two alternating channels; channel numbers >= C
    now and then where the tag can hold them; about one idle cycle in five; set points and
    sensor values over the whole range (the gains saturate) or a few LSB apart (they do not),
    and held errors that drive each channel's accumulator to its limits."""
    bits = max(1, (channels - 1).bit_length())
    ch = np.empty(count, dtype=np.int64)
    pos = 0
    while pos < count:
        n = int(rng.integers(8, 64))
        kind = int(rng.integers(0, 4))
        if kind == 0:
            seg = rng.integers(0, channels, n)
        elif kind == 1:
            seg = np.full(n, rng.integers(0, channels))
        elif kind == 2:
            seg = (int(rng.integers(0, channels)) + np.arange(n)) % channels
        else:
            a, b = rng.integers(0, channels, 2)
            seg = np.where(np.arange(n) % 2 == 0, a, b)
        ch[pos:pos + n] = seg[:count - pos]
        pos += n
    if (1 << bits) > channels:
        absent = rng.random(count) < 0.01
        ch[absent] = rng.integers(channels, 1 << bits, int(absent.sum()))
    valid = (rng.random(count) >= 0.2).astype(np.int64)
    full = rng.integers(y_lo, y_hi + 1, (2, count))
    span = max(1, (y_hi - y_lo) >> 12)
    y = rng.integers(y_lo, y_hi + 1, count)
    near = np.clip(y + rng.integers(-span, span + 1, count), y_lo, y_hi)
    pick = rng.random(count)
    ysp = np.where(pick < 0.4, full[0], near)
    y = np.where(pick < 0.4, full[1], y)
    # held errors of one sign per channel, a few hundred samples long: r pinned at a limit
    hold = rng.random(count) < 0.2
    sign = np.where(rng.random(count) < 0.5, 1, -1)
    ysp = np.where(hold, np.clip(y + sign * span * 8, y_lo, y_hi), ysp)
    return {"in_valid": valid, "in_ch": ch, "ysp": ysp.astype(np.int64),
            "y": y.astype(np.int64)}


class _Bench:
    def __init__(self, dut):
        self.dut = dut
        self.cfg = BenchConfig.from_env()
        meta = self.cfg.meta
        self.channels = int(meta.get("channels", 1))
        assert self.channels > 1, f"{meta['name']} is not a --channels top"
        self.latency = self.cfg.latency
        self.plans = self.cfg.system_plans()
        assert len(self.plans) == self.channels
        self.divider = self.cfg.divider
        self.log = dut._log
        self.cycles = 0

    async def start(self):
        Clock(self.dut.clk, CLOCK_PERIOD_NS, unit="ns").start()
        await self.reset()

    async def reset(self, cycles: int = 2):
        """``rst`` for ``cycles`` edges from the next falling edge, idle inputs; returns at the
        falling edge after the last, ``rst`` released."""
        dut = self.dut
        await FallingEdge(dut.clk)
        dut.rst.value = 1
        dut.in_valid.value = 0
        dut.in_ch.value = 0
        dut.ysp.value = 0
        dut.y.value = 0
        for _ in range(cycles):
            await RisingEdge(dut.clk)
        await FallingEdge(dut.clk)
        dut.rst.value = 0

    def expected(self, stim: dict, ready: np.ndarray) -> dict:
        """What the outputs show after each rising edge of ``stim`` (the first edge after a
        reset is cycle 0): from ``run_channels`` on the samples taken (valid, ready and
        ``in_ch`` < C), shifted by the latency."""
        count = len(stim["in_valid"])
        valid = np.asarray(stim["in_valid"]).astype(bool) & ready
        out = golden_fuzzypi.run_channels(self.plans, stim["in_ch"], stim["ysp"], stim["y"],
                                          valid, channels=self.channels,
                                          divider=self.divider)
        lat = self.latency
        exp = {"out_valid": np.zeros(count, np.int64), "out_ch": np.zeros(count, np.int64),
               "r": np.zeros(count, np.int64), "in_ready": ready.astype(np.int64)}
        src = slice(0, max(0, count - lat + 1))
        dst = slice(lat - 1, count)
        exp["out_valid"][dst] = out["valid"][src]
        exp["out_ch"][dst] = out["ch"][src]
        exp["r"][dst] = out["r"][src]
        return exp

    async def run(self, stim: dict, *, name: str, from_reset: bool, tail: bool = True) -> dict:
        """Drive ``stim`` right after a reset (``from_reset``: its first C cycles are the
        clearing) followed by ``latency + 2`` idle cycles (none without ``tail``: the last
        samples are still in flight when the stream ends), compare every cycle; append the
        counts to ``TB_SUMMARY``; fail on any mismatch."""
        dut, C = self.dut, self.channels
        idle = self.latency + 2 if tail else 0
        stim = {k: np.concatenate([np.asarray(v, np.int64), np.zeros(idle, np.int64)])
                for k, v in stim.items()}
        count = len(stim["in_valid"])
        ready = np.ones(count, bool)
        if from_reset:
            ready[:C] = False
        exp = self.expected(stim, ready)
        got = {k: np.zeros(count, np.int64) for k in exp}
        t0 = time.perf_counter()
        for c in range(count):
            if c:
                await FallingEdge(dut.clk)
            dut.in_valid.value = int(stim["in_valid"][c])
            dut.in_ch.value = int(stim["in_ch"][c])
            dut.ysp.value = int(stim["ysp"][c])
            dut.y.value = int(stim["y"][c])
            await RisingEdge(dut.clk)
            await ReadOnly()
            got["out_valid"][c] = int(dut.out_valid.value)
            got["out_ch"][c] = int(dut.out_ch.value)
            got["r"][c] = dut.r.value.to_signed()
            got["in_ready"][c] = int(dut.in_ready.value)
        # in_ready belongs to the cycle before the edge: it gates the sample presented with it
        ready_seen = np.concatenate([[0 if from_reset else 1], got["in_ready"][:-1]])
        got["in_ready"] = ready_seen
        bad = np.zeros(count, bool)
        for k in exp:
            bad |= exp[k] != got[k]
        reports = [f"cycle {c}: " + ", ".join(f"{k} {got[k][c]} (expected {exp[k][c]})"
                                             for k in exp if got[k][c] != exp[k][c])
                   for c in np.flatnonzero(bad)[:MAX_REPORTS]]
        checked = int(np.count_nonzero(exp["out_valid"] & got["out_valid"]))
        record = {"stream": name, "cycles": count, "valid_in": int(stim["in_valid"].sum()),
                  "expected_valid_out": int(exp["out_valid"].sum()), "checked_valid": checked,
                  "compared": count * len(exp), "mismatches": int(bad.sum()),
                  "seconds": round(time.perf_counter() - t0, 3), "check": True}
        summary = os.environ.get("TB_SUMMARY")
        if summary:
            with open(summary, "a") as fh:
                fh.write(json.dumps(record) + "\n")
        self.log.info("%s: %d cycles, %d results checked, %d mismatches", name, count, checked,
                      record["mismatches"])
        assert not bad.any(), (f"{name}: {int(bad.sum())} of {count} cycles differ from the "
                               f"golden model; first ones:\n" + "\n".join(reports))
        assert checked == int(exp["out_valid"].sum()) > 0
        return {"expected": exp, "got": got}

    def stimulus(self, salt: int, count: int) -> dict:
        y = self.plans[0].ipm.y
        return channel_stimulus(self.cfg.rng(salt), count, self.channels, y.min_int, y.max_int)


@cocotb.test()
async def clearing_after_reset(dut):
    """in_ready is 0 for the C cycles after a reset and samples presented then are ignored;
    then every channel starts from E_prev = R_prev = 0."""
    bench = _Bench(dut)
    await bench.start()
    stim = bench.stimulus(1, bench.channels + 200)
    stim["in_valid"][:bench.channels] = 1           # presented during the clearing: ignored
    await bench.run(stim, name="clearing_after_reset", from_reset=True)


@cocotb.test()
async def random_channels(dut):
    """A long channel-tagged random stream: random orders, back-to-back repeats, round-robin,
    alternating pairs, absent channels, gaps, saturating and linear gains, held errors."""
    bench = _Bench(dut)
    await bench.start()
    stim = bench.stimulus(2, bench.cfg.random_samples + bench.channels)
    result = await bench.run(stim, name="random_channels", from_reset=True)
    exp = result["expected"]
    ok = exp["out_valid"].astype(bool)
    at_limit = np.zeros(bench.channels, bool)
    for c, p in enumerate(bench.plans):
        mine = exp["r"][ok & (exp["out_ch"] == c)]
        at_limit[c] = np.any((mine == p.im.vmin_q) | (mine == p.im.vmax_q))
    assert at_limit.all(), f"channels {np.flatnonzero(~at_limit).tolist()} never hit a limit"


@cocotb.test()
async def resets_mid_stream(dut):
    """Resets of 1 and 3 cycles with samples in flight: the samples in flight give no result,
    and every channel restarts from 0 after the clearing."""
    bench = _Bench(dut)
    await bench.start()
    for k, cycles in enumerate((1, 3, 2)):
        stim = bench.stimulus(10 + k, bench.cfg.short_samples + bench.channels)
        stim["in_valid"][-bench.latency:] = 1         # in flight when the reset comes
        await bench.run(stim, name=f"before_reset_{k}", from_reset=True, tail=k == 2)
        if k < 2:
            await bench.reset(cycles)
