"""cocotb tests of a generated one-joint Fuzzy-PI top against the golden model, every cycle.

Expected values come from ``golden.fuzzypi.run`` (written from ``docs/numerics.md``,
independently of the hardware), applied per reset-free segment and shifted by the latency in
the generator's meta data (:class:`tb.harness.TB`). ``out_valid`` and ``r`` are compared on
every cycle: ``r`` holds the last result between valid ones and is 0 after a reset. The
controller state (E_prev, R_prev) advancing only on valid samples is part of what is compared.
Configuration: :mod:`tb.config`.
"""

import numpy as np

import cocotb

from golden import fuzzypi as golden_fuzzypi
from tb import stimuli as tsfimm_stimuli
from tb.config import BenchConfig
from tb.fuzzypi import stimuli
from tb.harness import TB, Stimulus

__all__ = ["fuzzypi_model"]


def fuzzypi_model(plan, divider="binary32"):
    """Golden model of one reset-free segment: ``r`` per sample (held on invalid samples)."""
    def model(seg):
        valid = np.asarray(seg["in_valid"]).astype(bool)
        got = golden_fuzzypi.run(plan, seg["ysp"], seg["y"], valid, divider=divider)
        return {"out_valid": valid.astype(np.int64), "r": got["r"]}
    return model


async def _bench(dut):
    cfg = BenchConfig.from_env()
    plan = cfg.plan()
    tb = TB.from_meta(dut, cfg.meta, model=fuzzypi_model(plan, cfg.divider))
    assert tb.latency == cfg.latency >= 1
    dut._log.info("%s: N=%s T=%s arch=%s divider=%s latency=%d seed=%d spec=%s",
                  cfg.meta["name"], plan.n, plan.t, cfg.arch, cfg.divider, tb.latency, cfg.seed,
                  cfg.spec_path or "paper")
    await tb.start()
    return cfg, plan, tb


def _gains(plan, ysp, y, valid=None):
    """x0, x1 of the valid samples (golden IPM), to check what a stimulus exercises (they do
    not depend on the TS-FIM's divider)."""
    got = golden_fuzzypi.run(plan, ysp, y, valid, divider="fixed")
    ok = got["valid"]
    return got["x0"][ok], got["x1"][ok]


def _assert_both_saturations(plan, x, name):
    lo, hi = plan.ipm.x.min_int, plan.ipm.x.max_int
    assert lo in x and hi in x, f"{name} never reached both saturation bounds"


@cocotb.test()
async def single_sample_latency(dut):
    """One valid sample after idle cycles: out_valid rises exactly ``latency`` cycles later and
    r then holds the sample's R."""
    cfg, plan, tb = await _bench(dut)
    big = plan.ipm.y.max_int // 2
    stim = Stimulus({"ysp": [0, big, 0, 0], "y": [0, 0, 0, 0]}, valid=[0, 1, 0, 0])
    result = await tb.run(stim, name="single_sample")
    ones = [c for c, v in enumerate(result.observed["out_valid"]) if v == 1]
    assert ones == [1 + tb.latency], f"out_valid high on cycles {ones}, expected [{1 + tb.latency}]"
    r = result.observed["r"]
    assert r[1 + tb.latency] != 0 and len(set(r[1 + tb.latency:])) == 1, "r does not hold"


@cocotb.test()
async def gain_saturation(dut):
    """Steps that drive x0 = Kp·ed and x1 = Ki·e to both bounds and back."""
    cfg, plan, tb = await _bench(dut)
    ysp, y = stimuli.x_saturation(plan)
    x0, x1 = _gains(plan, ysp, y)
    _assert_both_saturations(plan, x0, "x0")
    _assert_both_saturations(plan, x1, "x1")
    await tb.run(Stimulus({"ysp": ysp, "y": y}), name="gain_saturation")


