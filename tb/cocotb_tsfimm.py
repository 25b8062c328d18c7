"""cocotb tests of a generated TS-FIM top against the golden model, every output every cycle.

One bench for every system the generator builds: the paper's controller (``TB_SPEC`` empty, at
``TB_N``, ``TB_T``), a v1 or v2 TOML spec, an imported ``.fis`` or ``.fll`` file
(:mod:`tb.tsfim_golden` reads it on its own). The design's ports are ``in_valid``,
``x0 .. x{k-1}`` (signed N + 1), ``out_valid`` and ``vd`` or ``vd_<name>`` per output
(docs/numerics.md §8); the bench checks that the generator's meta data states the same system
(canonical TOML) and exactly those ports. Expected values are ``golden.general.model.evaluate``
(written from docs/numerics.md, independently of the hardware) with the divider of the meta
data, shifted by the latency of the meta data (never a constant here); every output port is
compared with ``==`` on every cycle by :class:`tb.harness.TB`, which also checks that every
valid sample came out, and on every cycle where ``out_valid`` is 0 every output must be 0.

Streams (:mod:`tb.stimuli`): one sample after idle cycles, every breakpoint ±1 LSB of every MF
of every input (smooth MFs: their table segments) with the other inputs swept, the 5^k
saturation corners, the grid of the MSE figures (the paper's 100 x 100 grid for two inputs),
the edge cases of the arithmetic (no rule fired, one rule, saturation, extreme DEN),
``TB_RANDOM`` random samples one per clock, random ``in_valid`` gaps and mid-stream resets.
Configuration: :mod:`tb.config` (``TB_SPEC``, ``TB_N``, ``TB_T``, ``TB_SEED``, ``TB_RANDOM``,
``TB_SHORT``).
"""

import numpy as np

import cocotb

from tb import stimuli
from tb.config import BenchConfig
from tb.harness import TB, Stimulus
from tb.tsfim_golden import (check_meta, divider_of, load_system, make_plan, output_ports,
                             segment_model)

__all__ = ["COCOTB_TESTS"]

#: Number of cocotb tests in this module (the launchers check that all ran).
COCOTB_TESTS = 8


async def _bench(dut):
    cfg = BenchConfig.from_env()
    system = load_system(cfg.spec_path, n=cfg.n, t=cfg.t)
    check_meta(system, cfg.meta)
    plan = make_plan(system)
    ports = output_ports(system)
    divider = divider_of(cfg.meta)
    tb = TB.from_meta(dut, cfg.meta, model=segment_model(plan, ports, divider))
    assert tb.latency == cfg.latency >= 1
    assert [p.name for p in tb.inputs] == [f"x{i}" for i in range(plan.k)]
    assert sorted(p.name for p in tb.outputs) == sorted(ports)
    dut._log.info("%s: k=%d outputs=%d rules=%d N=%d T=%d M=%d tnorm=%s defuzz=%s arch=%s "
                  "divider=%s latency=%d seed=%d spec=%s", cfg.meta["name"], plan.k, len(ports),
                  len(plan.rules), plan.n, plan.t, plan.m, plan.tnorm, plan.defuzz, cfg.arch,
                  divider, tb.latency, cfg.seed, cfg.spec_path or "the paper's controller")
    await tb.start()
    return cfg, system, plan, ports, tb


async def _check(tb, ports, raw, name, **kw):
    result = await tb.run(Stimulus(stimuli.columns(raw), **kw), name=name)
    # the contract: every output is 0 on every cycle where out_valid is 0
    ov = result.observed["out_valid"]
    for p in ports:
        bad = [c for c, (v, d) in enumerate(zip(ov, result.observed[p])) if v == 0 and d != 0]
        assert not bad, f"{name}: {p} != 0 while out_valid = 0 on cycles {bad[:10]}"
    return result


@cocotb.test()
async def single_sample_latency(dut):
    """One valid sample after idle cycles: out_valid rises exactly ``latency`` cycles later."""
    cfg, system, plan, ports, tb = await _bench(dut)
    lo, hi = -(1 << plan.n), (1 << plan.n) - 1
    raw = np.array([[0] * plan.k, [hi if i % 2 == 0 else lo for i in range(plan.k)],
                    [0] * plan.k])
    result = await _check(tb, ports, raw, "single_sample", valid=[0, 1, 0])
    ones = [c for c, v in enumerate(result.observed["out_valid"]) if v == 1]
    assert ones == [1 + tb.latency], f"out_valid high on cycles {ones}, expected [{1 + tb.latency}]"


