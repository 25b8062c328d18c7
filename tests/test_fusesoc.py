"""FuseSoC cores written by ``python -m hdl_gen generate``: run with fusesoc + edalize (PyPI).

``fusesoc --cores-root DIR run --target lint`` (Verilator) and ``--target sim`` (Icarus, the
generated self-checking testbench with golden vectors) must pass on freshly generated cores, a
core with one wrong golden vector must fail its sim target, and the synth target must set up.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from hdl_gen import fusesoc
from hdl_gen.generate import build

__all__ = []

ROOT = Path(__file__).resolve().parent.parent

needs_tools = pytest.mark.skipif(shutil.which("fusesoc") is None or shutil.which("iverilog") is None,
                                 reason="needs fusesoc (pip install fusesoc edalize) and iverilog")


def _env():
    from hdl_gen.lint import verilator_bin_dir

    env = dict(os.environ)
    bin_dir = verilator_bin_dir()
    if bin_dir is not None:
        env["PATH"] = os.pathsep.join([str(bin_dir), env.get("PATH", "")])
    env["PYTHONPATH"] = str(ROOT)
    return env


def _generate(out, *args):
    proc = subprocess.run([sys.executable, "-m", "hdl_gen", "generate", *args, "-o", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300, env=_env())
    assert proc.returncode == 0, proc.stderr
    return [Path(p) for p in proc.stdout.split()]


def _fusesoc(cores, work, target, vlnv, *extra):
    return subprocess.run(["fusesoc", "--cores-root", str(cores), "run", "--build-root",
                           str(work / target), *extra, "--target", target, vlnv],
                          cwd=work, capture_output=True, text=True, timeout=600, env=_env())


def test_core_file_is_capi2_with_the_three_targets():
    gen = build("tsfimm", "pipeline", n=8, t=4)
    text = fusesoc.core_file(gen.meta)
    assert text.startswith("CAPI=2:\n")
    core = yaml.safe_load(text)
    assert core["name"] == "tsfuzzy:ip:tsfimm_p_n8_t4:" + gen.meta["version"]
    assert re.fullmatch(r"[\w.-]+:[\w.-]+:[\w.-]+:\d+\.\d+\.\d+", core["name"])
    assert core["filesets"]["rtl"]["files"] == ["tsfimm_p_n8_t4.v"]
    t = core["targets"]
    assert t["lint"]["default_tool"] == "verilator" and t["lint"]["toplevel"] == gen.name
    assert t["lint"]["tools"]["verilator"]["mode"] == "lint-only"
    assert "-Wall" in t["lint"]["tools"]["verilator"]["verilator_options"]
    assert t["sim"]["default_tool"] == "icarus" and t["sim"]["toplevel"] == gen.name + "_tb"
    assert t["sim"]["filesets"] == ["rtl", "tb"]
    assert t["synth"]["default_tool"] == "yosys" and t["synth"]["filesets"] == ["rtl"]


def test_testbench_vectors_come_from_the_golden_model_and_are_deterministic():
    from golden.general.reference import ideal_quantiser
    from golden import paper_controller

    gen = build("tsfimm", "oneshot", n=8, t=4)
    ins, outs = fusesoc.golden_vectors(gen.meta)
    # independent of the model: the float64 TS-FIM rounded once (golden.general.reference), which the
    # paper's controller at N = 8 meets within one LSB (binary32 near ties), nearly always
    ideal = ideal_quantiser(paper_controller(n=8, t=4),
                            np.column_stack([ins["x0"], ins["x1"]]))[:, 0]
    diff = np.abs(np.array(outs["vd"]) - ideal)
    assert diff.max() <= 1 and np.mean(diff == 0) >= 0.99
    assert len(set(outs["vd"])) > 10
    tb = fusesoc.testbench(gen.meta)
    assert tb == fusesoc.testbench(gen.meta) and "$fatal" in tb and "/" + "work" not in tb
    # every golden result is in the text, in order
    found = re.findall(r"v_vd\[(\d+)\] = 9'h([0-9a-f]+);", tb)
    assert [int(i) for i, _ in found] == list(range(fusesoc.VECTORS))
    assert [int(h, 16) for _, h in found] == [v & 0x1FF for v in outs["vd"]]


def test_units_get_no_core(tmp_path):
    gen = build("fdiv")
    assert fusesoc.write_core(gen, tmp_path) == ()


@needs_tools
@pytest.mark.parametrize("args", [
    pytest.param(("--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t", "4"),
                 marks=pytest.mark.slow, id="tsfimm-flat"),
    pytest.param(("--design", "fuzzypi", "--arch", "pipeline", "--n", "8", "--t", "10",
                  "--interface", "axis"), id="fuzzypi-axis"),
])
def test_fusesoc_lint_and_sim_pass(tmp_path, args):
    cores = tmp_path / "cores"
    paths = _generate(cores, *args)
    core = next(p for p in paths if p.suffix == ".core")
    name = core.stem
    vlnv = yaml.safe_load(core.read_text())["name"]
    work = tmp_path / "work"
    work.mkdir()
    lint = _fusesoc(cores, work, "lint", vlnv)
    assert lint.returncode == 0, lint.stdout + lint.stderr
    sim = _fusesoc(cores, work, "sim", vlnv)
    assert sim.returncode == 0, sim.stdout + sim.stderr
    assert f"PASS: {name}: {fusesoc.VECTORS} results match the golden model" in sim.stdout
    synth = _fusesoc(cores, work, "synth", vlnv, "--setup")
    assert synth.returncode == 0, synth.stdout + synth.stderr
    assert list((work / "synth").rglob("edalize_yosys_procs.tcl"))


@needs_tools
def test_fusesoc_sim_fails_on_a_wrong_golden_vector(tmp_path):
    """The flat testbench (CI runs the axis one through the passing test above): results 0..16
    match, result 17 is one LSB off and stops the run with $fatal."""
    cores = tmp_path / "cores"
    paths = _generate(cores, "--design", "tsfimm", "--arch", "oneshot", "--n", "8", "--t", "4")
    tb = next(p for p in paths if p.name.endswith("_tb.v"))
    text = tb.read_text()
    m = re.search(r"v_vd\[17\] = 9'h([0-9a-f]{3});", text)
    wrong = (int(m.group(1), 16) + 1) & 0x1FF
    tb.write_text(text.replace(m.group(0), f"v_vd[17] = 9'h{wrong:03x};"))
    vlnv = yaml.safe_load(next(p for p in paths if p.suffix == ".core").read_text())["name"]
    work = tmp_path / "work"
    work.mkdir()
    sim = _fusesoc(cores, work, "sim", vlnv)
    assert sim.returncode != 0
    assert "result 17:" in sim.stdout + sim.stderr


def _console_script(bin_dir: Path, name: str) -> Path:
    """The console script ``name`` of ``[project.scripts]``, written as pip writes it on
    install (the interpreter of this environment; the package imported from this checkout)."""
    import tomllib

    entry = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"][name]
    module, func = entry.split(":")
    path = bin_dir / name
    path.write_text(f"#!{sys.executable}\nimport sys\nfrom {module} import {func}\n"
                    f"if __name__ == '__main__':\n    sys.exit({func}())\n")
    path.chmod(0o755)
    return path


@needs_tools
def test_documented_fusesoc_lint_finds_verilator_in_the_virtualenv(tmp_path):
    """`fusesoc --cores-root ip run --target lint VLNV` as the README writes it, with a PATH of
    the virtualenv's bin and the system directories only: edalize calls `verilator` by name,
    and the package's `verilator` console script runs the PyPI Verilator."""
    venv_bin = tmp_path / "venv-bin"            # the scripts pip installs for this package
    venv_bin.mkdir()
    _console_script(venv_bin, "verilator")
    env_bin = Path(sys.executable).parent       # this environment's bin: python, fusesoc
    system = [d for d in ("/usr/local/bin", "/usr/bin", "/bin") if Path(d).is_dir()]
    env = {"PATH": os.pathsep.join([str(venv_bin), str(env_bin), *system]),
           "HOME": str(tmp_path), "PYTHONPATH": str(ROOT)}
    assert shutil.which("verilator", path=os.pathsep.join([str(env_bin), *system])) in (
        None, str(env_bin / "verilator")), "a verilator outside the virtualenv would hide the bug"
    ip = tmp_path / "ip"
    paths = _generate(ip, "--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t", "4")
    vlnv = yaml.safe_load(next(p for p in paths if p.suffix == ".core").read_text())["name"]
    proc = subprocess.run(["fusesoc", "--cores-root", "ip", "run", "--target", "lint", vlnv],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "No such file" not in proc.stdout + proc.stderr


def test_verilator_console_script_runs_the_pypi_verilator(tmp_path):
    script = _console_script(tmp_path, "verilator")
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([str(script), "--version"], env=env, capture_output=True, text=True,
                          timeout=60)
    from hdl_gen.lint import verilator_bin_dir

    wheel = subprocess.run([str(verilator_bin_dir() / "verilator"), "--version"],
                           capture_output=True, text=True, timeout=60)
    assert proc.returncode == wheel.returncode == 0, proc.stderr
    assert proc.stdout == wheel.stdout and "rev" in proc.stdout, proc.stdout
    bad = subprocess.run([str(script), "--no-such-option"], env=env, capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode != 0 and "no-such-option" in bad.stderr     # its exit status
