"""Command-line paths the README advertises: ``make sim INTERFACE=axis``, ``make bulk`` and
``make formal`` with only the variables that are set, ``tb.bulk --verilog`` with the latency
of its JSON sidecar, and one-line errors (exit 2) for bad values of ``tb.simulate``,
``tb.bulk``, ``tb.formal``, ``golden eval`` and ``hdl_gen generate``.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent

__all__ = []


@pytest.fixture
def env():
    """The environment without any design variable of the caller (make would pass them on)."""
    from hdl_gen.options import OPTIONS, make_variable

    drop = {make_variable(o) for o in OPTIONS} | {"SIM", "SIMFLAGS", "OUT", "TARGET", "WAVES",
                                                  "SAMPLES", "MAKEFLAGS"}
    clean = {k: v for k, v in os.environ.items() if k not in drop}
    return dict(clean, PYTHONPATH=str(ROOT))


def _make(target, env, *args):
    return subprocess.run(["make", "-s", "--no-print-directory", "-C", str(ROOT), target,
                           f"PYTHON={sys.executable}", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=900)


def _py(env, *args, cwd=ROOT):
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=900)


def _one_line_error(proc, *words):
    """Exit 2 and exactly one line on stderr (after the option echo of hdl_gen.options) that
    names every word."""
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    lines = [ln for ln in lines if not ln.startswith(sys.executable)]
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


# --- make sim on an AXI4-Stream top ----------------------------------------------------------

def test_make_sim_runs_the_axis_bench_on_an_axis_top(env):
    proc = _make("sim", env, "SIM=icarus", "ARCH=pipeline", "INTERFACE=axis",
                 "SIMFLAGS=--random 100 --short 100")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1, proc.stdout
    assert lines[0].startswith("tsfimm_p_n8_t4_axis (icarus): 6 cocotb tests passed, "), lines
    assert " 0 mismatches " in lines[0]
    checked = int(lines[0].split("passed, ")[1].split(" valid")[0].replace(",", ""))
    assert checked >= 5 * 100, lines[0]            # every stream reported its results


def test_axis_bench_golden_model_follows_the_divider():
    """The AXI4-Stream bench compares with the golden model of the generated divider (they
    differ at N = 16 on some inputs)."""
    from golden.general.convert import controller_plan
    from golden.general.model import evaluate_pair
    from golden import paper_controller
    from tb.axis.cocotb_axis import golden_outputs

    gp = controller_plan(paper_controller(n=16, t=10))
    rng = np.random.default_rng(1)
    x0, x1 = rng.integers(-2 ** 16, 2 ** 16, size=(2, 200_000))
    fixed = evaluate_pair(gp, x0, x1, divider="fixed")
    differ = fixed != evaluate_pair(gp, x0, x1, divider="binary32")
    assert differ.sum() > 10
    cols = {"x0": x0[differ], "x1": x1[differ]}
    got = golden_outputs("tsfimm", gp, cols, divider="fixed", ports=("vd",))["vd"]
    assert np.array_equal(got, fixed[differ])


# --- tb.simulate: sample counts and seed -----------------------------------------------------

@pytest.mark.parametrize("flags,words", [
    (("--short", "10"), ("--short", ">= 100", "10")),
    (("--random", "0"), ("--random", ">= 100")),
    (("--seed", "-1"), ("--seed", ">= 0", "-1")),
])
def test_simulate_bad_counts_are_one_line(env, flags, words):
    proc = _py(env, "-m", "tb.simulate", "--design", "tsfimm", "--n", "8", "--t", "4",
               "--sim", "icarus", *flags)
    _one_line_error(proc, *words)


def test_gappy_valid_has_valid_and_idle_cycles_at_any_length():
    from tb.stimuli import gappy_valid

    for count in (2, 3, 10, 40, 100):
        for seed in range(60):
            valid = gappy_valid(np.random.default_rng(seed), count)
            assert valid[0] == 1 and 0 < valid.sum() < count, (count, seed)
    with pytest.raises(ValueError, match="at least 2"):
        gappy_valid(np.random.default_rng(0), 1)


def _error_lines(proc):
    """stderr without the option echo of hdl_gen.options and make's own failure line."""
    return [ln for ln in proc.stderr.splitlines() if ln.strip()
            and not ln.startswith(sys.executable) and not ln.startswith("make")]


# --- make bulk: only the variables that are set -----------------------------------------------

