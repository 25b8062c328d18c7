"""synth.explore without synthesis: grid from OPTIONS, Pareto, pick, resume, failures, clusters.

The engine tests run a stand-in point function (it records each execution in a file) on real
Dask clusters: a 2-worker LocalCluster and a scheduler with workers started as separate
processes. The real point function (generate, check, MSE, synthesis) is in
tests/test_explore_sweep.py.
"""

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hdl_gen.options as hopts
from synth.explore import cli, engine, grid, pareto, results
from synth.explore.point import error_rows

REPO = Path(__file__).resolve().parents[1]



# ---------------------------------------------------------------- grid


def _parse(argv):
    return cli.build_parser().parse_args(argv)


def test_every_option_is_an_axis():
    p = cli.build_parser()
    flags = {a.dest: a for a in p._actions}
    for opt in hopts.OPTIONS:
        if opt.dest in grid.RESERVED:    # --target: the synthesis targets
            continue
        assert opt.dest in flags, opt.dest
        assert flags[opt.dest].option_strings[0] == opt.flags[0]


def test_grid_is_the_product_in_options_order():
    axes = grid.parse_axes(_parse(["--design", "tsfimm", "--arch", "oneshot,pipeline",
                                   "--n", "4,5,5", "--t", "4"]))
    assert axes == {"design": ("tsfimm",), "arch": ("oneshot", "pipeline"), "n": (4, 5),
                    "t": (4,)}
    pts = grid.points(axes)
    assert [grid.label(p) for p in pts] == [
        "design=tsfimm arch=oneshot n=4 t=4", "design=tsfimm arch=oneshot n=5 t=4",
        "design=tsfimm arch=pipeline n=4 t=4", "design=tsfimm arch=pipeline n=5 t=4"]
    assert grid.build_kwargs(pts[0]) == {"design": "tsfimm", "arch": "oneshot", "n": 4, "t": 4}


def test_list_valued_option_uses_semicolons_and_default_token():
    pts = grid.points(grid.parse_axes(_parse(["--design", "tsfimm", "--n", "4", "--t", "4",
                                              "--stages", "default;in,out"])))
    assert [p.get("stages") for p in pts] == [None, "in,out"]
    assert grid.build_kwargs(pts[1])["stages"] == ("in", "out")
    assert grid.generate_command(pts[1]).endswith("--stages in,out -o build/verilog")


def test_new_option_becomes_an_axis_without_code_changes(monkeypatch):
    base = hopts._options

    def more():
        return base() + (hopts.Option("ripple", ("--ripple",),
                                      {"choices": ("binary32", "fixed"), "default": None,
                                       "help": "stand-in"}),
                         hopts.Option("clock", ("--clock",), {"type": float, "default": None,
                                                              "help": "stand-in clock"}))

    monkeypatch.setattr(hopts, "_options", more)
    a = _parse(["--design", "tsfimm", "--n", "8", "--t", "4", "--ripple", "binary32,fixed",
                "--clock", "50,100,150"])
    pts = grid.points(grid.parse_axes(a))
    assert len(pts) == 6
    assert pts[-1] == {"design": "tsfimm", "n": 8, "t": 4, "ripple": "fixed", "clock": 150.0}
    assert "--ripple fixed --clock 150.0" in grid.generate_command(pts[-1])
    assert {"ripple", "clock"} <= set(results.columns())
    with pytest.raises(grid.GridError, match="--ripple: 'float' is not one of binary32, fixed"):
        grid.parse_axes(_parse(["--design", "tsfimm", "--ripple", "float"]))


def test_option_named_like_a_synth_column_gets_its_own():
    # the synth CSV's "rules" counts the rules; an option of that name names a rule set
    from synth.results_csv import COLUMNS

    assert grid.option_column("n") == "N" and grid.option_column("design") == "design"
    assert "rules" in COLUMNS and grid.option_column("rules") == "option_rules"


