"""cocotb tests of a generated three-joint Fuzzy-PI top against the golden model, every cycle.

The three joints share ``in_valid`` and ``out_valid``; joint j has the torque limits of docs/spec.md §6
(``golden.setpoints.TORQUE_LIMITS_NM``). Expected values come from ``golden.fuzzypi.run3``
applied per reset-free segment and shifted by the latency in the generator's meta data.
Configuration: :mod:`tb.config`.
"""

import numpy as np

import cocotb

from golden import fuzzypi as golden_fuzzypi
from golden.general.convert import controller_system_plan
from golden.setpoints import TORQUE_LIMITS_NM
from tb import stimuli as tsfimm_stimuli
from tb.config import BenchConfig
from tb.fuzzypi import stimuli
from tb.harness import TB, Stimulus

__all__ = ["joint_plans", "fuzzypi3_model"]


def joint_plans(cfg):
    """The three plans: the bench's spec with the torque limits of each joint (a general
    system's: the three the generator states)."""
    if "system" in cfg.meta:
        return cfg.system_plans()
    base = cfg.spec()
    return tuple(controller_system_plan(base.replace(vmin=lo, vmax=hi))
                 for lo, hi in TORQUE_LIMITS_NM)


def fuzzypi3_model(plans, divider="binary32"):
    """Golden model of one reset-free segment: ``r0``, ``r1``, ``r2`` per sample."""
    def model(seg):
        valid = np.asarray(seg["in_valid"]).astype(bool)
        ysp = np.stack([seg[f"ysp{j}"] for j in range(3)], axis=1)
        y = np.stack([seg[f"y{j}"] for j in range(3)], axis=1)
        got = golden_fuzzypi.run3(plans, ysp, y, valid, divider=divider)
        out = {"out_valid": valid.astype(np.int64)}
        out.update({f"r{j}": got["r"][:, j] for j in range(3)})
        return out
    return model


async def _bench(dut):
    cfg = BenchConfig.from_env()
    plans = joint_plans(cfg)
    tb = TB.from_meta(dut, cfg.meta, model=fuzzypi3_model(plans, cfg.divider))
    assert tb.latency == cfg.latency >= 1
    dut._log.info("%s: N=%s T=%s arch=%s latency=%d seed=%d", cfg.meta["name"], cfg.n, cfg.t,
                  cfg.arch, tb.latency, cfg.seed)
    await tb.start()
    return cfg, plans, tb


def _data(streams):
    data = {}
    for j, (ysp, y) in enumerate(streams):
        data[f"ysp{j}"] = ysp
        data[f"y{j}"] = y
    return data


@cocotb.test()
async def single_sample_latency(dut):
    """One valid sample after idle cycles: out_valid rises exactly ``latency`` cycles later."""
    cfg, plans, tb = await _bench(dut)
    big = plans[0].ipm.y.max_int // 2
    one = ([0, big, 0, 0], [0, 0, 0, 0])
    stim = Stimulus(_data([one, one, one]), valid=[0, 1, 0, 0])
    result = await tb.run(stim, name="single_sample")
    ones = [c for c, v in enumerate(result.observed["out_valid"]) if v == 1]
    assert ones == [1 + tb.latency], f"out_valid high on cycles {ones}, expected [{1 + tb.latency}]"


@cocotb.test()
async def per_joint_limits(dut):
    """The same held errors on every joint: each r is pinned at its own vmin and vmax."""
    cfg, plans, tb = await _bench(dut)
    ysp, y = stimuli.held_errors(plans[0], cfg.rng(1), cfg.short_samples)
    result = await tb.run(Stimulus(_data([(ysp, y)] * 3)), name="per_joint_limits")
    for j, plan in enumerate(plans):
        r = result.observed[f"r{j}"]
        assert plan.im.vmax_q in r and plan.im.vmin_q in r, f"joint {j} never reached its limits"
        assert max(r) == plan.im.vmax_q and min(r) == plan.im.vmin_q
    assert plans[1].im.vmax_q != plans[0].im.vmax_q


@cocotb.test()
async def independent_joints(dut):
    """Different streams per joint (tracking, held errors, uniform), with in_valid gaps."""
    cfg, plans, tb = await _bench(dut)
    rng = cfg.rng(2)
    count = cfg.short_samples
    streams = [stimuli.tracking(plans[0], rng, count), stimuli.held_errors(plans[1], rng, count),
               stimuli.uniform(plans[2], rng, count)]
    valid = tsfimm_stimuli.gappy_valid(rng, count)
    result = await tb.run(Stimulus(_data(streams), valid=valid), name="independent_joints")
    assert 0 < result.valid_in < count


@cocotb.test()
async def reset_mid_stream(dut):
    """Resets of 1 and 3 cycles: every joint restarts from E_prev = R_prev = 0."""
    cfg, plans, tb = await _bench(dut)
    rng = cfg.rng(3)
    count = max(cfg.short_samples, 300)
    streams = [stimuli.held_errors(p, rng, count, run=25) for p in plans]
    rst = tsfimm_stimuli.reset_pattern(rng, count, tb.latency)
    result = await tb.run(Stimulus(_data(streams), rst=rst), name="reset_mid_stream")
    assert result.expected_valid_out < result.valid_in, "no sample was in flight at a reset"
