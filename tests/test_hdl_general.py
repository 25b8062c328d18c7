# amaranth: UnusedElaboratable=no
"""amaranth.sim tests of the general TS-FIM (hdl_gen.general) against the golden model
(golden.general.model.evaluate), and its generation and lint through ``python -m hdl_gen``.

Cycle convention (as tests/test_hdl_tsfimm.py): in cycle c the bench sets the inputs, reads
the settled outputs, then waits for the rising edge; a sample presented in cycle c appears in
cycle c + latency with out_valid = 1, and every output is 0 where out_valid is 0.
"""

import dataclasses
import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from sim_stream import corner_inputs, stream
from golden.general.model import evaluate
from golden.general.plan import make_general_plan
from golden.general.random_system import random_system
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.spec import SpecWarning
from hdl_gen.general import GeneralTSFIM, general_cuts, general_presets

ROOT = Path(__file__).resolve().parent.parent
ARCHS = ("oneshot", "pipeline")


def _plan(system):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return make_general_plan(system)


def _stream(dut, raw, valid):
    """Run one stream; return per-cycle (out_valid, [every output])."""
    inputs = {f"x{i}": raw[:, i] for i in range(raw.shape[1])}
    rows = stream(dut, inputs, valid, ("out_valid", *dut.output_ports))
    return [(r["out_valid"], [r[p] for p in dut.output_ports]) for r in rows]




def _check(plan, dut, count=120, seed=1, raw=None):
    """Stream ``count`` samples (``raw``, default random) with gaps; every output equals the
    golden model's, every cycle. Returns the golden vd of the samples."""
    raw = corner_inputs(plan, count, seed) if raw is None else raw
    count = raw.shape[0]
    valid = np.random.default_rng(seed + 7).random(count) < 0.75
    valid[:3] = True
    want = evaluate(plan, raw, divider=dut.divider)["vd"]
    rows = _stream(dut, raw, valid)
    lat = dut.latency
    assert len(rows) == count + lat + 1
    for c, (out_valid, vds) in enumerate(rows):
        s = c - lat
        ok = 0 <= s < count and bool(valid[s])
        assert out_valid == int(ok), f"cycle {c}: out_valid {out_valid}"
        expected = [int(v) for v in want[s]] if ok else [0] * len(vds)
        assert vds == expected, f"cycle {c} (sample {s}, inputs {raw[s] if ok else None}): " \
                                f"{vds} != {expected}"
    return want


# -- hand-built systems -----------------------------------------------------------------------

def _k1_trap():
    """k = 1, physical range [0, 10]; trapezoids with a vertical edge at each end; linear and
    constant consequents."""
    x = Input("level", 0.0, 10.0, (MF("low", "trap", (0.0, 0.0, 2.0, 4.0)),
                                   MF("ok", "tri", (2.0, 5.0, 8.0)),
                                   MF("high", "trap", (6.0, 8.0, 10.0, 10.0))))
    rules = (Rule((0,), ((2.0, 1.0),)), Rule((1,), ((0.0, 5.0),)),
             Rule((2,), ((-1.0, 20.0),)))
    return FuzzySystem(n=8, t=4, inputs=(x,), outputs=(Output("y", 0.0, 20.0),), rules=rules)


def _k3(tnorm="prod", defuzz="wtaver"):
    """k = 3: an input without MFs (only in consequents), prod, OR, negation, weights, two
    outputs, rules that drive one output only, and inputs where no rule fires (MID)."""
    a = Input("a", -1.0, 1.0, (MF("lo", "rt", (-0.75, -0.25)),
                               MF("mid", "tri", (-0.5, 0.0, 0.5))))
    b = Input("b", 0.0, 4.0)
    c = Input("c", -2.0, 2.0, (MF("neg", "rt", (-1.0, 0.0)),
                               MF("pos", "trap", (0.0, 0.5, 1.0, 1.5))))
    rules = (
        Rule((0, None, 0), ((1.0, 0.5, 0.0, 2.0), (0.0, 0.0, 0.0, 0.25))),
        Rule((1, None, 1), ((0.0, 0.0, 0.0, -1.0), None), negated=(False, False, True),
             weight=0.75),
        Rule((0, None, 1), (None, (0.0, -0.25, 0.5, 1.0)), connective="or"),
        Rule((1, None, None), ((0.5, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.5)), weight=0.3),
        Rule((None, None, 0), ((0.0, 0.25, -0.5, 0.0), None), negated=(False, False, True),
             connective="or", weight=0.5),
    )
    return FuzzySystem(n=8, t=4, inputs=(a, b, c),
                       outputs=(Output("y", -3.0, 3.0), Output("w", 0.0, 1.0)),
                       rules=rules, tnorm=tnorm, defuzz=defuzz)


