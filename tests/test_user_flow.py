"""A user's own controller through make and the command lines: ``SPEC=`` everywhere,
N and T from the spec, ``make sim`` on exactly the generated module, required Fuzzy-PI keys,
one-line errors, warnings and progress lines.

The specs here are written by the tests (not the repository's), on the 2^-6 grid with N = 10,
so that a make target that ignored the spec's n/t (the old defaults were N = 8, T = 4) fails.
"""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from golden.spec import load_spec
from hdl_gen.generate import build

ROOT = Path(__file__).resolve().parent.parent

TSFIMM_SPEC = textwrap.dedent("""\
    n = 10
    t = 6
    [[input0]]
    name = "NEG"
    kind = "rt"
    points = [-0.390625, 0.203125]
    [[input0]]
    name = "POS"
    kind = "lt"
    points = [-0.390625, 0.203125]
    [[input1]]
    name = "LO"
    kind = "rt"
    points = [-0.5, 0.015625]
    [[input1]]
    name = "MID"
    kind = "tri"
    points = [-0.5, 0.015625, 0.5]
    [[input1]]
    name = "HI"
    kind = "lt"
    points = [0.015625, 0.5]
    [rules]
    A = [[0.11, -0.2, 0.3], [0.05, 0.1, -0.13]]
    B = [[0.07, 0.2, -0.3], [0.25, -0.1, 0.09]]
    C = [[-0.4, 0.1, 0.2], [0.3, -0.05, 0.45]]
""")
PI_KEYS = "kp = 900.0\nki = 0.3\nymax = 100.0\nvmin = -0.5\nvmax = 0.5\n"


@pytest.fixture
def env():
    # no design variables from the caller (e.g. when the suite itself runs under make)
    from hdl_gen.options import OPTIONS, make_variable

    drop = {make_variable(o) for o in OPTIONS} | {"SIM", "SIMFLAGS", "OUT", "TARGET", "WAVES"}
    clean = {k: v for k, v in os.environ.items() if k not in drop and k != "MAKEFLAGS"}
    return dict(clean, PYTHONPATH=str(ROOT))


