"""Tests of the generator's command line (python -m hdl_gen)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hdl_gen.generate import build

ROOT = Path(__file__).resolve().parent.parent


def _run(*args):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_generate_writes_verilog_and_meta(tmp_path):
    proc = _run("generate", "--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t", "4",
                "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    v = tmp_path / "tsfimm_p_n8_t4.v"
    j = tmp_path / "tsfimm_p_n8_t4.json"
    ref = build("tsfimm", "pipeline", n=8, t=4)
    assert v.read_text() == ref.verilog
    assert json.loads(j.read_text()) == ref.meta
    core, tb = tmp_path / "tsfimm_p_n8_t4.core", tmp_path / "tsfimm_p_n8_t4_tb.v"
    assert proc.stdout.split() == [str(v), str(j), str(core), str(tb)]


def test_generate_units_and_stages(tmp_path):
    assert _run("generate", "--design", "fp2f", "--width", "15", "--frac", "8",
                "-o", str(tmp_path)).returncode == 0
    assert (tmp_path / "fp2f_w15_f8.v").exists()
    assert _run("generate", "--design", "f2fp", "--n", "9", "-o", str(tmp_path)).returncode == 0
    assert (tmp_path / "f2fp_n9.json").exists()
    proc = _run("generate", "--design", "tsfimm", "--n", "6", "--t", "3", "--stages",
                "in,div,out", "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "tsfimm_in_div_out_n6_t3.json").read_text())["latency"] == 3


def test_generate_name(tmp_path):
    spec = ROOT / "specs" / "example_5x3.toml"
    proc = _run("generate", "--design", "tsfimm", "--spec", str(spec), "--name", "my_ctrl",
                "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert {"my_ctrl.json", "my_ctrl.v"} <= {p.name for p in tmp_path.iterdir()}
    assert all(p.name.startswith("my_ctrl") for p in tmp_path.iterdir())
    assert "\nmodule my_ctrl(" in (tmp_path / "my_ctrl.v").read_text()
    proc = _run("generate", "--design", "tsfimm", "--n", "8", "--t", "4", "--name", "my-ctrl",
                "-o", str(tmp_path / "bad"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and "name must be a Verilog identifier" in proc.stderr
    assert "--name NAME" in _run("generate", "--help").stdout


def test_help():
    proc = _run("--help")
    assert proc.returncode == 0 and "generate" in proc.stdout and "verilog-all" in proc.stdout
    proc = _run("generate", "--help")
    assert proc.returncode == 0 and "--stages" in proc.stdout and "4..20" in proc.stdout


@pytest.mark.parametrize("args,message", [
    (("--n", "3", "--t", "4"), "n must be in [4, 20], not 3"),
    (("--n", "8", "--t", "13"), "t must be in [2, 12], not 13"),
    (("--n", "8"), "--t is required (an integer in [2, 12])"),
    (("--n", "8", "--t", "4", "--stages", "in,fast"), "unknown cut 'fast'"),
    (("--n", "8", "--t", "4", "--arch", "fast"), "invalid choice: 'fast'"),
    (("--n", "eight", "--t", "4"), "invalid int value: 'eight'"),
    (("--n", "8", "--t", "4", "--width", "9"), "--width does not apply to --design tsfimm"),
])
def test_bad_parameters_one_line_exit_2(tmp_path, args, message):
    proc = _run("generate", "--design", "tsfimm", *args, "-o", str(tmp_path))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not list(tmp_path.iterdir())


def test_verilog_all_and_check(tmp_path, monkeypatch, capsys):
    # one small configuration instead of the paper's eight keeps this fast
    import hdl_gen.generate
    from hdl_gen.cli import main

    monkeypatch.setattr(hdl_gen.generate, "paper_configs", lambda: [("tsfimm", "oneshot", 4, 2)])
    out = tmp_path / "rtl"
    assert main(["verilog-all", "--check", "-o", str(out)]) == 1
    assert "stale: " in capsys.readouterr().out
    assert main(["verilog-all", "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["tsfimm_os_n4_t2.json", "tsfimm_os_n4_t2.v"]
    assert main(["verilog-all", "--check", "-o", str(out)]) == 0
    v = out / "tsfimm_os_n4_t2.v"
    v.write_text(v.read_text().replace("endmodule", "endmodule ", 1))
    assert main(["verilog-all", "--check", "-o", str(out)]) == 1
    main(["verilog-all", "-o", str(out)])
    (out / "old_design.v").write_text("")
    capsys.readouterr()
    assert main(["verilog-all", "--check", "-o", str(out)]) == 1
    assert "old_design.v" in capsys.readouterr().out