def _k2_always():
    """k = 2, min: a rule with no antecedent (s = 2^M, a weight) beside a full 2 x 2 grid."""
    u = Input("u", -4.0, 4.0, (MF("n", "rt", (-2.0, 1.0)), MF("p", "lt", (-1.0, 2.0))))
    v = Input("v", 10.0, 20.0, (MF("cold", "rt", (12.0, 16.0)), MF("hot", "lt", (14.0, 19.0))))
    rules = tuple(Rule((i, j), ((0.25 * (i - j), 0.125 * (i + j), float(i + 2 * j)),))
                  for i in (0, 1) for j in (0, 1))
    rules += (Rule((None, None), ((0.0, 0.0, -1.0),), weight=0.125),)
    return FuzzySystem(n=8, t=4, inputs=(u, v), outputs=(Output("out", -4.0, 4.0),),
                       rules=rules)


def _k1_gauss():
    """k = 1 with smooth MFs (tables) and a triangle."""
    x = Input("x", -1.0, 1.0, (MF("g", "gauss", (0.3, -0.2)), MF("s", "sig", (8.0, 0.4)),
                               MF("t", "tri", (-1.0, -0.5, 0.0))))
    rules = (Rule((0,), ((0.5, 0.25),)), Rule((1,), ((0.0, -0.5),)), Rule((2,), ((1.0, 0.0),)))
    return FuzzySystem(n=8, t=4, inputs=(x,), outputs=(Output("y", -1.0, 1.0),), rules=rules)


def _idle_output():
    """k = 2 with a second output that no rule drives (always its MID)."""
    base = _k2_always()
    rules = tuple(dataclasses.replace(r, consequents=r.consequents + (None,))
                  for r in base.rules)
    return dataclasses.replace(base, outputs=base.outputs + (Output("idle", 1.0, 3.0),),
                               rules=rules, defuzz="wtaver")


SYSTEMS = {
    "k1_trap_step": _k1_trap,
    "k3_prod_or_neg_weights_two_outputs": _k3,
    "k3_min_wtsum": lambda: _k3("min", "wtsum"),
    "k3_prod_wtsum": lambda: _k3("prod", "wtsum"),
    "k2_no_antecedent": _k2_always,
    "k1_smooth": _k1_gauss,
    "k2_output_without_rules": _idle_output,
}


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("name", SYSTEMS)
def test_general_matches_golden(name, arch):
    plan = _plan(SYSTEMS[name]())
    dut = GeneralTSFIM(plan=plan, arch=arch)
    assert dut.stages == general_presets(plan)[arch]
    assert dut.latency == len(dut.stages)
    _check(plan, dut)


@pytest.mark.parametrize("seed", (3, 11, 29))
def test_random_systems_match_golden(seed):
    system = random_system(seed, n=8, t=4)
    plan = _plan(system)
    _check(plan, GeneralTSFIM(plan=plan, arch="pipeline" if seed % 2 else "oneshot"),
           count=80, seed=seed)


def test_every_cut():
    """All cuts at once (the deepest pipeline): still bit-exact."""
    plan = _plan(_k3())
    dut = GeneralTSFIM(plan=plan, stages=general_cuts(plan))
    assert dut.latency == len(general_cuts(plan)) > 8
    _check(plan, dut, count=60)


@pytest.mark.parametrize("defuzz, divider", [("wtaver", "fixed"), ("wtsum", "fixed"),
                                             ("wtaver", "binary32")])
