# amaranth: UnusedElaboratable=no
"""The active-rule TS-FIM of a general system (hdl_gen.general_active) against the golden model
(golden.general.model.evaluate: the active machine computes the dense machine's integers), the
precondition (golden.general.active) and generation and lint through ``python -m hdl_gen``.

Cycle convention (tests/sim_stream.py): in cycle c the bench sets the inputs, reads the settled
outputs, then waits for the rising edge; a sample presented in cycle c appears in cycle
c + latency with out_valid = 1, and every output is 0 where out_valid is 0.
"""

import itertools
import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from golden.general.active import active_grid, active_violation
from golden.general.model import degree, evaluate
from golden.general.plan import make_general_plan
from golden.general.spec_toml import load_system, to_toml
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.spec import SpecWarning
from hdl_gen.general import GeneralTSFIM, general_cuts, general_presets
from hdl_gen.general_active import ActiveGeneralTSFIM

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sim_stream import corner_inputs, stream  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ARCHS = ("oneshot", "pipeline")
WEIGHTS = (1.0, 0.5, 0.75, 0.25, 1.0, 0.375)


def _plan(system):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return make_general_plan(system)


# -- systems that satisfy the precondition --------------------------------------------------

def _k1(tnorm="min", defuzz="wtaver"):
    """k = 1 on [0, 10]: MFs declared right to left (the pair index falls as x rises),
    trapezoids with vertical edges at the range's ends, weights, linear and constant
    consequents."""
    x = Input("level", 0.0, 10.0, (MF("high", "trap", (6.0, 8.0, 10.0, 10.0)),
                                   MF("mid", "tri", (4.0, 6.0, 8.0)),
                                   MF("ok", "tri", (2.0, 4.0, 6.0)),
                                   MF("low", "trap", (0.0, 0.0, 2.0, 4.0))))
    cons = ((-1.0, 20.0), (0.0, 5.0), (0.5, 1.0), (2.0, 1.0))
    rules = tuple(Rule((j,), (c,), weight=WEIGHTS[j]) for j, c in enumerate(cons))
    return FuzzySystem(n=8, t=4, inputs=(x,), outputs=(Output("y", 0.0, 20.0),), rules=rules,
                       tnorm=tnorm, defuzz=defuzz)


def _k2(tnorm="prod", defuzz="wtaver"):
    """k = 2 grid inputs (3 x 2 MFs) and a third input without MFs that only appears in the
    consequents; two outputs (one linear, one constant per rule), distinct weights."""
    u = Input("u", -4.0, 4.0, (MF("n", "rt", (-2.0, 0.0)), MF("z", "tri", (-2.0, 0.0, 2.0)),
                               MF("p", "lt", (0.0, 2.0))))
    v = Input("v", 10.0, 20.0, (MF("cold", "rt", (12.0, 16.0)),
                                MF("hot", "lt", (12.0, 16.0))))
    w = Input("w", 0.0, 4.0)
    rules = []
    for i in range(3):
        for j in range(2):
            g = 2 * i + j
            rules.append(Rule((i, j, None),
                              ((0.25 * (i - 1), 0.125 * (j - 0.5), 0.5 * (g % 3), float(i - j)),
                               (0.0, 0.0, 0.0, 0.25 * g)),
                              weight=WEIGHTS[g]))
    return FuzzySystem(n=8, t=4, inputs=(u, v, w),
                       outputs=(Output("y", -4.0, 4.0), Output("q", 0.0, 2.0)),
                       rules=tuple(rules), tnorm=tnorm, defuzz=defuzz)


def _k3(tnorm="min", defuzz="wtsum"):
    """k = 3 grid inputs (3 x 2 x 3 MFs, 18 rules), two outputs, weights; input c's MFs end at
    1.5, so above it no rule fires (DEN = 0: MID)."""
    a = Input("a", -1.0, 1.0, (MF("lo", "rt", (-0.5, 0.0)), MF("mid", "tri", (-0.5, 0.0, 0.5)),
                               MF("hi", "lt", (0.0, 0.5))))
    b = Input("b", 0.0, 4.0, (MF("small", "rt", (1.0, 3.0)), MF("big", "lt", (1.0, 3.0))))
    c = Input("c", -2.0, 2.0, (MF("neg", "rt", (-1.0, 0.0)), MF("zero", "tri", (-1.0, 0.0, 1.0)),
                               MF("pos", "tri", (0.0, 1.0, 1.5))))
    rules = []
    for i in range(3):
        for j in range(2):
            for k in range(3):
                g = 6 * i + 3 * j + k
                rules.append(Rule((i, j, k),
                                  ((0.25 * (i - 1), 0.125 * j, -0.25 * (k - 1), 0.125 * (g % 5)),
                                   (0.0, 0.0, 0.125 * (g % 3), 0.25 * (g % 4) - 0.5)),
                                  weight=WEIGHTS[g % len(WEIGHTS)]))
    return FuzzySystem(n=8, t=4, inputs=(a, b, c),
                       outputs=(Output("y", -2.0, 2.0), Output("w", 0.0, 1.0)),
                       rules=tuple(rules), tnorm=tnorm, defuzz=defuzz)


