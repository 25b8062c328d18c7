# amaranth: UnusedElaboratable=no
"""The general TS-FIM placed for a target clock (``--fmax``, hdl_gen.general_timing): the
placement's estimates and limits, the fine structure bit-exact against the golden model
(golden.general.model.evaluate) in amaranth.sim every cycle (dense and active-rule machines),
and the generated Verilog's self-checking testbench in Icarus."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from golden.general.random_system import random_system
from golden.general.spec_toml import load_system
from hdl_gen.general import GeneralTSFIM, general_cuts
from hdl_gen.general_active import ActiveGeneralTSFIM, active_general_segments
from hdl_gen.general_timing import fine_cuts, fine_mode, general_segments
from hdl_gen.generate import build
from hdl_gen.timing import MODELS, place

from sim_stream import corner_inputs
from test_deep_options import _reset_registers
from test_hdl_general import ROOT, SYSTEMS, _check, _cli, _plan
from test_hdl_general_active import SYSTEMS as ACTIVE_SYSTEMS
from test_hdl_general_active import _check as _check_active


def _placed(plan, target="ecp5", fmax=100):
    return place(general_segments(plan, target), target=target, fmax_mhz=fmax)


@pytest.mark.parametrize("name", SYSTEMS)
def test_placed_general_matches_golden(name):
    plan = _plan(SYSTEMS[name]())
    pl = _placed(plan)
    dut = GeneralTSFIM(plan=plan, stages=pl.stages, target="ecp5")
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


@pytest.mark.parametrize("seed", (3, 11, 29, 57))
@pytest.mark.parametrize("target", ("ecp5", "xc6v"))
def test_placed_random_systems_match_golden(seed, target):
    """Random systems (k inputs, rule lists, both t-norms, smooth MFs, several outputs, both
    defuzzifications) placed for 100 MHz: bit-exact."""
    plan = _plan(random_system(seed, n=8, t=4))
    pl = _placed(plan, target)
    _check(plan, GeneralTSFIM(plan=plan, stages=pl.stages, target=target), count=60, seed=seed)


@pytest.mark.parametrize("name", ("k1_trap_step", "k1_smooth"))
def test_placed_one_input_exhaustive(name):
    """Every raw input of a one-input system (N = 8: 512 samples) through the placed machine:
    a rounding off by one anywhere shows."""
    plan = _plan(SYSTEMS[name]())
    raw = np.arange(-(1 << plan.n), 1 << plan.n).reshape(-1, 1)
    _check(plan, GeneralTSFIM(plan=plan, stages=_placed(plan).stages, target="ecp5"), raw=raw)


# -- the active-rule machine ----------------------------------------------------------------


@pytest.mark.parametrize("name", ACTIVE_SYSTEMS)
def test_placed_active_matches_golden(name):
    plan = _plan(ACTIVE_SYSTEMS[name]())
    pl = place(active_general_segments(plan, "ecp5"), target="ecp5", fmax_mhz=100)
    dut = ActiveGeneralTSFIM(plan=plan, stages=pl.stages, target="ecp5")
    assert fine_mode(dut.view, dut.stages) and dut.latency == pl.latency
    _check_active(plan, dut, corner_inputs(plan, 100, 3))
    # every cut, and a single fine one
    _check_active(plan, ActiveGeneralTSFIM(plan=plan, stages=dut.cuts, target="ecp5"),
                  corner_inputs(plan, 60, 4))
    _check_active(plan, ActiveGeneralTSFIM(plan=plan, stages=("wm_in", "out")),
                  corner_inputs(plan, 60, 5))


# -- placement: estimates and limits ---------------------------------------------------------

@pytest.mark.parametrize("target", ("ecp5", "xc6v"))
@pytest.mark.parametrize("name", ("k3_prod_or_neg_weights_two_outputs", "k1_smooth",
                                  "k3_prod_wtsum"))
def test_placement_estimates(name, target):
    """Every stage fits the period unless one segment alone does not (then the placement says
    so); a faster clock never gives fewer cuts; in and out are always registered."""
    plan = _plan(SYSTEMS[name]())
    segs = general_segments(plan, target)
    longest = max(ns for _, ns in segs.cuts)
    reg = MODELS[target].reg_ns
    for fmax in (25, 50, 100, 150, 200):
        pl = place(segs, target=target, fmax_mhz=fmax)
        assert pl.stages[0] == "in" and pl.stages[-1] == "out"
        assert pl.slowest_ns <= max(1000 / fmax, longest + reg) + 1e-9
        assert pl.limited == (longest > 1000 / fmax - reg)
        assert pl.estimated_mhz >= fmax or pl.limited
        if fmax > 25:
            assert pl.latency >= place(segs, target=target, fmax_mhz=fmax / 2).latency
        # the structure the estimate describes: a fine cut at least
        assert fine_mode(GeneralTSFIM(plan=plan, target=target).view, pl.stages)


def test_placement_limited_by_one_segment():
    """At 400 MHz on ECP5 a hard multiplier (6.2 ns) cannot fit 2.5 ns: the placement is
    limited, its slowest stage is that segment, and every cut is enabled."""
    plan = _plan(SYSTEMS["k3_prod_or_neg_weights_two_outputs"]())
    segs = general_segments(plan, "ecp5")
    pl = place(segs, target="ecp5", fmax_mhz=400)
    assert pl.limited and pl.estimated_mhz < 400
    assert pl.slowest_ns == pytest.approx(max(ns for _, ns in segs.cuts) + MODELS["ecp5"].reg_ns)
    assert pl.stages == tuple(c for c, ns in segs.cuts)


def test_ecp5_100mhz_needs_the_fine_cuts():
    """The coarse pipeline of the prod system at N = 12 is estimated far below 100 MHz on
    ECP5; the placed one reaches it."""
    plan = _plan(load_system(ROOT / "specs" / "prod_tnorm.toml"))
    pl = _placed(plan)
    assert not pl.limited and pl.estimated_mhz >= 100
    coarse = general_cuts(plan)
    d = MODELS["ecp5"]
    segs = dict(general_segments(plan, "ecp5").cuts)
    # the coarse cut om closes the whole OM: far more than one period
    om = [c for c in fine_cuts(GeneralTSFIM(plan=plan).view) if c.startswith("om")]
    assert "om" in coarse and sum(segs[c] for c in om) > 2 * (10 - d.reg_ns)


# -- the generator ---------------------------------------------------------------------------



def _prod_3in(tmp_path):
    """specs/sparse_3in.toml with the product t-norm: three inputs, prod, wtaver."""
    text = (ROOT / "specs" / "sparse_3in.toml").read_text()
    assert 'tnorm = "min"' in text
    path = tmp_path / "prod_3in.toml"
    path.write_text(text.replace('tnorm = "min"', 'tnorm = "prod"'))
    return path


CASES = {
    "smooth3_fis": (("--fis", "tests/data/imp_smooth3.fis", "--n", "12", "--t", "8"), "all"),
    "prod_3in": (None, "all"),
    "prod_tnorm": (("--spec", "specs/prod_tnorm.toml"), "all"),
    "two_outputs": (("--spec", "specs/two_outputs.toml"), "all"),
    "paper_v2_active": (("--spec", "specs/paper_v2.toml", "--n", "8", "--t", "4"), "active"),
    "approx_1in_active": (("--spec", "specs/approx_1in.toml"), "active"),
}


@pytest.mark.skipif(not shutil.which("iverilog"), reason="needs Icarus Verilog")
@pytest.mark.parametrize("case", CASES)
def test_placed_verilog_self_checks(tmp_path, case):
    """``generate --fmax 100 --target ecp5`` on a v2 system: the placement in the JSON, the
    name tag, only the control registers reset, and the generated self-checking testbench
    (golden vectors of golden.general.model) passes on the Verilog in Icarus."""
    src, rules = CASES[case]
    if src is None:
        src = ("--spec", str(_prod_3in(tmp_path)))
    out = tmp_path / "out"
    res = _cli("generate", "--design", "tsfimm", *src, "--arch", "pipeline", "--fmax", "100",
               "--target", "ecp5", "--rules", rules, "-o", str(out))
    assert res.returncode == 0, res.stderr
    meta = json.loads(next(out.glob("*.json")).read_text())
    name = meta["name"]
    assert name.startswith("tsfimm_p100ecp5_n") and name.endswith("_active") == (rules == "active")
    pl = meta["placement"]
    assert pl["stages"] == meta["stages"] and pl["latency"] == meta["latency"]
    assert pl["target"] == "ecp5" and pl["estimated_fmax_mhz"] >= 100
    assert not pl["limited_by_one_segment"]
    assert meta["parameters"]["fmax_mhz"] == 100 and meta["parameters"]["target"] == "ecp5"
    verilog = (out / f"{name}.v").read_text()
    regs = _reset_registers(verilog)
    assert all(r.endswith("valid") or r.startswith("vd") for r in regs), sorted(regs)
    # a valid strobe per stage (the dividers' last one is their module's out_valid, a name
    # the top's output register shares)
    assert len([r for r in regs if r.endswith("valid")]) >= meta["latency"] - 1
    sim = tmp_path / "tb.vvp"
    # with the simulation models written beside it (the ECP5 registered multipliers)
    models = [str(out / m) for m in meta.get("sim_models", ())]
    subprocess.run(["iverilog", "-g2012", "-o", str(sim), str(out / f"{name}.v"), *models,
                    str(out / f"{name}_tb.v")], check=True, timeout=300)
    run = subprocess.run(["vvp", "-n", str(sim)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "PASS" in run.stdout, run.stdout + run.stderr


@pytest.mark.parametrize("kw, match", [
    (dict(arch="oneshot", fmax=100, target="ecp5"), "fmax needs arch pipeline"),
    (dict(arch="pipeline", target="ecp5"), "target applies with fmax only"),
    (dict(arch="pipeline", fmax=100, target="ecp5", stages="in,out"), "not both"),
    (dict(arch="pipeline", fmax=100, target="ice40"), "fmax needs target"),
    (dict(arch="pipeline", fmax=5000, target="ecp5"), "fmax must be a clock frequency"),
    (dict(arch="pipeline", fmax=100, target="ecp5", rules="active"), "precondition|rule|grid"),
])
def test_v2_fmax_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        build("tsfimm", spec=ROOT / "specs" / "sparse_3in.toml", **kw)


def test_v2_fmax_error_is_one_line(tmp_path):
    res = _cli("generate", "--design", "tsfimm", "--spec", "specs/sparse_3in.toml", "--arch",
               "oneshot", "--fmax", "100", "--target", "ecp5", "-o", str(tmp_path))
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "fmax" in lines[0], res.stderr


def test_v2_default_is_not_placed():
    """Without --fmax a v2 spec keeps the coarse machine (no fine cut, data registers reset)."""
    g = build("tsfimm", "pipeline", spec=ROOT / "specs" / "two_outputs.toml")
    assert "placement" not in g.meta and "fmax_mhz" not in g.meta["parameters"]
    plan = _plan(load_system(ROOT / "specs" / "two_outputs.toml"))
    assert not fine_mode(GeneralTSFIM(plan=plan).view, g.meta["stages"])
    assert any(r.startswith("r_mfm_") for r in _reset_registers(g.verilog))


@pytest.mark.parametrize("target", ("ecp5", "xc6v"))
@pytest.mark.parametrize("name", ("k3_prod_or_neg_weights_two_outputs", "k1_smooth"))
def test_placed_binary32_matches_golden(name, target):
    """--fmax with --divider binary32: the binary32 quotient's fine cuts (FP2F levels, the 26
    divider steps, F2FP) are placed with the rest and the machine stays bit-exact."""
    plan = _plan(SYSTEMS[name]())
    if plan.defuzz != "wtaver":
        pytest.fail(f"{name} must be a wtaver system for this test")
    pl = place(general_segments(plan, target, divider="binary32"), target=target,
               fmax_mhz=100)
    dut = GeneralTSFIM(plan=plan, stages=pl.stages, divider="binary32", target=target)
    assert fine_mode(dut.view, dut.stages, "binary32")
    assert any(s.startswith("fp2f") or s.startswith("f2fp") for s in pl.stages), pl.stages
    assert dut.latency == pl.latency
    _check(plan, dut, count=60)


def test_placed_binary32_generates(tmp_path):
    """generate --fmax --divider binary32 on a v2 spec: a placed binary32 machine."""
    g = build("tsfimm", "pipeline", spec=ROOT / "specs" / "two_outputs.toml", fmax=100,
              target="ecp5", divider="binary32")
    stages = g.meta["stages"]
    assert "f2fp_r" in stages or "f2fp_s" in stages or "fp2f_g" in stages, stages
    assert g.meta["placement"]["target"] == "ecp5"