def _make(target, env, *args, cwd=ROOT):
    return subprocess.run(["make", "-s", "--no-print-directory", "-C", str(ROOT), target,
                           f"PYTHON={sys.executable}", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=900)


def _write(tmp_path, text, name="my.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_make_generate_and_lint_take_spec_and_name(tmp_path, env):
    spec = _write(tmp_path, TSFIMM_SPEC)
    out = tmp_path / "v"
    proc = _make("generate", env, f"SPEC={spec}", "NAME=my_ctl", f"OUT={out}")
    assert proc.returncode == 0, proc.stderr
    ref = build("tsfimm", spec=str(spec), name="my_ctl")
    assert (out / "my_ctl.v").read_text() == ref.verilog
    meta = json.loads((out / "my_ctl.json").read_text())
    assert (meta["parameters"]["n"], meta["parameters"]["t"]) == (10, 6)   # the spec's
    proc = _make("generate", env, f"SPEC={spec}", "N=12", f"OUT={out}", "ARCH=pipeline")
    assert proc.returncode == 0, proc.stderr
    assert (out / f"{build('tsfimm', 'pipeline', spec=str(spec), n=12).name}.v").exists()
    proc = _make("lint", env, f"SPEC={spec}", "NAME=my_ctl")
    assert proc.returncode == 0, proc.stderr
    assert "my_ctl: verilator lint clean" in proc.stdout
    # without SPEC: the paper's controller at the documented N = 8, T = 4
    proc = _make("generate", env, f"OUT={out}")
    assert proc.returncode == 0 and (out / "tsfimm_os_n8_t4.v").exists(), proc.stderr


def test_make_passes_every_generator_option(env):
    from hdl_gen.options import OPTIONS, argv_from_environment, make_variable

    environ = {make_variable(o): "v" for o in OPTIONS}
    argv = argv_from_environment(environ)
    assert argv == [x for o in OPTIONS for x in (o.flags[0], "v")]
    assert argv_from_environment({"N": "", "T": " "}) == []
    proc = _make("generate", env, "DESIGN=tsfimm", "N=3", "OUT=build/never")
    assert proc.returncode != 0 and "n must be in [4, 20], not 3" in proc.stderr


def test_simulate_checks_exactly_the_generated_module(tmp_path, monkeypatch, capsys):
    import tb.launch
    from hdl_gen.cli import build_from_args, parser
    from tb import simulate

    spec = _write(tmp_path, TSFIMM_SPEC)
    seen = {}

    def fake_build(design, *, sim, build_dir, waves, quiet):
        seen.update(design=design, sim=sim)
        return {"build_dir": Path(build_dir), "built": True, "build_seconds": 0.0}

    def fake_run(handle, *, test_module, env, quiet, check):
        seen.update(module=test_module, env=env)
        return tb.launch.RunResult(build_dir=handle["build_dir"],
                                   tests={f"t{j}": None for j in range(8)},
                                   summaries=[{"checked_valid": 5, "cycles": 9,
                                               "mismatches": 0}], seconds=0.1)

    monkeypatch.setattr(tb.launch, "build", fake_build)
    monkeypatch.setattr(tb.launch, "run", fake_run)
    argv = ["--design", "tsfimm", "--spec", str(spec), "--arch", "pipeline", "--name", "ctl"]
    assert simulate.main(argv + ["--sim", "icarus"]) == 0
    want = build_from_args(parser().parse_args(["generate", *argv, "-o", "x"]))
    assert seen["design"].verilog == want.verilog and seen["design"].name == "ctl"
    assert seen["module"] == "tb.cocotb_tsfimm"
    assert (seen["env"]["TB_N"], seen["env"]["TB_T"]) == (10, 6)       # from the spec
    assert seen["env"]["TB_SPEC"] == str(spec.resolve())
    out = capsys.readouterr()
    assert out.out.strip() == ("ctl (icarus): 8 cocotb tests passed, 5 valid outputs checked "
                               "against the golden model over 9 cycles, 0 mismatches (build "
                               "0.0 s, run 0.1 s)")


@pytest.mark.slow
def test_make_sim_custom_fuzzypi_on_icarus(tmp_path, env):
    # the Fuzzy-PI of a user's spec, simulated with make (small streams keep it short; about a
    # minute, so outside CI: test_simulate_checks_exactly_the_generated_module covers the wiring)
    spec = _write(tmp_path, PI_KEYS + TSFIMM_SPEC.replace("n = 10", "n = 6"))
    proc = _make("sim", env, "DESIGN=fuzzypi", f"SPEC={spec}", "SIM=icarus",
                 "SIMFLAGS=--random 200 --short 400")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    line = proc.stdout.strip().splitlines()[-1]
    name = build("fuzzypi", spec=str(spec)).name
    assert line.startswith(f"{name} (icarus): 7 cocotb tests passed, ") and \
        "0 mismatches" in line, line
    assert "Traceback" not in proc.stderr


def test_simulate_bad_input_is_one_line(tmp_path):
    run = lambda *a: subprocess.run([sys.executable, "-m", "tb.simulate", *a], cwd=ROOT,
                                    capture_output=True, text=True, timeout=300,
                                    env=dict(os.environ, PYTHONPATH=str(ROOT)))
    for args, message in [(("--design", "tsfimm", "--n", "8"), "--t is required"),
                          (("--design", "fdiv"), "invalid choice: 'fdiv'"),
                          (("--design", "tsfimm", "--spec", str(tmp_path / "no.toml")),
                           "does not exist")]:
        proc = run(*args)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert message in proc.stderr


# -- item 3: the Fuzzy-PI keys ------------------------------------------------------------------

def test_fuzzypi_needs_its_keys_tsfimm_does_not(tmp_path):
    spec = _write(tmp_path, TSFIMM_SPEC)
    build("tsfimm", spec=str(spec))                       # a TS-FIMM needs none of them
    with pytest.raises(ValueError, match=r"needs kp, ki, ymax, vmin, vmax; missing: kp, ki, "
                                         r"ymax, vmin, vmax\. .*pi_defaults = \"paper\""):
        build("fuzzypi", spec=str(spec))
    partial = _write(tmp_path, "kp = 900.0\nki = 0.3\nvmax = 0.5\n" + TSFIMM_SPEC, "p.toml")
    with pytest.raises(ValueError, match=r"missing: ymax, vmin\."):
        build("fuzzypi", spec=str(partial))
    with pytest.raises(ValueError, match=r"fuzzypi3 with one spec .* needs kp, ki, ymax; "
                                         r"missing: ymax\."):
        build("fuzzypi3", spec=str(partial))
    paper = _write(tmp_path, 'pi_defaults = "paper"\nkp = 900.0\n' + TSFIMM_SPEC, "d.toml")
    loaded = load_spec(paper)
    assert (loaded.kp, loaded.ki, loaded.vmin, loaded.vmax) == (900.0, 0.1, -0.2, 0.2)
    build("fuzzypi", spec=str(paper))
    full = _write(tmp_path, PI_KEYS + TSFIMM_SPEC, "f.toml")
    assert build("fuzzypi", spec=str(full)).meta["plan"]["vmax_q"] > 0
    with pytest.raises(ValueError, match=r"pi_defaults must be \"paper\""):
        load_spec(_write(tmp_path, 'pi_defaults = "yes"\n' + TSFIMM_SPEC, "y.toml"))


def test_generate_cli_fuzzypi_without_keys_is_one_line(tmp_path):
    spec = _write(tmp_path, TSFIMM_SPEC)
    proc = subprocess.run([sys.executable, "-m", "hdl_gen", "generate", "--design", "fuzzypi",
                           "--spec", str(spec), "-o", str(tmp_path / "o")], cwd=ROOT,
                          capture_output=True, text=True, env=dict(os.environ,
                                                                   PYTHONPATH=str(ROOT)))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "missing: kp, ki, ymax, vmin, vmax" in proc.stderr


# -- item 5: one-line errors ------------------------------------------------------------------

def _hdl_gen(*args):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))