SYSTEMS = {
    "k1_min": _k1,
    "k1_prod_wtsum": lambda: _k1("prod", "wtsum"),
    "k2_prod_two_outputs": _k2,
    "k2_min_wtsum": lambda: _k2("min", "wtsum"),
    "k3_min_wtsum": _k3,
    "k3_prod_wtaver": lambda: _k3("prod", "wtaver"),
}




def _check(plan, dut, raw, seed=1):
    """Stream ``raw`` with gaps in in_valid; every output equals the golden model's (the
    dense evaluator), every cycle, 0 on invalid slots."""
    count = raw.shape[0]
    valid = np.random.default_rng(seed + 7).random(count) < 0.75
    valid[:3] = True
    want = evaluate(plan, raw, divider=dut.divider)["vd"]
    ports = list(dut.output_ports)
    rows = stream(dut, {f"x{i}": raw[:, i] for i in range(plan.k)}, valid,
                  outputs=("out_valid", *ports))
    lat = dut.latency
    assert len(rows) == count + lat + 1
    for c, row in enumerate(rows):
        s = c - lat
        ok = 0 <= s < count and bool(valid[s])
        assert row["out_valid"] == int(ok), f"cycle {c}: out_valid {row['out_valid']}"
        expected = [int(v) for v in want[s]] if ok else [0] * len(ports)
        got = [row[p] for p in ports]
        assert got == expected, f"cycle {c} (sample {s}, inputs {raw[s] if ok else None}): " \
                                f"{got} != {expected}"
    return want


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("name", SYSTEMS)
def test_active_matches_golden(name, arch):
    plan = _plan(SYSTEMS[name]())
    assert active_violation(plan) is None
    dut = ActiveGeneralTSFIM(plan=plan, arch=arch)
    dense = GeneralTSFIM(plan=plan, arch=arch)
    assert dut.stages == dense.stages == general_presets(plan)[arch]
    assert dut.latency == dense.latency == len(dut.stages)
    assert dut.output_ports == dense.output_ports
    assert list(dut.signature.members) == list(dense.signature.members)
    assert dut.cells == 2 ** len(active_grid(plan).inputs)
    _check(plan, dut, corner_inputs(plan, 150, 3))


def test_k1_every_input_and_mid():
    """k = 1: every raw input, one per clock (with gaps), pipeline."""
    plan = _plan(_k1("prod", "wtsum"))
    raw = np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64).reshape(-1, 1)
    _check(plan, ActiveGeneralTSFIM(plan=plan, arch="pipeline"), raw)


@pytest.mark.parametrize("defuzz", ("wtaver", "wtsum"))
def test_no_rule_fired_gives_mid(defuzz):
    """k = 3 where input c is above its last MF: DEN = 0, every output its MID."""
    plan = _plan(_k3("prod", defuzz))
    raw = corner_inputs(plan, 400, 5)
    tr = evaluate(plan, raw, trace=True)
    zero = tr["den"][:, 0] == 0
    assert 5 <= zero.sum() < 300
    assert len({op.mid for op in plan.outputs}) == 2
    pick = np.concatenate([np.flatnonzero(zero)[:30], np.arange(40)])
    _check(plan, ActiveGeneralTSFIM(plan=plan, arch="pipeline"), raw[pick])


def test_every_cut():
    """All cuts at once (the deepest pipeline): still bit-exact."""
    plan = _plan(_k3("prod", "wtaver"))
    dut = ActiveGeneralTSFIM(plan=plan, stages=general_cuts(plan))
    assert dut.latency == len(general_cuts(plan)) > 8
    _check(plan, dut, corner_inputs(plan, 60, 9))