@cocotb.test()
async def random_one_per_clock(dut):
    """``TB_RANDOM`` samples with ysp and y uniform over [sM.N], one per clock."""
    cfg, plan, tb = await _bench(dut)
    ysp, y = stimuli.uniform(plan, cfg.rng(2), cfg.random_samples)
    result = await tb.run(Stimulus({"ysp": ysp, "y": y}), name="random_one_per_clock")
    assert result.valid_in == cfg.random_samples == result.checked_valid


@cocotb.test()
async def tracking_steps(dut):
    """Set-point steps with a following sensor: saturated and linear x0, x1 both ways."""
    cfg, plan, tb = await _bench(dut)
    ysp, y = stimuli.tracking(plan, cfg.rng(3), cfg.short_samples)
    x0, x1 = _gains(plan, ysp, y)
    _assert_both_saturations(plan, x0, "x0")
    _assert_both_saturations(plan, x1, "x1")
    lo, hi = plan.ipm.x.min_int, plan.ipm.x.max_int
    assert ((x1 > lo) & (x1 < hi) & (x1 != 0)).any(), "x1 never in its linear range"
    await tb.run(Stimulus({"ysp": ysp, "y": y}), name="tracking_steps")


@cocotb.test()
async def accumulator_limits(dut):
    """Held errors of alternating sign: r pinned at vmax and at vmin, and leaving each."""
    cfg, plan, tb = await _bench(dut)
    ysp, y = stimuli.held_errors(plan, cfg.rng(4), cfg.short_samples)
    result = await tb.run(Stimulus({"ysp": ysp, "y": y}), name="accumulator_limits")
    r = result.observed["r"]
    vmin, vmax = plan.im.vmin_q, plan.im.vmax_q
    assert vmax in r and vmin in r, "r never reached both limits"
    left = [(a, b) for a, b in zip(r, r[1:]) if a in (vmin, vmax) and vmin < b < vmax]
    assert left, "r never left a limit"


@cocotb.test()
async def valid_gaps(dut):
    """Tracking and held-error streams with random in_valid gaps, bursts and pauses: E_prev and
    R_prev advance only on valid samples, r holds in between."""
    cfg, plan, tb = await _bench(dut)
    rng = cfg.rng(5)
    half = cfg.short_samples // 2
    a = stimuli.tracking(plan, rng, half)
    b = stimuli.held_errors(plan, rng, cfg.short_samples - half)
    ysp, y = np.concatenate([a[0], b[0]]), np.concatenate([a[1], b[1]])
    valid = tsfimm_stimuli.gappy_valid(rng, len(ysp))
    result = await tb.run(Stimulus({"ysp": ysp, "y": y}, valid=valid), name="valid_gaps")
    assert 0 < result.valid_in < len(ysp)


@cocotb.test()
async def reset_mid_stream(dut):
    """Resets of 1 and 3 cycles in a full stream: the samples in flight are dropped, r is 0
    until the first new result, which starts from E_prev = R_prev = 0."""
    cfg, plan, tb = await _bench(dut)
    rng = cfg.rng(6)
    count = max(cfg.short_samples, 300)
    ysp, y = stimuli.held_errors(plan, rng, count, run=25)
    valid = tsfimm_stimuli.gappy_valid(rng, count)
    rst = tsfimm_stimuli.reset_pattern(rng, count, tb.latency)
    result = await tb.run(Stimulus({"ysp": ysp, "y": y}, valid=valid, rst=rst),
                          name="reset_mid_stream")
    # explicit form of the contract, from the observed outputs and the stimulus alone
    out_valid, r = result.observed["out_valid"], result.observed["r"]
    for m in np.flatnonzero(rst):
        if m + 1 < len(rst) and rst[m + 1]:
            continue                                  # not the last cycle of this reset
        first = m + 1 + int(np.argmax(valid[m + 1:]))  # first valid sample after the reset
        quiet = slice(m + 1, first + tb.latency)
        assert not any(out_valid[quiet]), f"out_valid = 1 too early after the reset at {m}"
        assert not any(r[quiet]), f"r != 0 before the first result after the reset at {m}"
        assert out_valid[first + tb.latency] == 1