def test_no_rule_fired_gives_mid(defuzz, divider):
    """Inputs where no rule of an output fires (DEN = 0): MID, in the model and in the
    hardware (a stream of such inputs and a few others), with either divider."""
    plan = _plan(_k3("prod", defuzz))
    raw = corner_inputs(plan, 600, 5)
    tr = evaluate(plan, raw, trace=True, divider=divider)
    zero = tr["den"] == 0
    for o, op in enumerate(plan.outputs):
        assert zero[:, o].sum() >= 3 and (~zero[:, o]).sum() >= 3
        assert np.all(tr["vd"][zero[:, o], o] == op.mid)
    assert len({op.mid for op in plan.outputs}) == 2     # distinct, non-trivial MIDs
    assert any(op.mid != 0 for op in plan.outputs)
    pick = np.concatenate([np.flatnonzero(zero.any(axis=1)), np.arange(12)])
    _check(plan, GeneralTSFIM(plan=plan, arch="pipeline", divider=divider), raw=raw[pick])


# -- the binary32 divider ------------------------------------------------------------------------

BINARY32_SYSTEMS = [name for name in SYSTEMS if "wtsum" not in name] + [
    "spec:prod_tnorm", "spec:two_outputs", "spec:sparse_3in", "spec:approx_1in"]


def _system(name):
    from golden.general.spec_toml import load_system

    if name.startswith("spec:"):
        return load_system(ROOT / "specs" / f"{name[5:]}.toml")
    return SYSTEMS[name]()


@pytest.mark.parametrize("name", BINARY32_SYSTEMS)
def test_binary32_matches_golden(name):
    """divider binary32 (the paper's FP2F -> FDiv -> F2FP per output): bit-exact against
    golden.general.model with divider binary32, one-shot and pipelined alternating."""
    plan = _plan(_system(name))
    arch = ARCHS[BINARY32_SYSTEMS.index(name) % 2]
    dut = GeneralTSFIM(plan=plan, arch=arch, divider="binary32")
    assert dut.divider == "binary32"
    assert dut.stages == general_presets(plan, "binary32")[arch]
    if arch == "pipeline":
        assert dut.stages == ("in", "mfm", "om", "out")       # the paper's TS-FIMM-P cuts
    _check(plan, dut, count=100)


@pytest.mark.parametrize("name", ("spec:two_outputs", "k3_prod_or_neg_weights_two_outputs"))
def test_binary32_every_cut(name):
    """Every cut of the binary32 quotient at once (FP2F levels, the 26 divider steps, F2FP),
    two outputs with one level count (k3: NUM of 33 and 32 bits, 6 and 5 normaliser levels:
    fp2f_l5 is a register before the second output's first level): bit-exact."""
    plan = _plan(_system(name))
    cuts = general_cuts(plan, "binary32")
    if name.startswith("k3"):
        assert [o.num.width for o in plan.outputs] == [33, 32] and "fp2f_l5" in cuts
    assert {"fp2f_a", "fp2f_g", "fp2f", "d1", "d26", "div", "f2fp_s", "f2fp_r"} <= set(cuts)
    assert len(cuts) > 40
    dut = GeneralTSFIM(plan=plan, stages=cuts, divider="binary32")
    assert dut.latency == len(cuts)
    _check(plan, dut, count=60)


def test_binary32_wide_numerators():
    """So = 4M = 72 (NUM about 97 bits): the binary32 conversion of a NUM beyond int64, in the
    hardware and in the model (golden.float32.fp2f's narrowing)."""
    plan = _plan(random_system(40, exact=True, tnorm="prod"))
    assert plan.outputs[0].num.width > 90
    _check(plan, GeneralTSFIM(plan=plan, arch="pipeline", divider="binary32"), count=40,
           seed=4)


def test_binary32_refused_for_wtsum():
    plan = _plan(_k3("min", "wtsum"))
    with pytest.raises(ValueError, match="wtaver"):
        GeneralTSFIM(plan=plan, divider="binary32")
    with pytest.raises(ValueError, match="divider must be one of"):
        GeneralTSFIM(plan=_plan(_k1_trap()), divider="float")