@pytest.mark.parametrize("name", SYSTEMS)
def test_pairs_hold_every_nonzero_degree(name):
    """At every raw input of every grid input, every non-zero MF (the model's degree) is MF j
    or j + 1 of the pair map; the map uses only pairs that exist."""
    plan = _plan(SYSTEMS[name]())
    grid = active_grid(plan)
    raw = np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64)
    for i, pairs in zip(grid.inputs, grid.pairs):
        j = pairs.pair(raw)
        assert j.min() >= 0 and j.max() <= max(pairs.count - 2, 0)
        for mf, mp in enumerate(plan.inputs[i].mfs):
            on = degree(mp, raw, plan=plan) > 0
            assert np.all(~on | (mf == j) | (mf == j + 1)), (name, i, mf)


def test_cost():
    """Multipliers, active against dense (the class docstrings' counts): weights and constant
    consequents are shift-add in both."""
    counts = {}
    for name, make in SYSTEMS.items():
        dut = ActiveGeneralTSFIM(plan=_plan(make()))
        counts[name] = (dut.multipliers, dut.dense_multipliers, dut.cells)
    # k = 1: 2 cells x 1 O·Z; dense: one O·Z per linear rule (3 of 4)
    assert counts["k1_min"] == counts["k1_prod_wtsum"] == (2, 3, 2)
    # k = 2 (3 x 2), prod: 4 cells x (1 chain + 1 O·Z on y; q is constant per rule);
    # dense: 6 chains, 6 O·Z on y
    assert counts["k2_prod_two_outputs"] == (8, 12, 4)
    assert counts["k2_min_wtsum"] == (4, 6, 4)
    # k = 3, min: 8 cells x 2 O·Z; dense: 18 x 2 O·Z less the constant Z (y: the rule (mid,
    # small, zero); w: the 6 rules with g % 3 = 0)
    assert counts["k3_min_wtsum"] == (16, 36 - 7, 8)
    # k = 3, prod: 8 x (2 chain + 2 O·Z); dense 18 x 2 chain + 29 O·Z
    assert counts["k3_prod_wtaver"] == (32, 36 + 29, 8)


def _random_grid(seed):
    """A random system that satisfies the precondition: k = 1 + seed % 4 inputs of 1..4
    MFs (a ramp/triangle partition on random grid points, sometimes declared right to left,
    sometimes with a gap where no MF is non-zero), the full grid, random weights and
    consequents (multiples of 1/8), random t-norm, defuzzification and output count."""
    rng = np.random.default_rng(seed)
    k = 1 + seed % 4
    n, t = (6, 4) if k == 4 else (8, 4)
    inputs = []
    for i in range(k):
        f = int(rng.integers(1, 5)) if k < 4 else int(rng.integers(1, 3)) + 1
        pts = np.sort(rng.choice(np.arange(-14, 15), size=max(f, 2), replace=False)) / 16
        if f == 1:
            # one MF: a rectangle (vertical edges)
            mfs = [MF("m0", "trap", (pts[0], pts[0], pts[1], pts[1]))]
        else:
            mfs = [MF("m0", "rt", (pts[0], pts[1]))]
            mfs += [MF(f"m{j}", "tri", (pts[j - 1], pts[j], pts[j + 1])) for j in range(1, f - 1)]
            last = (pts[f - 2], pts[f - 1])
            if rng.random() < 0.3 and f >= 3:
                # a gap: the last MF falls again before the range's end
                mfs.append(MF(f"m{f - 1}", "tri", (last[0], last[1], min(last[1] + 0.125,
                                                                          0.9375))))
            else:
                mfs.append(MF(f"m{f - 1}", "lt", last))
        if rng.random() < 0.5:
            mfs = mfs[::-1]
        inputs.append(Input(f"x{i}", -1.0, 1.0, tuple(mfs)))
    outs = int(rng.integers(1, 3))
    outputs = tuple(Output(f"y{o}", -2.0, 2.0) for o in range(outs))
    rules = []
    for key in itertools.product(*(range(len(inp.mfs)) for inp in inputs)):
        cons = tuple(tuple(float(v) for v in rng.integers(-4, 5, k + 1) / 8) for _ in range(outs))
        w = float(rng.integers(1, 9)) / 8 if rng.random() < 0.5 else 1.0
        rules.append(Rule(key, cons, weight=w))
    return FuzzySystem(n=n, t=t, inputs=tuple(inputs), outputs=outputs, rules=tuple(rules),
                       tnorm=("min", "prod")[int(rng.integers(2))],
                       defuzz=("wtaver", "wtsum")[int(rng.integers(2))])


