"""Sweep planning: which runs are still to do (resume), which configurations route on ECP5."""

from synth.sweep import Task, plan

__all__ = []

CONFIGS = [("tsfimm", "oneshot", 8, 4), ("tsfimm", "oneshot", 8, 10),
           ("tsfimm", "pipeline", 16, 10), ("fuzzypi", "oneshot", 12, 10)]


def test_plan_from_scratch():
    tasks = plan(CONFIGS)
    assert sorted(tasks) == sorted([
        Task("tsfimm", "oneshot", 8, 4, "xc6v"), Task("tsfimm", "oneshot", 8, 10, "xc6v"),
        Task("tsfimm", "oneshot", 8, 10, "ecp5"), Task("tsfimm", "pipeline", 16, 10, "xc6v"),
        Task("tsfimm", "pipeline", 16, 10, "ecp5"), Task("fuzzypi", "oneshot", 12, 10, "xc6v")])
    assert tasks[0][4] == "ecp5"          # the long runs go first


def test_plan_resumes_from_csv_rows():
    rows = [{"design": "tsfimm", "arch": "oneshot", "N": 8, "T": 10, "NLUT": 100,
             "fmax_ecp5_mhz": None},
            {"design": "tsfimm", "arch": "pipeline", "N": 16, "T": 10, "NLUT": None,
             "fmax_ecp5_mhz": 4.2}]
    tasks = set(plan(CONFIGS, rows=rows))
    assert Task("tsfimm", "oneshot", 8, 10, "xc6v") not in tasks
    assert Task("tsfimm", "oneshot", 8, 10, "ecp5") in tasks
    assert Task("tsfimm", "pipeline", 16, 10, "ecp5") not in tasks
    assert Task("tsfimm", "pipeline", 16, 10, "xc6v") in tasks
    assert len(plan(CONFIGS, rows=rows, force=True)) == 6


def test_plan_one_target():
    assert all(t[4] == "xc6v" for t in plan(CONFIGS, targets=("xc6v",)))
    assert str(Task("tsfimm", "oneshot", 8, 4, "xc6v")) == "tsfimm oneshot N=8 T=4 xc6v"


def test_plan_reruns_rows_whose_verilog_changed():
    rows = [{"design": "tsfimm", "arch": "oneshot", "N": 8, "T": 4, "NLUT": 100,
             "xc6v_verilog_sha": "aaaa"},
            {"design": "tsfimm", "arch": "oneshot", "N": 8, "T": 10, "NLUT": 100,
             "xc6v_verilog_sha": "bbbb"}]
    current = {("tsfimm", "oneshot", 8, 4): "aaaa", ("tsfimm", "oneshot", 8, 10): "cccc"}
    tasks = set(plan(CONFIGS, targets=("xc6v",), rows=rows, current=current))
    assert Task("tsfimm", "oneshot", 8, 4, "xc6v") not in tasks
    assert Task("tsfimm", "oneshot", 8, 10, "xc6v") in tasks
