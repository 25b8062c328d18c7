"""cocotb tests of a generated TS-FIMM top against the golden model, every output every cycle.

Expected values come from the golden model ``golden.general.model.evaluate`` (written from
``docs/numerics.md``, independently of the hardware) of the spec's general form
(``golden.general.convert.controller_plan``), shifted by the latency in the generator's meta data. Every test
drives a stream through :class:`tb.harness.TB`, which compares ``out_valid`` and ``vd`` on every
cycle and checks that every valid sample came out. Configuration: :mod:`tb.config`.
"""

import numpy as np

import cocotb

from golden.general.convert import controller_plan
from golden.general.model import evaluate_pair
from tb import stimuli
from tb.config import BenchConfig
from tb.harness import TB, Stimulus

__all__ = ["tsfimm_model"]


def tsfimm_model(plan, divider="binary32"):
    """Golden model of a TS-FIMM segment: ``vd = evaluate_pair(plan, x0, x1)`` on valid
    samples, else 0.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
        The plan of a system with two inputs and one output.
    divider : str
        The quotient, ``"binary32"`` (default) or ``"fixed"``.
    """
    def model(seg):
        valid = np.asarray(seg["in_valid"])
        vd = evaluate_pair(plan, seg["x0"], seg["x1"], divider=divider)
        return {"out_valid": valid, "vd": np.where(valid == 1, vd, 0)}
    return model


async def _bench(dut):
    cfg = BenchConfig.from_env()
    plan = cfg.plan().tsfim             # the stimuli's breakpoints and ranges
    tb = TB.from_meta(dut, cfg.meta, model=tsfimm_model(controller_plan(cfg.spec()), cfg.divider))
    assert tb.latency == cfg.latency >= 1
    dut._log.info("%s: N=%s T=%s arch=%s divider=%s latency=%d seed=%d spec=%s",
                  cfg.meta["name"], plan.n, plan.t, cfg.arch, cfg.divider, tb.latency, cfg.seed,
                  cfg.spec_path or "paper")
    await tb.start()
    return cfg, plan, tb


async def _check(tb, stim, name):
    result = await tb.run(stim, name=name)
    # the contract: vd is 0 on every cycle where out_valid is 0
    bad = [c for c, (v, d) in enumerate(zip(result.observed["out_valid"], result.observed["vd"]))
           if v == 0 and d != 0]
    assert not bad, f"{name}: vd != 0 while out_valid = 0 on cycles {bad[:10]}"
    return result


@cocotb.test()
async def single_sample_latency(dut):
    """One valid sample after idle cycles: out_valid rises exactly ``latency`` cycles later."""
    cfg, plan, tb = await _bench(dut)
    x = plan.x
    stim = Stimulus({"x0": [0, x.max_int, 0], "x1": [0, x.min_int, 0]}, valid=[0, 1, 0])
    result = await _check(tb, stim, "single_sample")
    ones = [c for c, v in enumerate(result.observed["out_valid"]) if v == 1]
    assert ones == [1 + tb.latency], f"out_valid high on cycles {ones}, expected [{1 + tb.latency}]"


@cocotb.test()
async def breakpoints(dut):
    """Every MF breakpoint and +-1 LSB on each input, the other input swept over a few values."""
    cfg, plan, tb = await _bench(dut)
    x0, x1 = stimuli.breakpoints(plan, cfg.rng(1))
    await _check(tb, Stimulus({"x0": x0, "x1": x1}), "breakpoints")


@cocotb.test()
async def mse_grid(dut):
    """The full 100 x 100 MSE grid, rounded to [sV.N]."""
    cfg, plan, tb = await _bench(dut)
    x0, x1 = stimuli.mse_grid(plan)
    assert len(x0) == stimuli.GRID_POINTS ** 2
    await _check(tb, Stimulus({"x0": x0, "x1": x1}), "mse_grid")


@cocotb.test()
async def saturation_corners(dut):
    """-1 and 1 - 2^-N on each input, against each other, 0 and the codes next to them."""
    cfg, plan, tb = await _bench(dut)
    x0, x1 = stimuli.corners(plan)
    await _check(tb, Stimulus({"x0": x0, "x1": x1}), "corners")


@cocotb.test()
async def random_one_per_clock(dut):
    """``TB_RANDOM`` uniform samples, one per clock (initiation interval 1)."""
    cfg, plan, tb = await _bench(dut)
    x0, x1 = stimuli.uniform(plan, cfg.rng(2), cfg.random_samples)
    result = await _check(tb, Stimulus({"x0": x0, "x1": x1}), "random_one_per_clock")
    assert result.valid_in == cfg.random_samples == result.checked_valid


@cocotb.test()
async def random_valid_gaps(dut):
    """Random samples with random ``in_valid`` gaps, bursts and pauses."""
    cfg, plan, tb = await _bench(dut)
    rng = cfg.rng(3)
    x0, x1 = stimuli.uniform(plan, rng, cfg.short_samples)
    valid = stimuli.gappy_valid(rng, cfg.short_samples)
    result = await _check(tb, Stimulus({"x0": x0, "x1": x1}, valid=valid), "random_valid_gaps")
    assert 0 < result.valid_in < cfg.short_samples


@cocotb.test()
async def reset_mid_stream(dut):
    """Resets of 1 and 3 cycles in a full stream: the samples in flight are dropped, out_valid
    stays 0 until the first new sample has had ``latency`` cycles, vd is 0 meanwhile."""
    cfg, plan, tb = await _bench(dut)
    rng = cfg.rng(4)
    count = max(cfg.short_samples, 200)
    x0, x1 = stimuli.uniform(plan, rng, count)
    rst = stimuli.reset_pattern(rng, count, tb.latency)
    result = await _check(tb, Stimulus({"x0": x0, "x1": x1}, rst=rst), "reset_mid_stream")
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
