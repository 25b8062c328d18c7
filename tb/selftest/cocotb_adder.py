"""cocotb tests of the harness itself on :mod:`tb.selftest.adder`.

Besides a passing stream, they show that the checker fails on a wrong value, a wrong latency
and a lost output, so that a passing bench means something.
"""

import numpy as np

import cocotb

from tb.config import BenchConfig
from tb.harness import TB, Stimulus


__all__ = ["adder_model", "stream_with_gaps_and_resets_passes", "checker_catches"]

def adder_model(seg):
    valid = np.asarray(seg["in_valid"])
    return {"out_valid": valid, "s": np.where(valid == 1, seg["a"] + seg["b"], 0)}


def _stimulus(cfg, count, salt):
    rng = cfg.rng(salt)
    a = rng.integers(-128, 128, count)
    b = rng.integers(-128, 128, count)
    valid = (rng.random(count) < 0.7).astype(int)
    rst = np.zeros(count, dtype=int)
    rst[count // 3] = 1
    rst[2 * count // 3: 2 * count // 3 + 3] = 1
    return Stimulus({"a": a, "b": b}, valid=valid, rst=rst)


@cocotb.test()
async def stream_with_gaps_and_resets_passes(dut):
    cfg = BenchConfig.from_env()
    tb = TB.from_meta(dut, cfg.meta, model=adder_model)
    await tb.start()
    result = await tb.run(_stimulus(cfg, 300, 1), name="gaps_resets")
    result.assert_ok()
    assert result.expected_valid_out < result.valid_in     # the resets did flush samples


@cocotb.parametrize(fault=["value", "latency", "lost_output"])
async def checker_catches(dut, fault):
    cfg = BenchConfig.from_env()
    model, latency = adder_model, cfg.latency
    if fault == "value":
        def model(seg):
            out = adder_model(seg)
            return out | {"s": np.where(out["out_valid"] == 1, out["s"] + 1, 0)}
    elif fault == "latency":
        latency += 1
    else:
        def model(seg):
            out = adder_model(seg)
            return out | {"out_valid": np.zeros_like(out["out_valid"])}
    tb = TB.from_meta(dut, cfg.meta | {"latency": latency}, model=model)
    await tb.start()
    stim = _stimulus(cfg, 200, 2)
    result = await tb.run(stim, name=f"fault_{fault}", check=False)
    assert result.mismatches > 0, f"a wrong {fault} was not caught"
    try:
        result.assert_ok()
    except AssertionError:
        pass
    else:
        raise AssertionError(f"assert_ok passed with a wrong {fault}")