@pytest.mark.parametrize("argv, message", [
    (["--design", "tsfimm", "--n", "4,x"], "--n: 'x' is not a valid int"),
    (["--design", "tsfimm,bogus"], "--design: 'bogus' is not one of tsfimm, fuzzypi"),
    (["--n", "4"], "--design: required"),
    (["--design", "tsfimm", "--n", "4", "--target", "xc7"], "--target: 'xc7' is not one of"),
])
def test_bad_grid_is_a_one_line_error(argv, message, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(argv + ["--dry-run"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------- Pareto and pick


def _row(point, lut, fmax, dsp=49, mse=1e-6, latency=1, target="xc6v", error=None, n=8):
    return {"point": point, "target": target, "design": "tsfimm", "arch": "oneshot", "N": n,
            "T": 4, "lut": lut, "fmax_mhz": fmax, "dsp": dsp, "mse": mse, "latency": latency,
            "error": error}


TABLE = [
    _row("a", 1000, 20.0),                      # front: fewest LUT
    _row("b", 1200, 30.0),                      # front: faster
    _row("c", 1300, 25.0),                      # dominated by b
    _row("d", 1200, 30.0, mse=1e-9),            # dominates b (same, better MSE)
    _row("e", 5000, 90.0, latency=4),           # front: fastest
    _row("f", 900, 10.0, error="synth xc6v: boom"),  # failed: never on a front
    _row("g", 1000, 20.0, dsp=40),              # dominates a
    _row("h", 1000, 20.0, dsp=40),              # equal to g: both kept
]


def test_pareto_on_a_hand_made_table():
    front = pareto.pareto_front(TABLE)
    assert [r["point"] for r in front] == ["d", "e", "g", "h"]
    assert pareto.dominates(TABLE[3], TABLE[1]) and not pareto.dominates(TABLE[1], TABLE[3])
    assert not pareto.dominates(TABLE[6], TABLE[7])


def test_pareto_refuses_mixed_targets():
    with pytest.raises(ValueError, match="one front per target"):
        pareto.pareto_front([_row("a", 1, 1.0), _row("b", 1, 1.0, target="ecp5")])
    by = pareto.fronts_by([_row("a", 1, 1.0), _row("b", 1, 1.0, target="ecp5")], ("target",))
    assert sorted(by) == [("ecp5",), ("xc6v",)]


def test_pick_smallest_meeting_constraints():
    assert pareto.pick(TABLE)["point"] == "g"     # 1000 LUT, 40 DSP; f failed
    assert pareto.pick(TABLE, fmax_min=25)["point"] == "d"     # b and d: 1200, d lower MSE
    assert pareto.pick(TABLE, fmax_min=25, mse_max=1e-8)["point"] == "d"
    assert pareto.pick(TABLE, fmax_min=50)["point"] == "e"
    assert pareto.pick(TABLE, fmax_min=50, latency_max=2) is None
    assert pareto.pick(TABLE, target="ecp5") is None


def _write_csv(path, rows):
    cols = results.columns()
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if r.get(k) is None else r.get(k) for k in cols})


PICK_ROWS = [
    {"point": "design=tsfimm arch=oneshot n=6 t=4", "target": "xc6v", "design": "tsfimm",
     "arch": "oneshot", "N": 6, "T": 4, "NLUT": 1500, "lut": 1500, "fmax_mhz": 18.5, "dsp": 49,
     "mse": 3.1e-5, "latency": 1, "verilog_sha": "0123456789012345", "key": "00ff"},
    {"point": "design=tsfimm arch=pipeline n=8 t=4", "target": "xc6v", "design": "tsfimm",
     "arch": "pipeline", "N": 8, "T": 4, "NLUT": 2900, "lut": 2900, "fmax_mhz": 40.0,
     "dsp": 49, "mse": 2.0e-6, "latency": 4, "verilog_sha": "abcdef0123456789", "key": "01"},
    {"point": "design=tsfimm arch=oneshot n=4 t=4", "target": "xc6v", "design": "tsfimm",
     "arch": "oneshot", "N": 4, "T": 4, "lut": None, "error": "check: CheckFailed: 3 mismatches"},
    {"point": "design=tsfimm arch=pipeline n=8 t=4", "target": "ecp5", "design": "tsfimm",
     "arch": "pipeline", "N": 8, "T": 4, "lut": 3800, "fmax_mhz": 60.0, "dsp": 49,
     "mse": 2.0e-6, "latency": 4},
]


def test_pick_command_line_on_a_hand_made_csv(tmp_path, capsys):
    _write_csv(tmp_path / "results.csv", PICK_ROWS)
    assert cli.main(["--pick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("design=tsfimm arch=oneshot n=6 t=4 on xc6v: 1500 LUT")
    assert out[1] == "python -m hdl_gen generate --design tsfimm --arch oneshot --n 6 --t 4 " \
                     "-o build/verilog"
    assert cli.main(["--pick", "--out", str(tmp_path), "--fmax-min", "30", "--mse-max", "1e-5",
                     "--json"]) == 0
    line = capsys.readouterr().out
    assert line.count("\n") == 1
    got = json.loads(line)
    assert set(got) == set(results.columns()) | {"command"}
    assert got["point"] == "design=tsfimm arch=pipeline n=8 t=4" and got["target"] == "xc6v"
    assert got["verilog_sha"] == "abcdef0123456789" and got["lut"] == 2900
    assert got["command"] == ("python -m hdl_gen generate --design tsfimm --arch pipeline "
                              "--n 8 --t 4 -o build/verilog")
    assert cli.main(["--pick", "--out", str(tmp_path), "--fmax-min", "50", "--target",
                     "ecp5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["lut"] == 3800
    assert cli.main(["--pick", "--out", str(tmp_path), "--fmax-min", "100"]) == 1
    assert "no configuration" in capsys.readouterr().err


def test_report_from_a_hand_made_csv(tmp_path):
    _write_csv(tmp_path / "results.csv", PICK_ROWS)
    md = tmp_path / "rep" / "explore.md"
    md.parent.mkdir()
    md.write_text("# Title\n\nkept before\n\n")
    assert cli.main(["--report", "--out", str(tmp_path), "--md", str(md)]) == 0
    text = md.read_text()
    assert text.startswith("# Title\n\nkept before\n")
    assert "## Pareto front, xc6v" in text and "## Pareto front, ecp5" in text
    assert (md.parent / "explore_lut_fmax.png").stat().st_size > 1000
    md.write_text(text + "kept after\n")
    cli.main(["--report", "--out", str(tmp_path), "--md", str(md)])
    again = md.read_text()
    assert again.count("## Pareto front, xc6v") == 1 and again.endswith("kept after\n")


# ---------------------------------------------------------------- engine (stand-in task)


def fake_task(point, *, targets, out, settings, done):
    """A point that 'synthesises' in 0.3 s; n = 13 fails; each execution leaves a line."""
    label = grid.label(point)
    key = f"k{point['n']}"
    todo = [t for t in targets if (t, key) not in {tuple(d) for d in done}]
    if not todo:
        return {"label": label, "status": "skipped", "rows": [], "worker": "w", "wall_s": 0}
    with open(os.path.join(out, "executions.txt"), "a") as f:
        f.write(label + "\n")
    time.sleep(0.3)
    if point["n"] == 13:
        return {"label": label, "status": "failed", "worker": "w", "wall_s": 0.3,
                "rows": error_rows(point, todo, "synth xc6v: ToolError: boom", key=key)}
    rows = [{"point": label, "target": t, "design": point["design"], "N": point["n"],
             "T": point["t"], "lut": 100 * point["n"], "fmax_mhz": 200.0 / point["n"],
             "dsp": 49, "mse": 2.0 ** -point["n"], "latency": 1, "key": key, "error": None}
            for t in todo]
    return {"label": label, "status": "ran", "rows": rows, "worker": "w", "wall_s": 0.3}


GRID = ["--design", "tsfimm", "--n", "4,5,6,7,8,9", "--t", "4"]


def _points(argv=GRID):
    return grid.points(grid.parse_axes(_parse(argv)))


def _executions(out):
    p = Path(out) / "executions.txt"
    return p.read_text().splitlines() if p.exists() else []


@pytest.fixture(scope="module")
def local_client():
    with engine.open_client(workers=2, log=lambda s: None) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        yield client


def test_resume_after_an_interrupted_run(tmp_path, local_client):
    pts = _points()

    class Stop(KeyboardInterrupt):
        pass

    def stop_after_two(res, finished, total):
        if finished == 2:
            raise Stop()

    with pytest.raises(Stop):
        engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                         task=fake_task, log=lambda s: None, on_result=stop_after_two)
    kept = {r["point"] for r in results.read_rows(tmp_path / "results.csv")}
    assert len(kept) == 2
    time.sleep(1.0)                      # tasks in flight at the interruption may still finish
    before = len(_executions(tmp_path))
    summary = engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                               task=fake_task, log=lambda s: None)
    second = _executions(tmp_path)[before:]
    assert not kept & set(second), "a point already in results.csv ran again"
    assert summary["skipped"] >= 2 and summary["ran"] == len(second)
    rows = results.read_rows(tmp_path / "results.csv")
    assert sorted(r["point"] for r in rows) == sorted(grid.label(p) for p in pts)
    # a third run changes nothing and runs nothing
    n = len(_executions(tmp_path))
    summary = engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                               task=fake_task, log=lambda s: None)
    assert summary["skipped"] == len(pts) and len(_executions(tmp_path)) == n
    log = [json.loads(x) for x in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert sum(1 for x in log if x["sweep"] == summary["sweep"]) == len(pts)


def test_failing_point_recorded_and_sweep_goes_on(tmp_path, local_client):
    pts = _points(["--design", "tsfimm", "--n", "12,13,14", "--t", "4"])
    lines = []
    summary = engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                               task=fake_task, log=lines.append)
    assert (summary["ran"], summary["failed"]) == (2, 1)
    rows = {r["N"]: r for r in results.read_rows(tmp_path / "results.csv")}
    assert rows[13]["error"] == "synth xc6v: ToolError: boom" and rows[13]["lut"] is None
    assert rows[12]["error"] is None and rows[14]["lut"] == 1400
    assert any("3 of 3 done" in s for s in lines)
    assert any("FAILED: synth xc6v: ToolError: boom" in s for s in lines)
    # the failure is kept on a resume (same key) unless retried
    summary = engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                               task=fake_task, log=lambda s: None)
    assert summary["skipped"] == 3
    summary = engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                               task=fake_task, log=lambda s: None, retry_failed=True)
    assert (summary["skipped"], summary["failed"]) == (2, 1)


