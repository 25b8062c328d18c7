"""pytest launcher of the RTL-in-the-loop bench (:mod:`tb.loop.cocotb_loop`).

The generated three-joint Fuzzy-PI top (N = 16, T = 10, the torque limits of docs/spec.md §6:
the three joints time multiplexed on one core, ``fuzzypi3``, each joint's limits
in the core's table) closes the loop around the Python arm from t = 0 and must equal the
golden closed loop on every sample (torques and trajectory, bit for bit):

==========================  ========================================================
configuration               samples (plant time)
==========================  ========================================================
Verilator, both, ctypes     200,000 (2 s: the first set-point step and the settling
(:mod:`tb.loop.direct`)     after it, every joint leaves its torque limit)
Verilator, one-shot,        3,000 (0.03 s: joints 2 and 3 leave their limits) through
cocotb                      the cocotb scheduler
Icarus, pipeline, cocotb    3,000 (0.03 s: joints 2 and 3 leave their limits;
                            marked slow: ``pytest -m slow tb/test_loop.py``)
==========================  ========================================================

The direct runs (the Verilated top called through ctypes) also check, in CI, that a torque
perturbed by one LSB and a one-LSB Verilog mutant make the run fail.

``TB_LOOP_SAMPLES`` overrides the sample counts, ``TB_SIM`` / ``TB_ARCH`` restrict the
configurations, and ``TB_LOOP_MUTATE=1`` (see :mod:`tb.loop.settings`) perturbs one torque so
that every configuration must fail. ``test_loop_mutant`` (marked slow, outside the CI
selection) checks that such a run fails, at the perturbed sample.
"""

import os

import pytest

from tb import matrix
from tb.loop.runner import run_loop
from tb.loop.settings import LoopSettings

N_BITS = 16
T_BITS = 10
#: (simulator, architecture, default samples, engine) of the CI share.
CONFIGS = (("verilator", "oneshot", 200_000, "direct"),
           ("verilator", "pipeline", 200_000, "direct"),
           ("verilator", "oneshot", 3_000, "cocotb"), ("icarus", "pipeline", 3_000, "cocotb"))


def selected() -> list:
    sims = matrix.env_list("TB_SIM", matrix.SIMS)
    archs = matrix.env_list("TB_ARCH", matrix.ARCHS)
    return [c for c in CONFIGS if c[0] in sims and c[1] in archs]


@pytest.mark.parametrize("config", [
    # Icarus (a cocotb step per sample, about 100 samples/s): outside CI's subset, ``slow``
    pytest.param(c, marks=pytest.mark.slow) if c[0] == "icarus" else c for c in selected()],
    ids=lambda c: f"{c[0]}-{c[1]}-n{N_BITS}-{c[3]}")
def test_loop(config):
    sim, arch, samples, engine = config
    settings = LoopSettings.from_env(samples=samples)
    run = run_loop(sim=sim, arch=arch, n=N_BITS, t=T_BITS, settings=settings, engine=engine)
    assert not run.failures, run.failures
    r = run.record
    assert r is not None, "the cocotb test wrote no closed_loop record"
    assert r["checked_valid"] == settings.samples == r["samples"]
    assert r["torque_mismatches"] == 0 and r["reference_torque_mismatches"] == 0
    assert r["trajectory_mismatches"] == 0 and r["apply_error"] is None
    # one core: three samples in a row, then the latency of the last (latency + 2 clocks)
    assert r["clocks_per_sample"] == r["latency"] + 2
    assert r["cycles"] == settings.samples * r["clocks_per_sample"]
    # the run exercised torques inside the limits, not only the saturated ones
    assert sum(r["saturated_samples"]) < 3 * settings.samples
    assert run.passed
    print(f"{run.name} on {sim}: {r['checked_valid']} samples ({r['plant_seconds']:g} s of "
          f"plant time, {r['cycles']} clocks) equal the golden loop; loop {r['seconds']:.1f} s "
          f"({r['samples_per_second']:.0f} samples/s), build {run.build_seconds:.1f} s")


@pytest.mark.slow
def test_loop_mutant():
    """One LSB added to the RTL torque of joint 2 at sample 1,000: the run must fail there."""
    settings = LoopSettings(samples=2_000, mutate=True, mutate_joint=1, mutate_at=1_000)
    run = run_loop(sim=os.environ.get("TB_SIM", "verilator").split(",")[0], arch="oneshot",
                   n=N_BITS, t=T_BITS, settings=settings)
    assert not run.passed
    assert run.failures, "the cocotb test passed with a perturbed torque"
    r = run.record
    # both controllers see the same sensor values, so only the perturbed sample differs ...
    assert r["torque_mismatches"] == 1
    assert r["reports"][0].startswith("sample 1000 ")
    # ... and the arm it drives leaves the golden trajectory from the next sample on
    assert r["trajectory_mismatches"] > 0


@pytest.mark.slow
def test_loop_verilog_mutant():
    """Joint 1's IM clamps to vmax - 1 LSB in the Verilog: the run must fail at sample 0."""
    settings = LoopSettings(samples=300)
    run = run_loop(sim=os.environ.get("TB_SIM", "icarus").split(",")[0], arch="pipeline",
                   n=N_BITS, t=T_BITS, settings=settings, verilog_mutant="vmax_minus_one_lsb")
    assert not run.passed
    assert run.failures, "the cocotb test passed on the mutant"
    r = run.record
    assert r["torque_mismatches"] > 0
    assert r["reports"][0].startswith("sample 0 ")


def test_loop_direct_mutant():
    """ctypes engine: one LSB on joint 2's torque at sample 1,000 fails there, and the arm the
    RTL then drives itself leaves the golden trajectory."""
    settings = LoopSettings(samples=3_000, mutate=True, mutate_joint=1, mutate_at=1_000)
    run = run_loop(sim="verilator", arch="oneshot", n=N_BITS, t=T_BITS, settings=settings,
                   engine="direct")
    assert not run.passed
    r = run.record
    assert r["torque_mismatches"] == 1
    assert r["reports"][0].startswith("sample 1000 ")
    assert r["closed_loop_samples"] == 2_000
    assert r["trajectory_mismatches"] > 0 and r["reference_torque_mismatches"] > 0


def test_loop_direct_verilog_mutant():
    """ctypes engine: joint 1's IM clamping to vmax - 1 LSB fails from sample 0."""
    run = run_loop(sim="verilator", arch="pipeline", n=N_BITS, t=T_BITS,
                   settings=LoopSettings(samples=500), verilog_mutant="vmax_minus_one_lsb",
                   engine="direct")
    assert not run.passed
    r = run.record
    assert r["torque_mismatches"] > 0
    assert r["reports"][0].startswith("sample 0 ")
