"""``python -m golden``: help, mse --json, eval CSV round trip, clear errors with exit status 2."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from golden import paper_controller
from golden.cli import main
from golden.quantise import to_fixed
from golden.general.convert import controller_plan
from golden.general.model import evaluate_pair


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "golden", *args], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize("args", [(), ("mse",), ("eval",), ("bench",)])
def test_help_everywhere(args):
    res = run_cli(*args, "--help")
    assert res.returncode == 0
    assert "usage: python -m golden" in res.stdout
    assert "--help" in res.stdout


def test_mse_json():
    res = run_cli("mse", "--n", "8", "--t", "4", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert {"mse", "ideal_mse", "ratio", "n", "t"} <= set(data)
    assert (data["n"], data["t"]) == (8, 4)
    assert data["ratio"] == pytest.approx(data["mse"] / data["ideal_mse"])


@pytest.mark.parametrize("args, message", [
    (("mse", "--n", "3", "--t", "4", "--json"), "n must be in [4, 20], not 3"),
    (("mse", "--n", "8", "--t", "13"), "t must be in [2, 12], not 13"),
    (("mse", "--n", "21", "--t", "4"), "n must be in [4, 20], not 21"),
    (("mse", "--t", "4"), "--n and --t are required"),
    (("eval", "--n", "2", "--t", "4", "--in", "x.csv", "--out", "y.csv"), "n must be in"),
    (("mse", "--spec", "no_such_file.toml", "--json"), "does not exist"),
])
def test_bad_parameters_exit_2_without_traceback(args, message):
    res = run_cli(*args)
    assert res.returncode == 2
    assert message in res.stderr
    assert "Traceback" not in res.stderr


def test_argparse_errors_exit_2():
    res = run_cli("mse", "--n", "eight", "--t", "4")
    assert res.returncode == 2 and "invalid int value" in res.stderr
    assert run_cli("frobnicate").returncode == 2


def test_eval_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    x0 = np.concatenate([rng.uniform(-1.2, 1.2, 200), [1.0, -1.0, 0.5 / 2**10, -0.5 / 2**10]])
    x1 = np.concatenate([rng.uniform(-1, 1, 200), [1.0, -1.0, 0.0, 0.25]])
    src = tmp_path / "in.csv"
    src.write_text("x0,x1\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(x0, x1)))
    dst = tmp_path / "out.csv"
    res = run_cli("eval", "--n", "10", "--t", "6", "--in", str(src), "--out", str(dst))
    assert res.returncode == 0, res.stderr
    with open(dst) as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["x0_int", "x1_int", "vd_int", "vd"]
    plan = controller_plan(paper_controller(n=10, t=6))
    xi0 = np.array([int(r["x0_int"]) for r in rows])
    xi1 = np.array([int(r["x1_int"]) for r in rows])
    vd = np.array([int(r["vd_int"]) for r in rows])
    assert np.array_equal(xi0, to_fixed(x0, plan.x)) and np.array_equal(xi1, to_fixed(x1, plan.x))
    # 1.0 saturates at 1 - 2^-N, half an LSB rounds up (towards +inf)
    assert xi0[-4:].tolist() == [1023, -1024, 1, 0]
    assert np.array_equal(vd, evaluate_pair(plan, xi0, xi1, divider="binary32"))
    assert [float(r["vd"]) for r in rows] == (vd / 2**10).tolist()


def test_eval_with_spec_file(tmp_path, capsys):
    from golden.spec import paper_v1

    spec = paper_v1(n=8, t=4).replace(c=tuple((0.1,) * 7 for _ in range(7)))
    path = tmp_path / "spec.toml"
    path.write_text(spec.text)
    src = tmp_path / "in.csv"
    src.write_text("x0,x1\n0,0\n")
    assert main(["eval", "--spec", str(path), "--in", str(src), "--out", "-"]) == 0
    out = capsys.readouterr().out.splitlines()
    # every rule outputs 0 + 0 + 0.1 at the origin: round(25.6) = 26
    assert out == ["x0_int,x1_int,vd_int,vd", "0,0,26,0.1015625"]
    # --n/--t override the file
    assert main(["eval", "--spec", str(path), "--n", "12", "--t", "4", "--in", str(src),
                 "--out", "-"]) == 0
    assert capsys.readouterr().out.splitlines()[1] == "0,0,410,0.10009765625"


def test_eval_bad_csv(tmp_path, capsys):
    src = tmp_path / "in.csv"
    src.write_text("a,b\n1,2\n")
    assert main(["eval", "--n", "8", "--t", "4", "--in", str(src), "--out", "-"]) == 2
    assert "x0,x1" in capsys.readouterr().err
    src.write_text("x0,x1\n0.5,abc\n")
    assert main(["eval", "--n", "8", "--t", "4", "--in", str(src), "--out", "-"]) == 2
    assert "line 2: x1 must be a number" in capsys.readouterr().err
    assert main(["eval", "--n", "8", "--t", "4", "--in", str(tmp_path / "nope.csv"),
                 "--out", "-"]) == 2
    assert "cannot read --in" in capsys.readouterr().err


def test_mse_table_command(tmp_path, monkeypatch, capsys):
    # the whole table is checked in test_mse; here only the wiring of --table
    import golden.mse as mse

    calls = {}

    def fake(out_dir, *, spec_file=None, ns=(8,), ts=(4,)):
        calls["args"] = (out_dir, spec_file)
        return [{"n": 8, "t": 4, "mse": 1.0, "ideal_mse": 1.0, "ratio": 1.0, "pass": True}]

    monkeypatch.setattr(mse, "write_reports", fake)
    assert main(["mse", "--table", "--out-dir", str(tmp_path)]) == 0
    assert calls["args"] == (str(tmp_path), None)
    assert "worst ratio 1.0000" in capsys.readouterr().out
    assert main(["mse", "--table", "--json"]) == 2


def test_mse_fail_exits_non_zero(monkeypatch, capsys, request):
    # without guard bits the shipped example misses the limit: FAIL must not exit 0
    import golden.general.plan as plan_mod
    from golden.general.convert import controller_plan

    spec = str(Path(__file__).resolve().parent.parent / "specs" / "example_5x3.toml")
    assert main(["mse", "--spec", spec]) == 0
    assert "(pass, limit 1.05)" in capsys.readouterr().out
    controller_plan.cache_clear()                # plans of the default guard bits
    monkeypatch.setattr(plan_mod, "COEF_GUARD_BITS", 0)
    monkeypatch.setattr(plan_mod, "MU_GUARD_BITS", 0)
    request.addfinalizer(controller_plan.cache_clear)
    assert main(["mse", "--spec", spec]) == 1
    assert "(FAIL, limit 1.05)" in capsys.readouterr().out
    assert main(["mse", "--spec", spec, "--json"]) == 1


def test_mse_random_specs(tmp_path, capsys):
    report = tmp_path / "accuracy.md"
    assert main(["mse", "--random", "3", "--seed", "1000", "--report", str(report)]) == 0
    out = capsys.readouterr().out
    assert "seeds 1000..1002: 3 of 3 within 1.05" in out
    text = report.read_text()
    assert "seeds 1000–1002" in text and "3 of 3 (100.0%)" in text
    assert main(["mse", "--random", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["specs"] == 2 and data["passed"] == 2 and data["seeds"] == [1000, 1001]
    assert main(["mse", "--random", "0"]) == 2
    assert main(["mse", "--random", "2", "--spec", "specs/paper.toml"]) == 2
    assert "--random draws its own specs" in capsys.readouterr().err


def test_bench_runs(capsys):
    # a smoke run of the benchmark (its numbers are not checked: speed is for make bench)
    assert main(["bench", "--random", "2000"]) == 0
    out = capsys.readouterr().out
    assert "evaluate, 100x100 grid" in out and "samples/s" in out
    assert "2000 random" in out
