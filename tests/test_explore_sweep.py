"""synth.explore with the real point function: generate, cocotb check, MSE, Yosys xc6v.

CI runs a tiny grid (TS-FIMM, N = 4, T = 4, one-shot and pipelined) on a 2-worker
``LocalCluster``, then runs it again (nothing may run: every key is unchanged) and picks from
it. The slow test runs the same command line against a ``dask scheduler`` and two ``dask
worker`` processes, interrupts it after the first point and resumes it.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from golden.mse import mse_point
from golden import paper_controller
from synth.explore import cli, results
from synth.explore.check import bulk_available
from synth.sweep import Task, run_sweep

REPO = Path(__file__).resolve().parents[1]
GRID = ["--design", "tsfimm", "--arch", "oneshot,pipeline", "--n", "4", "--t", "4",
        "--target", "xc6v"]
LABELS = {"design=tsfimm arch=oneshot n=4 t=4", "design=tsfimm arch=pipeline n=4 t=4"}


def _log(out):
    return [json.loads(x) for x in (Path(out) / "log.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("explore")
    status = cli.main(GRID + ["--out", str(out), "--workers", "2"])
    return out, status


@pytest.mark.synth
def test_tiny_grid_on_two_local_workers(swept):
    out, status = swept
    assert status == 0
    rows = results.read_rows(out / "results.csv")
    assert {r["point"] for r in rows} == LABELS and {r["target"] for r in rows} == {"xc6v"}
    ref = mse_point(paper_controller(n=4, t=4))["mse"]   # the golden model, independently
    for r in rows:
        assert r["error"] is None
        assert r["check"] == ("bulk" if bulk_available() else "cocotb-icarus")
        assert r["check_samples"] > 0
        assert r["check_mismatches"] == 0
        assert r["NLUT"] > 0 and r["lut"] == r["NLUT"] and r["dsp"] == r["NMULT"]
        assert r["fmax_mhz"] == r["v6_estimate_mhz"] > 0
        assert r["mse"] == ref
        assert r["latency"] == (1 if r["arch"] == "oneshot" else 4)
        assert len(r["verilog_sha"]) == 16 and r["verilog_sha"] == r["xc6v_verilog_sha"]
        assert "Yosys" in r["tool_versions"] and r["key"]
    assert len({r["worker"] for r in rows}) == 2, "both workers should have taken a point"
    text = (out / "explore.md").read_text()
    assert "## Pareto front, xc6v" in text and (out / "explore_lut_fmax.png").exists()


@pytest.mark.synth
def test_unchanged_points_are_not_run_again(swept, capsys):
    out, _ = swept
    before = (out / "results.csv").read_text()
    assert cli.main(GRID + ["--out", str(out), "--workers", "2"]) == 0
    last = _log(out)[-2:]
    assert len({x["sweep"] for x in last}) == 1
    assert [x["status"] for x in last] == ["skipped", "skipped"]
    assert (out / "results.csv").read_text() == before
    assert "0 ran, 2 unchanged (skipped), 0 failed" in capsys.readouterr().out


@pytest.mark.synth
def test_pick_on_the_swept_grid(swept, capsys):
    out, _ = swept
    rows = results.read_rows(out / "results.csv")
    smallest = min(rows, key=lambda r: r["NLUT"])
    assert cli.main(["--pick", "--out", str(out), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["point"] == smallest["point"] and got["NLUT"] == smallest["NLUT"]
    assert got["command"].startswith("python -m hdl_gen generate --design tsfimm --arch ")
    fastest = max(rows, key=lambda r: r["fmax_mhz"])
    assert cli.main(["--pick", "--out", str(out), "--fmax-min", str(fastest["fmax_mhz"])]) == 0
    assert capsys.readouterr().out.startswith(fastest["point"])


def test_make_synth_sweep_runs_on_dask(tmp_path):
    # N = 30 is out of range: python -m synth exits at once and the failure is reported
    failures = run_sweep([Task("tsfimm", "oneshot", 30, 4, "xc6v")],
                         csv_path=str(tmp_path / "synth.csv"), jobs=1,
                         workroot=str(tmp_path / "w"), log=lambda s: None)
    assert len(failures) == 1 and "n" in failures[0][1] and "30" in failures[0][1]
    assert not (tmp_path / "synth.csv").exists()


def _start(argv):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, cwd=str(REPO))


@pytest.mark.slow
def test_scheduler_workers_processes_interrupted_and_resumed(tmp_path):
    sfile = tmp_path / "scheduler.json"
    procs = [_start(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                     "--no-dashboard", "--scheduler-file", str(sfile)])]
    try:
        for _ in range(600):
            if sfile.exists() and sfile.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sfile.read_text())["address"]
        procs += [_start(["dask", "worker", address, "--nthreads", "1", "--host", "127.0.0.1",
                          "--no-dashboard"]) for _ in range(2)]
        out = tmp_path / "out"
        cmd = [sys.executable, "-m", "synth.explore", *GRID, "--out", str(out),
               "--scheduler", address]
        first = _start(cmd)
        csv_path = out / "results.csv"
        deadline = time.monotonic() + 900
        while not (csv_path.exists() and results.read_rows(csv_path)):
            assert first.poll() is None, first.stdout.read()
            assert time.monotonic() < deadline
            time.sleep(0.5)
        if first.poll() is None:
            first.send_signal(signal.SIGINT)
        text = first.communicate(timeout=120)[0]
        finished = {r["point"] for r in results.read_rows(csv_path)}
        assert finished and (first.returncode == 130 or finished == LABELS), text
        second = subprocess.run(cmd, capture_output=True, text=True, cwd=str(REPO),
                                env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=1800)
        assert second.returncode == 0, second.stdout + second.stderr
        last = [x for x in _log(out) if x["sweep"] == _log(out)[-1]["sweep"]]
        ran = {x["point"] for x in last if x["status"] == "ran"}
        assert not ran & finished, "a finished point ran again after the resume"
        assert ran == LABELS - finished
        assert {r["point"] for r in results.read_rows(csv_path)} == LABELS
        assert all(r["error"] is None for r in results.read_rows(csv_path))
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