def test_make_bulk_without_arch_passes_on_the_variables_that_are_set(env):
    proc = _make("bulk", env, "N=4", "T=4", "SAMPLES=300")
    assert proc.returncode == 0, proc.stderr
    echo = [ln for ln in proc.stderr.splitlines() if ln.startswith(sys.executable)]
    assert echo == [f"{sys.executable} -m tb.bulk --samples 300 --design tsfimm --n 4 --t 4"]
    assert "tsfimm_os_n4_t4: 300 samples in " in proc.stderr
    assert "0 mismatching cycles" in proc.stderr


@pytest.mark.parametrize("var,flag", [("SPEC", "--spec"), ("FIS", "--fis")])
def test_make_bulk_passes_spec_and_fis_on(env, tmp_path, var, flag):
    missing = tmp_path / "none.toml"
    proc = _make("bulk", env, f"{var}={missing}", "SAMPLES=10")
    assert proc.returncode == 2, proc.stderr
    echo = [ln for ln in proc.stderr.splitlines() if ln.startswith(sys.executable)]
    assert len(echo) == 1 and f"{flag} {missing}" in echo[0] and "--arch" not in echo[0]
    lines = _error_lines(proc)
    assert len(lines) == 1 and str(missing) in lines[0], proc.stderr


# --- tb.bulk --verilog: the latency of the JSON sidecar --------------------------------------