def test_generation_failure_is_a_recorded_point(tmp_path, local_client):
    # the real point function: n = 21 is out of range, so generation fails fast
    pts = _points(["--design", "tsfimm", "--n", "21", "--t", "4"])
    summary = engine.run_sweep(pts, client=local_client, out=tmp_path, targets=("xc6v",),
                               log=lambda s: None)
    assert summary["failed"] == 1
    (row,) = results.read_rows(tmp_path / "results.csv")
    assert row["point"] == "design=tsfimm n=21 t=4" and row["N"] == 21
    assert row["error"].startswith("generate: ValueError:") and "n" in row["error"]


# ---------------------------------------------------------------- separate processes


def _start(argv, **kw):
    # the stand-in task is pickled by reference: the processes import this module too
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "tests")])}
    return subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, **kw)


@pytest.fixture(scope="module")
def external_cluster(tmp_path_factory):
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1."""
    sfile = tmp_path_factory.mktemp("dask") / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [_start(dask + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                            "--scheduler-file", str(sfile)])]
    try:
        for _ in range(600):
            if sfile.exists() and sfile.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sfile.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for _ in range(2):
            procs.append(_start([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                 "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"]))
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_sweep_on_scheduler_and_workers_in_separate_processes(tmp_path, external_cluster):
    with engine.open_client(scheduler=external_cluster, log=lambda s: None) as client:
        client.wait_for_workers(2, timeout=120)
        pts = _points()
        summary = engine.run_sweep(pts, client=client, out=tmp_path, targets=("xc6v",),
                                   task=fake_task, log=lambda s: None)
        assert (summary["ran"], summary["workers"]) == (len(pts), 2)
        again = engine.run_sweep(pts, client=client, out=tmp_path, targets=("xc6v",),
                                 task=fake_task, log=lambda s: None)
        assert again["skipped"] == len(pts)
    assert len(_executions(tmp_path)) == len(pts)


def test_jobqueue_job_script(capsys):
    argv = ["--design", "tsfimm", "--n", "8", "--t", "4", "--dry-run", "--jobqueue", "slurm",
            "--queue", "short", "--account", "fpga", "--walltime", "02:00:00", "--jobs", "3",
            "--jobqueue-option", 'job_extra_directives=["--qos=low"]']
    assert cli.main(argv) == 0
    script = capsys.readouterr().out
    assert "#SBATCH -p short" in script and "#SBATCH -A fpga" in script
    assert "#SBATCH -t 02:00:00" in script and "#SBATCH --qos=low" in script
    assert "tcp://SCHEDULER:8786" in script and "--nthreads 1" in script
    a = cli.build_parser().parse_args(argv)
    assert cli._jobqueue_options(None, a)["jobs"] == 3
    assert "#$ -P fpga" in engine.job_script("sge", {"account": "fpga"})


def test_two_sweeps_in_one_second_have_their_own_ids(tmp_path, local_client, monkeypatch):
    # the sweep id names the log lines and the Dask task keys; a clock that does not move
    # between two sweeps of one process must not make them share it
    monkeypatch.setattr(engine.time, "strftime", lambda fmt, t=None: "20260101T000000")
    pts = _points()[:2]
    first = engine.run_sweep(pts, client=local_client, out=tmp_path / "a", targets=("xc6v",),
                             task=fake_task, log=lambda s: None)
    second = engine.run_sweep(pts, client=local_client, out=tmp_path / "b", targets=("xc6v",),
                              task=fake_task, log=lambda s: None)
    assert first["sweep"] != second["sweep"]
    assert second["ran"] == 2


def test_tunable_is_an_axis(capsys):
    """--tunable is a generator option, so a grid axis: each value is a point, whose command
    gives it to python -m synth (reports/synth.csv has a tunable column)."""
    from synth.explore.grid import argv as point_argv, parse_axes, points

    args = cli.build_parser().parse_args(["--design", "tsfimm,fuzzypi", "--n", "6", "--t", "4",
                                          "--tunable", "none,consequents,all"])
    grid = points(parse_axes(args))
    assert len(grid) == 6 and {p["tunable"] for p in grid} == {"none", "consequents", "all"}
    assert "--tunable" in point_argv(next(p for p in grid if p["tunable"] == "all"))