@pytest.mark.parametrize("seed", (0, 1, 2, 3, 6, 7, 10))
def test_random_grids_match_golden(seed):
    plan = _plan(_random_grid(seed))
    assert active_violation(plan) is None
    dut = ActiveGeneralTSFIM(plan=plan, arch=ARCHS[seed % 2])
    assert dut.cells == 2 ** sum(1 for f in dut.grid.counts if f >= 2)
    _check(plan, dut, corner_inputs(plan, 100, seed), seed=seed)


# -- the precondition refuses -----------------------------------------------------------------

def _with(system, **kw):
    import dataclasses
    return dataclasses.replace(system, **kw)


def test_refuses_sparse_and_overlap():
    base = _k3()
    # sparse: a missing cell
    sparse = _with(base, rules=base.rules[:-1])
    msg = active_violation(_plan(sparse))
    assert "no rule for (a=hi, b=big, c=pos)" in msg and "--rules all" in msg
    # sparse: a don't care
    r0 = base.rules[0]
    dc = _with(base, rules=(Rule((0, 0, None), r0.consequents),) + base.rules[1:])
    assert "rules[0] has no MF of input 'c'" in active_violation(_plan(dc))
    # the example sparse spec
    msg = active_violation(_plan(load_system(ROOT / "specs" / "sparse_3in.toml")))
    assert msg.startswith("--rules active: rules[0]") and "don't care" in msg
    # OR, negation, a repeated cell, a rule that leaves an output alone
    orr = _with(base, rules=(Rule(r0.antecedents, r0.consequents, connective="or"),)
                + base.rules[1:])
    assert "rules[0] is an OR rule" in active_violation(_plan(orr))
    neg = _with(base, rules=(Rule(r0.antecedents, r0.consequents, negated=(0, 1, 0)),)
                + base.rules[1:])
    assert "rules[0] negates input 'b'" in active_violation(_plan(neg))
    rep = _with(base, rules=base.rules + (base.rules[4],))
    assert "rules[18] repeats the MFs of rules[4]" in active_violation(_plan(rep))
    idle = _with(base, rules=(Rule(r0.antecedents, (r0.consequents[0], None)),)
                 + base.rules[1:])
    assert "rules[0] does not drive output 'w'" in active_violation(_plan(idle))
    # overlap: three MFs of input a non-zero at once
    a = base.inputs[0]
    wide = Input("a", -1.0, 1.0, (MF("lo", "rt", (-0.5, 0.25)), a.mfs[1], a.mfs[2]))
    msg = active_violation(_plan(_with(base, inputs=(wide,) + base.inputs[1:])))
    assert msg.startswith("--rules active: input 'a' has more than two MFs non-zero") \
        and "lo, mid, hi" in msg and "--rules all" in msg
    with pytest.raises(ValueError, match="input 'a' has more than two MFs"):
        ActiveGeneralTSFIM(plan=_plan(_with(base, inputs=(wide,) + base.inputs[1:])))
    # two non-zero MFs that are not neighbours in the declared order
    swap = Input("a", -1.0, 1.0, (a.mfs[1], a.mfs[0], a.mfs[2]))
    msg = active_violation(_plan(_with(base, inputs=(swap,) + base.inputs[1:])))
    assert "input 'a' has two MFs that are not adjacent in their order" in msg
    assert "\n" not in msg


# -- the generator ------------------------------------------------------------------------------