@pytest.fixture(scope="module")
def pipelined(tmp_path_factory):
    """A correct pipelined TS-FIMM (latency 4) with its JSON sidecar, as `generate` writes it."""
    out = tmp_path_factory.mktemp("pipelined")
    proc = subprocess.run([sys.executable, "-m", "hdl_gen", "generate", "--design", "tsfimm",
                           "--arch", "pipeline", "--n", "8", "--t", "4", "-o", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out / "tsfimm_p_n8_t4.v"


def _bulk(env, *args):
    return _py(env, "-m", "tb.bulk", "--n", "8", "--t", "4", "--samples", "2000", *args)


def test_bulk_reads_the_latency_of_the_sidecar(env, pipelined):
    proc = _bulk(env, "--verilog", str(pipelined), "--top", "tsfimm_p_n8_t4", "--json")
    assert proc.returncode == 0, proc.stderr
    assert "latency 4;" in proc.stderr
    import json

    record = json.loads(proc.stdout)
    assert record["samples"] == 2000 and record["mismatches"] == 0


def test_bulk_without_sidecar_asks_for_the_latency(env, pipelined, tmp_path):
    bare = tmp_path / "net.v"
    bare.write_text(pipelined.read_text())
    proc = _bulk(env, "--verilog", str(bare), "--top", "tsfimm_p_n8_t4")
    line = _one_line_error(proc, "--latency", "net.json")
    assert "--arch" in line
    proc = _bulk(env, "--verilog", str(bare), "--top", "tsfimm_p_n8_t4", "--latency", "4")
    assert proc.returncode == 0, proc.stderr
    assert "0 mismatching cycles" in proc.stderr
    # a wrong latency given by hand is checked, not trusted
    proc = _bulk(env, "--verilog", str(bare), "--top", "tsfimm_p_n8_t4", "--latency", "3")
    assert proc.returncode == 1 and "MISMATCH" in proc.stderr


def test_bulk_sidecar_must_agree_with_the_options(env, pipelined):
    proc = _py(env, "-m", "tb.bulk", "--n", "9", "--t", "4", "--verilog", str(pipelined),
               "--top", "tsfimm_p_n8_t4")
    _one_line_error(proc, "tsfimm_p_n8_t4.json", "n = 8", "n = 9")
    proc = _bulk(env, "--verilog", str(pipelined), "--top", "tsfimm_p_n8_t4", "--arch",
                 "oneshot")
    _one_line_error(proc, "latency 4", "options' design 1")


@pytest.mark.parametrize("flags,words", [
    (("--seed", "-1"), ("--seed", ">= 0", "-1")),
    (("--latency", "0", "--verilog", "x.v", "--top", "x"), ("--latency", ">= 1")),
    (("--arch", "oneshot", "--stages", "in,out"), ("--arch oneshot", "--stages")),
])
def test_bulk_bad_input_is_one_line(env, flags, words):
    _one_line_error(_bulk(env, *flags), *words)


# --- make formal / tb.formal ------------------------------------------------------------------

def test_make_formal_takes_n_and_design(env):
    proc = _make("formal", env, "N=abc")
    assert proc.returncode == 2
    lines = _error_lines(proc)
    assert len(lines) == 1 and "--n" in lines[0] and "'abc'" in lines[0], proc.stderr
    proc = _make("formal", env, "DESIGN=fuzzy")
    lines = _error_lines(proc)
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert all(w in lines[0] for w in ("--design", "tsfimm", "fuzzypi", "fuzzypi3"))


def test_make_formal_one_case(env):
    """DESIGN/ARCH/N/T select one case (its proof and the wrong-latency one); no report."""
    report = ROOT / "reports" / "formal.md"
    before = report.read_text() if report.exists() else None
    proc = _make("formal", env, "DESIGN=tsfimm", "ARCH=oneshot", "N=4", "T=4")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith("tsfimm_os_n4_t4: PASS in "), proc.stdout
    assert "; wrong latency FAIL in " in lines[0]
    assert (report.read_text() if report.exists() else None) == before


def test_formal_takes_the_generator_options(monkeypatch, tmp_path):
    """tb.formal's design options come from hdl_gen.options: --stages and --divider reach
    the proofs; the defaults are every design and variant at N = T = 4."""
    import tb.formal.run
    from tb.formal import __main__ as formal

    calls = []

    def fake_prove(**kw):
        calls.append(kw)
        gen = kw["generated"]
        return tb.formal.run.ProofResult(
            name=gen.name, design=kw["design"], arch=kw["arch"], n=kw["n"], t=kw["t"],
            latency=gen.meta["latency"], asserted_latency=kw.get("latency"), properties=(),
            status="FAIL" if kw.get("latency") else "PASS", seconds=0.0, workdir=tmp_path)

    monkeypatch.setattr(tb.formal.run, "prove", fake_prove)
    monkeypatch.setattr(tb.formal.run, "tools_available", lambda: None)
    assert formal.main(["--design", "tsfimm", "--stages", "in,out", "--divider", "fixed"]) == 0
    assert [(c["design"], c["arch"], c["n"], c["t"], c.get("stages"), c.get("divider"))
            for c in calls] == [("tsfimm", None, 4, 4, ("in", "out"), "fixed")] * 2
    assert calls[0]["generated"].meta["latency"] == 2 and calls[1]["latency"] == 3
    args = formal.parser().parse_args([])
    assert (args.design, args.arch, args.n, args.t) == (None, None, 4, 4)
    assert [d for d, _, _, _ in formal.configurations(args)] == [
        d for d in formal.DESIGNS for _ in range(2)]
    assert [(d, a) for d, a, _, _ in formal.configurations(
        formal.parser().parse_args(["--design", "tsfimm"]))] == [("tsfimm", "oneshot"),
                                                                 ("tsfimm", "pipeline")]


@pytest.mark.parametrize("argv,words", [
    (["--design", "tsfimm", "--arch", "oneshot", "--stages", "in,out"],
     ("--arch oneshot", "--stages")),
    (["--design", "tsfimm", "--stages", "in,bogus"], ("bogus",)),
    (["--interface", "axis"], ("unrecognized arguments", "--interface")),
    (["--design", "fuzzypi", "--spec", str(ROOT / "specs" / "two_outputs.toml")],
     ("--design fuzzypi", "one output")),
    (["--fis", str(ROOT / "tests" / "data" / "missing.fis")], ("missing.fis",)),
])
def test_formal_bad_input_is_one_line(env, argv, words):
    _one_line_error(_py(env, "-m", "tb.formal", *argv), *words)


def test_formal_takes_any_system(capsys):
    """A v2 spec with two outputs and an imported .fis are proved like the paper's controller:
    no option is excluded for them, the TS-FIM of a spec is always among the configurations
    (a Fuzzy-PI design the spec cannot make is left out with a note, unless named), and the
    wrapper asserts zero_when_idle on every output port of the top."""
    from tb.formal import __main__ as formal
    from tb.formal.properties import wrapper

    assert not {"spec", "fis", "fll", "stages", "divider", "rules", "fmax", "target"} \
        & set(formal.EXCLUDED_OPTIONS)
    spec = str(ROOT / "specs" / "two_outputs.toml")
    configs = formal.configurations(formal.parser().parse_args(["--spec", spec]))
    assert [(d, a) for d, a, _, _ in configs] == [("tsfimm", "oneshot"), ("tsfimm", "pipeline")]
    out = capsys.readouterr().out
    assert "--design fuzzypi --arch oneshot: left out" in out and "fuzzypi3" in out
    gen = configs[0][3]
    assert (gen.meta["parameters"]["n"], gen.meta["parameters"]["t"]) == (4, 4)
    text = wrapper(gen.meta)
    for port in ("vd_torque", "vd_brake"):
        assert f"zero_when_idle_{port}: assert({port} == 0);" in text
    assert ".x0(x0), .x1(x1)" in text
    fis = str(ROOT / "tests" / "data" / "imp_pw2.fis")
    configs = formal.configurations(formal.parser().parse_args(
        ["--fis", fis, "--design", "tsfimm", "--arch", "pipeline"]))
    (design, arch, _, gen), = configs
    assert (design, arch, gen.meta["parameters"]["n"]) == ("tsfimm", "pipeline", 4)
    ports = [p["name"] for p in gen.meta["ports"]]
    assert all(f".{p}({p})" in wrapper(gen.meta) for p in ports)


def test_formal_works_outside_the_package(monkeypatch, tmp_path):
    """The proofs run under the simulators' build root ($TB_SIM_BUILD here), never in a folder
    of the installed package."""
    import tb.formal.run as run
    import tb.launch

    monkeypatch.setenv("TB_SIM_BUILD", str(tmp_path / "sims"))
    assert run.formal_build_root() == (tmp_path / "sims" / "formal").resolve()
    monkeypatch.delenv("TB_SIM_BUILD")
    assert run.formal_build_root() == tb.launch.sim_build_root() / "formal"
    assert run.formal_build_root() != tb.launch.REPO_ROOT / "build" / "formal"


def test_mutation_check_options_come_from_the_table():
    from hdl_gen.options import option_names
    from tb import mutation_check

    p = mutation_check.parser()
    args = p.parse_args([])
    assert (args.n, args.t, args.arch, args.divider, args.rules, args.fmax, args.target,
            args.spec, args.fis, args.fll, args.sims) == (None,) * 10 + ("icarus,verilator",)
    dests = {a.dest for a in p._actions}
    table = set(option_names())
    assert dests & table == table - set(mutation_check.EXCLUDED_OPTIONS)
    assert {"spec", "fis", "fll", "stages"} <= dests
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["--arch", "deep"])
    assert exc.value.code == 2


@pytest.mark.parametrize("argv,words", [
    (["--n", "99"], ("n", "99", "20")),
    (["--sims", "modelsim"], ("--sims", "modelsim", "icarus")),
    (["--samples", "0"], ("--samples", "at least 1")),
    (["--spec", "specs/nothing_here.toml"], ("nothing_here.toml",)),
    (["--spec", "specs/sparse_3in.toml", "--rules", "active"],
     ("--rules active",)),
    (["--arch", "oneshot", "--stages", "in,out"], ("--arch oneshot", "--stages")),
])
def test_mutation_check_bad_input_is_one_line(env, argv, words):
    _one_line_error(_py(env, "-m", "tb.mutation_check", *argv), *words)


# the mutants each configuration gets, and every one finds its site in the Verilog
_MUTANT_CASES = [
    ({}, 8, 4, ["vd_plus_one_lsb", "vd_not_cleared", "out_valid_not_reset",
                "ramp_breakpoint_plus_one", "f2fp_tiny_threshold"]),
    ({"arch": "pipeline"}, 8, 4, None),
    ({"divider": "fixed", "arch": "pipeline", "fmax": 100, "target": "ecp5"}, 8, 4,
     ["vd_plus_one_lsb", "vd_not_cleared", "out_valid_not_reset", "ramp_breakpoint_plus_one",
      "fixed_tie_rounding", "fixed_last_step_strict"]),
    ({"rules": "active", "arch": "pipeline"}, 8, 4,
     ["vd_plus_one_lsb", "vd_not_cleared", "out_valid_not_reset", "ramp_breakpoint_plus_one",
      "f2fp_tiny_threshold", "pair_bound_high"]),
    ({"rules": "active", "divider": "fixed"}, 8, 4, None),
    ({"spec": str(ROOT / "specs" / "two_outputs.toml")}, None, None,
     ["vd_torque_plus_one_lsb", "vd_brake_plus_one_lsb", "vd_brake_not_cleared",
      "out_valid_not_reset", "ramp_breakpoint_plus_one", "fixed_tie_rounding",
      "fixed_last_step_strict"]),
    ({"spec": str(ROOT / "tb" / "data" / "smooth_2in.toml"), "arch": "pipeline"},
     None, None, ["vd_plus_one_lsb", "vd_not_cleared", "out_valid_not_reset",
                  "table_sample_up", "fixed_tie_rounding", "fixed_last_step_strict"]),
    ({"spec": str(ROOT / "specs" / "prod_3in_2out.toml"), "arch": "pipeline", "fmax": 150,
      "target": "xc6v"}, None, None, None),
]


@pytest.mark.parametrize("kwargs,n,t,labels", _MUTANT_CASES)
def test_mutation_sites_found(kwargs, n, t, labels):
    """Every mutant a design gets edits exactly its site (one changed line, two for a gate
    of the top) of the general machine's Verilog; the set follows the design's parts."""
    from tb.mutation_check import prepare

    design, system, mutants, units = prepare(kwargs, n=n, t=t)
    if labels is not None:
        assert list(mutants) == labels
    for label, m in mutants.items():
        old, new = design.verilog.splitlines(), m.verilog.splitlines()
        assert len(old) == len(new) or label == "out_valid_not_reset", label
        changed = sum(a != b for a, b in zip(old, new))
        assert changed == 1 or label == "out_valid_not_reset", (label, changed)
    assert bool(units) == ("spec" not in kwargs and kwargs.get("divider") != "fixed"
                           and kwargs.get("rules") != "active")


def test_a_mutant_without_its_site_is_an_error(monkeypatch, capsys):
    """A mutant whose edit finds nothing in the Verilog stops the check before any simulation
    (exit 1, one line naming it), never a silent pass."""
    import tb.launch
    from tb import mutation_check

    real = tb.launch.generate

    def without_tie_bias(*args, **kw):
        d = real(*args, **kw)
        return tb.launch.Design(name=d.name, verilog=d.verilog.replace("~ q_a2;", "q_a2;"),
                                meta=d.meta)

    monkeypatch.setattr(tb.launch, "generate", without_tie_bias)
    monkeypatch.setattr(mutation_check, "run_all", lambda **kw: pytest.fail("simulated"))
    assert mutation_check.main(["--divider", "fixed"]) == 1
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "fixed_tie_rounding" in err[0] and "~ q_a2" in err[0], err
    with pytest.raises(mutation_check.MutationSiteNotFound):
        mutation_check.mutate(without_tie_bias("tsfimm", n=8, t=4, divider="fixed"),
                              "fixed_tie_rounding")


def test_mutation_report_keeps_other_sections():
    from tb.mutation_check import merge_report, report_markdown

    row = {"design": "d", "mutant": "none", "sim": "icarus", "tests": 8, "failed": [],
           "mismatches": 0, "checked": 10}
    a = report_markdown([row], "python -m tb.mutation_check")
    b = report_markdown([dict(row, design="e")], "python -m tb.mutation_check --spec x")
    text = merge_report(merge_report(None, a), b)
    assert text.count("## `") == 2 and "| d |" in text and "| e |" in text
    again = merge_report(text, a.replace("| d |", "| f |"))
    assert again.count("## `") == 2 and "| d |" not in again and "| f |" in again
    assert again.index("| f |") < again.index("| e |")


@pytest.mark.parametrize("argv,words", [
    (["--specs", "0"], ("--specs", "at least 1")),
    (["--seed", "-3"], ("--seed", "at least 0")),
    (["--samples", "10"], ("--samples", "at least")),
    (["--jobs", "x"], ("--jobs", "'x'")),
    (["--sim", "modelsim"], ("--sim", "modelsim")),
])
def test_fuzz_bad_input_is_one_line(env, argv, words):
    _one_line_error(_py(env, "-m", "tb.fuzz", *argv), *words)


# --- generate: --design defaults to tsfimm; --arch oneshot with --stages ----------------------

def test_generate_fis_without_design_builds_a_tsfimm(env, tmp_path):
    proc = _py(env, "-m", "hdl_gen", "generate", "--fis", str(ROOT / "tests" / "data" /
                                                               "imp_pw2.fis"), "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    names = [Path(p).name for p in proc.stdout.split()]
    assert names and all(n.startswith("tsfimm_") for n in names), names


@pytest.mark.parametrize("cmd", [("hdl_gen", "generate", "-o", "build/never"),
                                 ("hdl_gen", "lint"), ("tb.simulate",)])
def test_oneshot_with_stages_is_refused(env, cmd):
    proc = _py(env, "-m", *cmd, "--design", "tsfimm", "--n", "8", "--t", "4", "--arch",
               "oneshot", "--stages", "in,out")
    _one_line_error(proc, "--arch oneshot", "--stages")


# --- golden eval: no numpy warning on huge inputs --------------------------------------------

def test_golden_eval_of_huge_values_warns_in_one_line(env, tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("x0,x1\n1e308,0\n-1e308,1e308\n")
    proc = _py(env, "-m", "golden", "eval", "--n", "8", "--t", "4", "--in", str(src), "--out",
               "-")
    assert proc.returncode == 0, proc.stderr
    assert "RuntimeWarning" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "clamped" in lines[0], proc.stderr
    rows = proc.stdout.splitlines()[1:]
    assert [r.split(",")[:2] for r in rows] == [["255", "0"], ["-256", "255"]]
