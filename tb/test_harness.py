"""pytest launcher of the harness self-test (:mod:`tb.selftest.cocotb_adder`)."""

import pytest

from tb.launch import SIM_BUILD, build, config_name, run
from tb.selftest.adder import adder_design


__all__ = ["test_harness_selftest"]

@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_harness_selftest(sim):
    design = adder_design()
    handle = build(design, sim=sim, build_dir=SIM_BUILD / config_name("selftest_adder", sim=sim))
    result = run(handle, test_module="tb.selftest.cocotb_adder", env={"TB_SEED": 7})
    assert len(result.tests) == 4
    assert result.total("checked_valid") > 0