def test_ports_and_cost():
    one = GeneralTSFIM(plan=_plan(_k1_trap()))
    assert one.output_ports == ("vd",)
    assert [n for n in one.signature.members] == ["in_valid", "x0", "out_valid", "vd"]
    two = GeneralTSFIM(plan=_plan(_k3()))
    assert two.output_ports == ("vd_y", "vd_w")
    assert [n for n in two.signature.members] == ["in_valid", "x0", "x1", "x2", "out_valid",
                                                  "vd_y", "vd_w"]
    # prod: one multiply per extra antecedent (rules 1, 2: two antecedents each, and, prod);
    # O·Z: a multiplier where Z depends on an input (y: rules 1, 4, 5; w: rule 3)
    assert two.multipliers == 2 + 4
    assert GeneralTSFIM(plan=_plan(_k3("min"))).multipliers == 4
    assert one.multipliers == 2                            # rules low and high


def test_bad_arguments():
    plan = _plan(_k1_trap())
    with pytest.raises(ValueError, match="arch must be one of"):
        GeneralTSFIM(plan=plan, arch="fast")
    with pytest.raises(ValueError, match="unknown cut"):
        GeneralTSFIM(plan=plan, stages=("in", "nope"))
    with pytest.raises(TypeError, match="GeneralPlan"):
        GeneralTSFIM(plan=object())


# -- the generator ------------------------------------------------------------------------------

def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_generate_and_lint_v2_spec(tmp_path):
    spec = ROOT / "specs" / "two_outputs.toml"
    res = _cli("generate", "--design", "tsfimm", "--spec", str(spec), "--arch", "pipeline",
               "-o", str(tmp_path))
    assert res.returncode == 0, res.stderr
    metas = list(tmp_path.glob("*.json"))
    assert len(metas) == 1
    meta = json.loads(metas[0].read_text())
    name = meta["name"]
    assert name.startswith("tsfimm_p_n") and "_s" in name
    assert (tmp_path / f"{name}.v").read_text().count(f"module {name}(") == 1
    gen = meta["general"]
    ports = {p["name"]: p for p in meta["ports"]}
    assert meta["latency"] == gen["latency"] >= 6
    assert set(gen) >= {"n", "t", "m", "cf", "inputs", "outputs", "tnorm", "defuzz",
                        "latency", "multipliers"}
    for j, inp in enumerate(gen["inputs"]):
        assert inp["port"] == f"x{j}" and ports[f"x{j}"]["width"] == gen["n"] + 1
        assert {"center", "scale", "range", "feed", "mfs"} <= set(inp)
    assert [o["port"] for o in gen["outputs"]] == [p for p in ports if p.startswith("vd")]
    for out in gen["outputs"]:
        assert {"center", "scale", "range", "read", "mid"} <= set(out)
    # the generated self-checking testbench (golden vectors of golden.general.model)
    iverilog = shutil.which("iverilog")
    if iverilog:
        sim = tmp_path / "tb.vvp"
        subprocess.run([iverilog, "-g2012", "-o", str(sim), str(tmp_path / f"{name}.v"),
                        str(tmp_path / f"{name}_tb.v")], check=True, timeout=300)
        run = subprocess.run(["vvp", "-n", str(sim)], capture_output=True, text=True,
                             timeout=300)
        assert run.returncode == 0 and "PASS" in run.stdout, run.stdout + run.stderr
    res = _cli("lint", "--design", "tsfimm", "--spec", str(spec), "--arch", "pipeline")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "verilator lint clean" in res.stdout


@pytest.mark.parametrize("args, flag", [
    (("--rules", "active"), "--rules active"),
])
def test_v2_unsupported_options(tmp_path, args, flag):
    spec = ROOT / "specs" / "sparse_3in.toml"
    res = _cli("generate", "--design", "tsfimm", "--spec", str(spec), *args,
               "-o", str(tmp_path))
    assert res.returncode == 2
    # the example's temp MFs meet at 0 (a coverage warning at temp = 110): errors only here
    lines = [ln for ln in res.stderr.strip().splitlines() if ": warning: " not in ln]
    assert len(lines) == 1 and flag in lines[0] and "Traceback" not in res.stderr


