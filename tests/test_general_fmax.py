# amaranth: UnusedElaboratable=no
"""The general TS-FIM placed for a target clock (``--fmax``, hdl_gen.general_timing): the
placement's estimates, and the fine structure bit-exact against the golden model
(golden.general.model.evaluate) in amaranth.sim, every cycle."""

import numpy as np
import pytest

from golden.general.random_system import random_system
from hdl_gen.general import GeneralTSFIM, general_cuts
from hdl_gen.general_timing import fine_cuts, fine_mode, general_segments
from hdl_gen.timing import MODELS, place

from test_hdl_general import SYSTEMS, _check, _plan


def _placed(plan, target="ecp5", fmax=100):
    return place(general_segments(plan, target), target=target, fmax_mhz=fmax)


@pytest.mark.parametrize("name", SYSTEMS)
def test_placed_general_matches_golden(name):
    plan = _plan(SYSTEMS[name]())
    pl = _placed(plan)
    dut = GeneralTSFIM(plan=plan, stages=pl.stages)
    assert fine_mode(dut.view, dut.stages)
    assert dut.latency == pl.latency
    _check(plan, dut, count=80)


@pytest.mark.parametrize("name", SYSTEMS)
def test_every_fine_cut_and_one(name):
    """Every cut enabled, and a single fine cut (long combinational paths between): both
    bit-exact."""
    plan = _plan(SYSTEMS[name]())
    cuts = fine_cuts(GeneralTSFIM(plan=plan).view)
    _check(plan, GeneralTSFIM(plan=plan, stages=cuts), count=60)
    _check(plan, GeneralTSFIM(plan=plan, stages=("wm_in", "out")), count=60, seed=4)


@pytest.mark.parametrize("name", ("k1_trap_step", "k1_smooth"))
def test_placed_one_input_exhaustive(name):
    """Every raw input of a one-input system (N = 8: 512 samples) through the placed machine:
    a rounding off by one anywhere shows."""
    plan = _plan(SYSTEMS[name]())
    raw = np.arange(-(1 << plan.n), 1 << plan.n).reshape(-1, 1)
    _check(plan, GeneralTSFIM(plan=plan, stages=_placed(plan).stages), raw=raw)


# -- the active-rule machine ----------------------------------------------------------------

from test_hdl_general_active import SYSTEMS as ACTIVE_SYSTEMS  # noqa: E402
from test_hdl_general_active import _check as _check_active  # noqa: E402
from hdl_gen.general_active import ActiveGeneralTSFIM, active_general_segments  # noqa: E402
from sim_stream import corner_inputs  # noqa: E402


@pytest.mark.parametrize("name", ACTIVE_SYSTEMS)
def test_placed_active_matches_golden(name):
    plan = _plan(ACTIVE_SYSTEMS[name]())
    pl = place(active_general_segments(plan, "ecp5"), target="ecp5", fmax_mhz=100)
    dut = ActiveGeneralTSFIM(plan=plan, stages=pl.stages)
    assert fine_mode(dut.view, dut.stages) and dut.latency == pl.latency
    _check_active(plan, dut, corner_inputs(plan, 100, 3))
    # every cut, and a single fine one
    _check_active(plan, ActiveGeneralTSFIM(plan=plan, stages=dut.cuts),
                  corner_inputs(plan, 60, 4))
    _check_active(plan, ActiveGeneralTSFIM(plan=plan, stages=("wm_in", "out")),
                  corner_inputs(plan, 60, 5))
