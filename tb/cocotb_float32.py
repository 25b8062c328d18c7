"""cocotb tests of the generated binary32 units (``fp2f``, ``fdiv``, ``f2fp``) against numpy.

Each unit top registers its output (latency from the meta data) and has ``in_valid`` /
``out_valid``; every output of every cycle is compared with numpy's float32 result
(:mod:`tb.float32_oracle`), the output being 0 on cycles without a valid sample. The launcher
runs the tests of the unit named by ``TB_DESIGN`` (the test names start with it).
"""

import numpy as np

import cocotb

from tb import float32_oracle as oracle
from tb.config import BenchConfig
from tb.harness import TB, Stimulus

__all__ = ["GROUPS", "fp2f_against_numpy", "fdiv_against_numpy", "f2fp_against_numpy"]

GROUPS = {"fp2f": ("edges", "halves", "random"),
          "fdiv": ("edges", "exact", "near_midpoint", "random"),
          "f2fp": ("halves", "saturation_and_specials", "random")}


def _model(output, fn):
    def model(seg):
        valid = np.asarray(seg["in_valid"])
        return {"out_valid": valid, output: np.where(valid == 1, fn(seg), 0)}
    return model


async def _run(dut, design, group):
    cfg = BenchConfig.from_env()
    assert cfg.meta["design"] == design, f"this top is a {cfg.meta['design']}, not a {design}"
    params = cfg.meta["parameters"]
    rng = cfg.rng(GROUPS[design].index(group))
    count = cfg.short_samples
    if design == "fp2f":
        width, frac = params["width"], params["frac_bits"]
        values = oracle.fp2f_cases(width, frac, rng, count)[group]
        data = {"value": values}
        model = _model("result", lambda s: oracle.fp2f_expected(s["value"], frac))
    elif design == "fdiv":
        a, b = oracle.fdiv_cases(rng, count)[group]
        data = {"a": a.astype(np.int64), "b": b.astype(np.int64)}
        model = _model("q", lambda s: oracle.fdiv_expected(s["a"].astype(np.uint32),
                                                           s["b"].astype(np.uint32)))
    else:
        n = params["n"]
        bits = oracle.f2fp_cases(n, rng, count)[group]
        data = {"f": bits.astype(np.int64)}
        model = _model("value", lambda s: oracle.f2fp_expected(s["f"].astype(np.uint32), n))
    tb = TB.from_meta(dut, cfg.meta, model=model)
    await tb.start()
    result = await tb.run(Stimulus(data), name=f"{design}_{group}")
    assert result.checked_valid == len(next(iter(data.values()))) > 0


@cocotb.parametrize(group=GROUPS["fp2f"])
async def fp2f_against_numpy(dut, group):
    await _run(dut, "fp2f", group)


@cocotb.parametrize(group=GROUPS["fdiv"])
async def fdiv_against_numpy(dut, group):
    await _run(dut, "fdiv", group)


@cocotb.parametrize(group=GROUPS["f2fp"])
async def f2fp_against_numpy(dut, group):
    await _run(dut, "f2fp", group)