def test_v2_binary32_generate(tmp_path):
    """--divider binary32 on a v2 spec: the module name says _b32, the meta the divider; on a
    wtsum system (an imported .fis) a one-line error naming why."""
    spec = ROOT / "specs" / "two_outputs.toml"
    res = _cli("generate", "--design", "tsfimm", "--spec", str(spec), "--arch", "pipeline",
               "--divider", "binary32", "-o", str(tmp_path))
    assert res.returncode == 0, res.stderr
    meta = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert meta["name"].startswith("tsfimm_p_b32_n12_t")
    assert meta["parameters"]["divider"] == meta["general"]["divider"] == "binary32"
    assert meta["stages"] == ["in", "mfm", "om", "out"]
    res = _cli("generate", "--design", "tsfimm", "--fis",
               str(ROOT / "tests" / "data" / "imp_smooth3.fis"), "--divider", "binary32",
               "-o", str(tmp_path / "w"))
    assert res.returncode == 2
    lines = [x for x in res.stderr.strip().splitlines() if "warning:" not in x]
    assert len(lines) == 1 and "--divider binary32" in lines[0] and "wtsum" in lines[0]
    assert "Traceback" not in res.stderr


@pytest.mark.parametrize("divider, n, t", [("fixed", 8, 4), ("binary32", 8, 4),
                                           ("binary32", 16, 10)])
def test_paper_v2_is_the_v1_machine(divider, n, t):
    """specs/paper_v2.toml (the paper's controller as a v2 spec) in the general hardware gives
    the golden model's VD with the same divider, sample by sample, with the same 49
    multipliers as the v1 TS-FIMM; with the fixed divider that VD is the ideal quantiser of
    golden.general.reference (the paper's constants are exact). At N = 16 the stream holds input pairs
    where the two dividers differ, so the binary32 path is really compared."""
    from golden.general.model import evaluate
    from golden.general.spec_toml import load_system
    from golden.general.reference import ideal_quantiser
    from golden import paper_controller

    plan = _plan(load_system(ROOT / "specs" / "paper_v2.toml", n=n, t=t))
    dut = GeneralTSFIM(plan=plan, arch="oneshot", divider=divider)
    assert dut.multipliers == 49
    raw = corner_inputs(plan, 150, 17)
    split = None
    if n == 16:
        pool = np.random.default_rng(5).integers(-(1 << n), 1 << n, size=(200000, 2))
        split = evaluate(plan, pool, divider="binary32")["vd"][:, 0] != \
            evaluate(plan, pool, divider="fixed")["vd"][:, 0]
        assert split.sum() >= 20
        raw = np.concatenate([raw, pool[np.flatnonzero(split)[:20]]])
    want = _check(plan, dut, raw=raw)
    ideal = ideal_quantiser(paper_controller(n=n, t=t), raw)[:, 0]
    if divider == "fixed":
        assert np.array_equal(want[:, 0], ideal)
    else:
        assert np.abs(want[:, 0] - ideal).max() <= 1
        if split is not None:
            assert np.count_nonzero(want[-20:, 0] != ideal[-20:]) == 20


def test_prod_strengths_exact_widths():
    """specs/prod_tnorm.toml (N = 12, ramps of widths 6 and 10 units: M = N + 4 = 16): the
    product t-norm's strengths are exact (docs/numerics.md §3): t_1·t_2 at 2M = 32 bits, the
    weight 0.75 = 3·2^-2 two more, So = 34; the chains stay 17 x 17, and O·Z takes O's So + 1
    bits (35 for the OR rule, O <= 2^34; 34 for the weighted prod rule, O <= 3·2^32)."""
    from golden.general.spec_toml import load_system

    plan = _plan(load_system(ROOT / "specs" / "prod_tnorm.toml"))
    assert (plan.m, plan.so) == (16, 34)
    dut = GeneralTSFIM(plan=plan)
    widths = dut.multiplier_widths
    assert dut.multipliers == len(widths) == 5
    assert widths[:3] == ((17, 17),) * 3
    assert [a for a, _ in widths[3:]] == [35, 34]
    assert plan.outputs[0].den.frac_bits == 34 and plan.outputs[0].num.frac_bits == 34 + 17
    _check(plan, dut, count=60)


def test_wide_exact_strengths_match_golden():
    """A four-input product-t-norm system whose exact strengths need So = 4M = 72 bits (NUM
    about 97): beyond int64 in the model (Python integers), bit-exact in the hardware."""
    plan = _plan(random_system(40, exact=True, tnorm="prod"))
    assert plan.so == 4 * plan.m > 63 and plan.outputs[0].num.width > 90
    _check(plan, GeneralTSFIM(plan=plan, arch="pipeline"), count=40, seed=4)