@pytest.mark.parametrize("where,message", [
    ("file", "is a file; give a directory"),
    ("below", "is below the file"),
    ("proc", "cannot write"),
])
def test_generate_out_errors_are_one_line(tmp_path, where, message):
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = {"file": afile, "below": afile / "sub", "proc": Path("/proc/no_such_dir")}[where]
    proc = _hdl_gen("generate", "--design", "tsfimm", "--n", "4", "--t", "2", "-o", str(out))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and message in proc.stderr, proc.stderr


def _synth(*args):
    return subprocess.run([sys.executable, "-m", "synth", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))


def test_synth_errors_are_one_line(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for args, message in [
        (("--verilog", str(tmp_path / "missing.v"), "--top", "x"), "no such file"),
        (("--verilog", str(tmp_path), "--top", "x"), "is a directory"),
        (("--design", "tsfimm", "--n", "4", "--t", "2", "--workdir", str(afile)),
         "is a file, not a directory"),
        (("--design", "tsfimm", "--n", "4", "--t", "2", "--workdir", str(afile / "w")),
         "cannot create it"),
    ]:
        proc = _synth("--target", "xc6v", *args)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert proc.stderr.strip().splitlines()[-1].endswith(message) or \
            message in proc.stderr.strip().splitlines()[-1], proc.stderr


def test_synth_spec_takes_n_and_t_from_the_spec(tmp_path):
    from synth.cli import _source, build_parser

    spec = _write(tmp_path, TSFIMM_SPEC)
    src = _source(build_parser().parse_args(["--target", "xc6v", "--design", "tsfimm",
                                             "--spec", str(spec), "--name", "ctl"]))
    assert src.top == "ctl" and (src.config["N"], src.config["T"]) == (10, 6)
    assert src.verilog == build("tsfimm", spec=str(spec), name="ctl").verilog


# -- item 6: saturation warnings --------------------------------------------------------------

def test_generator_warns_when_consequents_can_leave_the_output_range(tmp_path):
    hot = TSFIMM_SPEC.replace("C = [[-0.4, 0.1, 0.2], [0.3, -0.05, 0.45]]",
                              "C = [[-0.4, 0.1, 0.2], [0.3, -0.05, 0.95]]")
    spec = _write(tmp_path, hot)
    proc = _hdl_gen("generate", "--design", "tsfimm", "--spec", str(spec),
                    "-o", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    # the saturation warning first; the plan may add that the coefficients were rounded
    assert 1 <= len(lines) <= 2 and all(x.startswith("python -m hdl_gen: warning: ") for x in lines)
    assert all("rounded half up" in x for x in lines[1:])
    assert "1 of 6 rule consequents can leave vd's range [-1, 0.9990234375]" in lines[0]
    assert "rule [1][2] (POS, HI) spans" in lines[0]
    cool = _hdl_gen("generate", "--design", "tsfimm", "--spec", str(_write(tmp_path,
                    TSFIMM_SPEC, "c.toml")), "-o", str(tmp_path / "o"))
    # no saturation warning (at most the plan's note that coefficients were rounded)
    assert cool.returncode == 0 and "leave vd's range" not in cool.stderr
    assert all("rounded half up" in x for x in cool.stderr.strip().splitlines())


# -- item 8: spec messages ---------------------------------------------------------------------

@pytest.mark.parametrize("edit,message", [
    (lambda s: s.replace("A = [[0.11,", 'A = [["0.11",'),
     "rules.A[0][0] must be a number, not the string '0.11' (write it without quotes)"),
    (lambda s: s.replace("B = [[0.07, 0.2, -0.3], [0.25, -0.1, 0.09]]",
                         "B = [[0.07, 0.2, -0.3], [0.25, -0.1]]"),
     "rules.B row 1 has 2 entries, not 3"),
    (lambda s: s.replace("\nB = ", "\nb = "), "unknown 'b' (keys are upper case: 'B'); missing B"),
    (lambda s: s.replace("points = [-0.5, 0.015625]\n", 'points = "-0.5"\n', 1),
     "input1[0] (LO): points must be an array of numbers such as [-0.5, 0.0], not '-0.5'"),
    (lambda s: s.replace("points = [-0.5, 0.015625]\n", 'points = ["-0.5", 0.015625]\n', 1),
     "input1[0] (LO): points must be numbers, not the string '-0.5'"),
    (lambda s: s.replace("n = 10", 'n = "10"'), "n must be an integer, not the string '10'"),
    (lambda s: "kp = \"900\"\n" + s, "kp must be a number, not the string '900'"),
])
def test_spec_messages_name_the_key_row_and_entry(tmp_path, edit, message):
    spec = _write(tmp_path, edit(TSFIMM_SPEC))
    proc = _hdl_gen("generate", "--design", "tsfimm", "--spec", str(spec),
                    "-o", str(tmp_path / "o"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert message in proc.stderr, proc.stderr
    assert "mfs" not in proc.stderr and "MembershipFunction" not in proc.stderr


def test_gap_warning_is_one_labelled_line(tmp_path):
    gap = TSFIMM_SPEC.replace('name = "NEG"\nkind = "rt"\npoints = [-0.390625, 0.203125]',
                              'name = "NEG"\nkind = "rt"\npoints = [-0.390625, -0.203125]')
    gap = gap.replace('name = "POS"\nkind = "lt"\npoints = [-0.390625, 0.203125]',
                      'name = "POS"\nkind = "lt"\npoints = [0.0, 0.203125]')
    proc = _hdl_gen("generate", "--design", "tsfimm", "--spec", str(_write(tmp_path, gap)),
                    "-o", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if "gaps" in ln]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("python -m hdl_gen: warning: ")
    assert "(input0 on (-0.203125, 0); input0 on x = -0.203125; input0 on x = 0)" in lines[0]
    assert "warnings.warn" not in proc.stderr and "SpecWarning" not in proc.stderr


# -- item 9: feedback ---------------------------------------------------------------------------

def test_hdl_gen_without_a_command_lists_them():
    proc = _hdl_gen()
    assert proc.returncode == 2
    for command in ("generate", "verilog-all", "lint"):
        assert f"  {command}" in proc.stderr


def test_synth_progress_shows_phases(tmp_path, monkeypatch):
    from synth import tools

    fake = tmp_path / "fake-nextpnr"
    fake.write_text(f"#!{sys.executable}\nimport sys, time\n"
                    "print('Info: Running main analytical placer.', flush=True)\n"
                    "time.sleep(2.5)\nprint('Info: Routing globals...', flush=True)\n"
                    "time.sleep(2.5)\n")
    fake.chmod(0o755)
    lines = []
    tools.set_progress(lines.append)
    monkeypatch.chdir(tmp_path.parent)          # a log path relative to the caller's directory
    try:
        tools.run_tool([str(fake)], cwd=tmp_path, log_path=f"{tmp_path.name}/log",
                       timeout_s=60)
    finally:
        tools.set_progress(None)
    assert lines[0].startswith("fake-nextpnr started (log: ")
    assert "fake-nextpnr: placing" in lines and "fake-nextpnr: routing" in lines
    assert lines.index("fake-nextpnr: placing") < lines.index("fake-nextpnr: routing")
    assert lines[-1].startswith("fake-nextpnr finished in ")
