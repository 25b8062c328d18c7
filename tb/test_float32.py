"""pytest launcher of the binary32 unit benches (:mod:`tb.cocotb_float32`).

Units: FP2F at the numerator format of the paper's controller at N = 16, T = 10 and at a wide
53-bit input with 40 fractional bits (so that rounding at a half happens at many shifts), the
divider, and F2FP at N = 8 and N = 16. Every unit runs on Icarus; Verilator builds one of each
kind (a Verilator build costs far more than these small simulations), the wide FP2F in CI and
the divider and F2FP ``slow``.
"""

import pytest

from tb.cocotb_float32 import GROUPS
from tb.launch import SIM_BUILD, build, config_name, generate, run, waves_requested

__all__ = ["UNITS", "CASES", "SAMPLES", "test_float32_unit"]

UNITS = [("fp2f", {"n": 16, "t": 10}), ("fp2f", {"width": 53, "frac_bits": 40}),
         ("fdiv", {}), ("f2fp", {"n": 8}), ("f2fp", {"n": 16})]
CASES = [(sim, design, kw) for design, kw in UNITS for sim in ("icarus", "verilator")
         if sim == "icarus" or (design, kw) in (UNITS[1], UNITS[2], UNITS[4])]
SAMPLES = {"icarus": 3000, "verilator": 20000}


@pytest.mark.parametrize("sim,design,kw", [
    pytest.param(s, d, kw, id=f"{s}-{d}-" + "-".join(f"{k}{v}" for k, v in kw.items()),
                 marks=pytest.mark.slow if s == "verilator" and d != "fp2f" else ())
    for s, d, kw in CASES])
def test_float32_unit(sim, design, kw):
    unit = generate(design, **kw)
    handle = build(unit, sim=sim, build_dir=SIM_BUILD / config_name(unit.name, sim=sim,
                                                                  waves=waves_requested()))
    env = {"TB_DESIGN": design, "TB_SEED": 2026, "TB_SHORT": SAMPLES[sim]}
    result = run(handle, test_module="tb.cocotb_float32", env=env,
                 test_filter=rf"\.{design}_against_numpy\b")
    assert len(result.tests) == len(GROUPS[design])
    assert len(result.summaries) == len(GROUPS[design])
    assert all(s["mismatches"] == 0 and s["checked_valid"] > 0 for s in result.summaries)
