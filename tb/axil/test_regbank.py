"""pytest launcher of the register-bank bench (:mod:`tb.axil.cocotb_regbank`).

The top of :mod:`tb.axil.design` is built once per simulator (Icarus in CI; Verilator, whose
build takes most of a minute, is ``slow``) in
``tb/sim_build/axil_regbank_<sim>/``; the eight cocotb tests run in one simulator process, each
records its counts, and the launcher checks that every test compared cycles and saw what it
was meant to. The bench is then run with its model's switch edge moved (one edge late; at the
commit's acceptance): the commit tests must fail, so the check can fail.
``TB_SEED`` overrides the seed.
"""

import os

import pytest

from tb.axil.design import demo_design
from tb.launch import SIM_BUILD, build, config_name, run

__all__ = ["COCOTB_TESTS", "run_bench", "test_regbank", "test_bench_detects_a_misplaced_switch"]

#: cocotb tests in tb.axil.cocotb_regbank.
COCOTB_TESTS = 8
MODULE = "tb.axil.cocotb_regbank"


def _handle(sim):
    return build(demo_design(), sim=sim, build_dir=SIM_BUILD / config_name("axil_regbank", sim=sim))


def run_bench(sim, **kwargs):
    """Build (when changed) and run the bench on ``sim``; return the :class:`tb.launch.RunResult`."""
    env = {"TB_SEED": os.environ.get("TB_SEED", "") or 2024, **kwargs.pop("env", {})}
    return run(_handle(sim), test_module=MODULE, env=env, **kwargs)


@pytest.mark.parametrize("sim", ["icarus", pytest.param("verilator", marks=pytest.mark.slow)])
def test_regbank(sim):
    result = run_bench(sim)
    assert len(result.tests) == COCOTB_TESTS and not result.failed, result.tests
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == COCOTB_TESTS, sorted(streams)
    for name, s in streams.items():
        assert s["mismatches"] == 0 and s["cycles"] > 20, s
        assert s["writes"] == s["b_checked"] + s["b_dropped"], s
        assert s["reads"] == s["r_checked"] + s["r_dropped"], s
    assert sum(s["switches"] for s in streams.values()) >= 15
    print(f"{sim}: " + ", ".join(f"{k} {s['cycles']} cycles" for k, s in streams.items())
          + f"; run {result.seconds:.1f} s")


@pytest.mark.parametrize("skew", ["late", "accept"])
def test_bench_detects_a_misplaced_switch(skew):
    result = run_bench("icarus", env={"TB_AXIL_SKEW": skew}, check=False,
                       testcase="commit_switch_edge,bready_low_delays_switch", quiet=True)
    assert set(result.tests) == {"commit_switch_edge", "bready_low_delays_switch"}, result.tests
    assert all(v and "model and bank differ" in v for v in result.tests.values()), result.tests