@cocotb.test()
async def breakpoints(dut):
    """Every breakpoint of every MF of every input and one LSB either side, the other inputs
    on their ends, ±1/2, 0, breakpoints and random codes."""
    cfg, system, plan, ports, tb = await _bench(dut)
    raw = stimuli.breakpoints(plan, cfg.rng(1))
    await _check(tb, ports, raw, "breakpoints")


@cocotb.test()
async def saturation_corners(dut):
    """-2^N, -2^N + 1, 0, 2^N - 2, 2^N - 1 on every input, in every combination."""
    cfg, system, plan, ports, tb = await _bench(dut)
    await _check(tb, ports, stimuli.corners(plan, rng=cfg.rng(5)), "corners")


@cocotb.test()
async def mse_grid(dut):
    """The grid of the MSE figures rounded to the ports: P = ceil(10000^(1/k)) points per
    input over its declared range (the paper's 100 x 100 grid of [-1, 1]² for two inputs);
    ``TB_GRID_STEP`` > 1 every step-th point of each axis and its last."""
    cfg, system, plan, ports, tb = await _bench(dut)
    raw = stimuli.mse_grid(system, plan, cfg.grid_step)
    points = max(2, int(np.ceil(round(10_000 ** (1.0 / plan.k), 9))))
    axis = len(set(range(0, points, cfg.grid_step)) | {points - 1})
    assert raw.shape == (axis ** plan.k, plan.k)
    await _check(tb, ports, raw, "mse_grid")


@cocotb.test()
async def edge_cases(dut):
    """No rule fired (the MID value), one rule fired, saturated outputs, extreme DEN."""
    cfg, system, plan, ports, tb = await _bench(dut)
    raw = stimuli.special(plan, cfg.rng(6), cfg.short_samples, divider=divider_of(cfg.meta))
    await _check(tb, ports, raw, "edge_cases")


@cocotb.test()
async def random_one_per_clock(dut):
    """``TB_RANDOM`` uniform samples, one per clock (initiation interval 1)."""
    cfg, system, plan, ports, tb = await _bench(dut)
    raw = stimuli.uniform(plan, cfg.rng(2), cfg.random_samples)
    result = await _check(tb, ports, raw, "random_one_per_clock")
    assert result.valid_in == cfg.random_samples == result.checked_valid


@cocotb.test()
async def random_valid_gaps(dut):
    """Random samples with random ``in_valid`` gaps, bursts and pauses (random data on idle
    cycles)."""
    cfg, system, plan, ports, tb = await _bench(dut)
    rng = cfg.rng(3)
    raw = stimuli.uniform(plan, rng, cfg.short_samples)
    valid = stimuli.gappy_valid(rng, cfg.short_samples)
    result = await _check(tb, ports, raw, "random_valid_gaps", valid=valid)
    assert 0 < result.valid_in < cfg.short_samples


@cocotb.test()
async def reset_mid_stream(dut):
    """Resets of 1 and 3 cycles in a full stream: the samples in flight are dropped, out_valid
    stays 0 until the first new sample has had ``latency`` cycles, every output 0 meanwhile."""
    cfg, system, plan, ports, tb = await _bench(dut)
    rng = cfg.rng(4)
    count = max(cfg.short_samples, 4 * (tb.latency + 16))
    raw = stimuli.uniform(plan, rng, count)
    rst = stimuli.reset_pattern(rng, count, tb.latency)
    result = await _check(tb, ports, raw, "reset_mid_stream", rst=rst)
    assert result.expected_valid_out < result.valid_in, "no sample was in flight at a reset"
    # explicit form of the contract, from the observed outputs and the stimulus alone
    out_valid = result.observed["out_valid"]
    for m in np.flatnonzero(rst):
        if m + 1 < len(rst) and rst[m + 1]:
            continue                                  # not the last cycle of this reset
        quiet = out_valid[m + 1:m + 1 + tb.latency]
        assert not any(quiet), f"out_valid = 1 within {tb.latency} cycles after the reset at {m}"
        assert out_valid[m + 1 + tb.latency] == 1, \
            f"the first sample after the reset at {m} did not come out {tb.latency} cycles later"