def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def _run_tb(tmp_path, name):
    iverilog = shutil.which("iverilog")
    if not iverilog:
        return
    sim = tmp_path / "tb.vvp"
    subprocess.run([iverilog, "-g2012", "-o", str(sim), str(tmp_path / f"{name}.v"),
                    str(tmp_path / f"{name}_tb.v")], check=True, timeout=300)
    run = subprocess.run(["vvp", "-n", str(sim)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "PASS" in run.stdout, run.stdout + run.stderr


def test_generate_and_lint_active(tmp_path):
    spec = tmp_path / "k3.toml"
    spec.write_text(to_toml(_k3("prod", "wtaver")))
    out = tmp_path / "out"
    res = _cli("generate", "--design", "tsfimm", "--spec", str(spec), "--rules", "active",
               "--arch", "pipeline", "-o", str(out))
    assert res.returncode == 0, res.stderr
    (meta_path,) = out.glob("*.json")
    meta = json.loads(meta_path.read_text())
    name = meta["name"]
    assert name.startswith("tsfimm_p_n8_t4_s") and name.endswith("_active")
    gen = meta["general"]
    assert gen["rule_set"] == "active" and gen["active_cells"] == 8
    assert (gen["multipliers"], gen["dense_multipliers"]) == (32, 65)
    assert meta["latency"] == gen["latency"] == 7
    _run_tb(out, name)
    res = _cli("lint", "--design", "tsfimm", "--spec", str(spec), "--rules", "active",
               "--arch", "pipeline")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "verilator lint clean" in res.stdout


@pytest.mark.parametrize("make, reason", [
    (lambda: load_system(ROOT / "specs" / "sparse_3in.toml"), "rules[0] has no MF of input"),
    (lambda: _with(_k3(), rules=_k3().rules[:-1]), "no rule for (a=hi, b=big, c=pos)"),
    (lambda: _with(_k3(), inputs=(Input("a", -1.0, 1.0, (
        MF("lo", "rt", (-0.5, 0.25)), MF("mid", "tri", (-0.5, 0.0, 0.5)),
        MF("hi", "lt", (0.0, 0.5)))),) + _k3().inputs[1:]), "input 'a' has more than two"),
])
def test_generate_refuses(tmp_path, make, reason):
    spec = tmp_path / "s.toml"
    spec.write_text(to_toml(make()))
    res = _cli("generate", "--design", "tsfimm", "--spec", str(spec), "--rules", "active",
               "-o", str(tmp_path / "out"))
    assert res.returncode == 2
    # sparse_3in's temp MFs meet at 0 (a coverage warning at temp = 110): errors only here
    lines = [ln for ln in res.stderr.strip().splitlines() if ": warning: " not in ln]
    assert len(lines) == 1 and reason in lines[0] and "Traceback" not in res.stderr
    assert "--rules all" in lines[0]


def test_paper_v2_active(tmp_path):
    """specs/paper_v2.toml with --rules active: 4 cells, 4 multipliers against 49, bit-exact
    in amaranth.sim (oneshot) and through the generated self-checking testbench (pipeline)."""
    plan = _plan(load_system(ROOT / "specs" / "paper_v2.toml", n=8, t=4))
    dut = ActiveGeneralTSFIM(plan=plan)
    assert (dut.cells, dut.multipliers, dut.dense_multipliers) == (4, 4, 49)
    _check(plan, dut, corner_inputs(plan, 200, 17))
    res = _cli("generate", "--design", "tsfimm", "--spec", str(ROOT / "specs" / "paper_v2.toml"),
               "--rules", "active", "--arch", "pipeline", "-o", str(tmp_path))
    assert res.returncode == 0, res.stderr
    (meta_path,) = tmp_path.glob("*.json")
    meta = json.loads(meta_path.read_text())
    assert meta["general"]["active_cells"] == 4 and meta["general"]["multipliers"] == 4
    _run_tb(tmp_path, meta["name"])


@pytest.mark.parametrize("arch", ("oneshot", "pipeline"))
def test_active_binary32(arch):
    """--rules active with --divider binary32: the same quotient tail as the dense machine
    (the paper's FP2F -> FDiv -> F2FP per output); paper_v2 at N = 16 on pairs where the two
    dividers differ (the fixed one there the ideal quantiser of golden.general.reference, which the
    binary32 one misses by one LSB), and the 3-input prod system."""
    from golden.general.reference import ideal_quantiser
    from golden import paper_controller

    plan = _plan(load_system(ROOT / "specs" / "paper_v2.toml", n=16, t=10))
    pool = np.random.default_rng(5).integers(-(1 << 16), 1 << 16, size=(200000, 2))
    split = evaluate(plan, pool, divider="binary32")["vd"][:, 0] != \
        evaluate(plan, pool, divider="fixed")["vd"][:, 0]
    raw = np.concatenate([corner_inputs(plan, 60, 3), pool[np.flatnonzero(split)[:20]]])
    dut = ActiveGeneralTSFIM(plan=plan, arch=arch, divider="binary32")
    assert dut.stages == GeneralTSFIM(plan=plan, arch=arch, divider="binary32").stages
    _check(plan, dut, raw)
    ideal = ideal_quantiser(paper_controller(n=16, t=10), raw)[:, 0]
    b32 = evaluate(plan, raw, divider="binary32")["vd"][:, 0]
    assert np.abs(b32 - ideal).max() <= 1 and np.count_nonzero(b32[-20:] != ideal[-20:]) == 20
    assert np.array_equal(evaluate(plan, raw)["vd"][:, 0], ideal)
    plan3 = _plan(SYSTEMS["k3_prod_wtaver"]())
    _check(plan3, ActiveGeneralTSFIM(plan=plan3, arch=arch, divider="binary32"),
           corner_inputs(plan3, 120, 9))
