"""Parallel sweep of ``python -m synth`` runs, resumable, appending to ``reports/synth.csv``.

The runs are Dask tasks (:func:`synth.explore.engine.open_client`): a local cluster of ``jobs``
worker processes, or the existing cluster at ``scheduler``.
"""

import json
import os
import subprocess
import sys
import threading
import time

from .results_csv import merge, read_rows, row_from_result, write_rows

__all__ = ["Task", "ECP5_N", "ECP5_T", "plan", "run_sweep", "current_shas"]

#: Configurations routed on ECP5 (issue: every variant at N in {8, 16}, T = 10).
ECP5_N = (8, 16)
ECP5_T = 10

_DONE_COLUMN = {"xc6v": "NLUT", "ecp5": "fmax_ecp5_mhz"}


class Task(tuple):
    """(design, arch, N, T, target)."""

    __slots__ = ()

    def __new__(cls, design, arch, n, t, target):
        return super().__new__(cls, (design, arch, n, t, target))

    def __getnewargs__(self):          # pickled for the Dask workers
        return tuple(self)

    def __str__(self):
        d, a, n, t, tgt = self
        return f"{d} {a} N={n} T={t} {tgt}"


def plan(configs, *, targets=("xc6v", "ecp5"), ecp5_n=ECP5_N, ecp5_t=ECP5_T, rows=(),
         force=False, current=None):
    """Tasks still to run: xc6v for every config, ecp5 for N in ``ecp5_n`` at T = ``ecp5_t``.

    A task whose result column is already filled in ``rows`` is skipped (resume) unless
    ``force``, or unless ``current`` ({(design, arch, N, T): verilog sha}) says the generator now
    produces different Verilog for it than the row was measured on.
    """
    done = set()
    for r in rows:
        # the sweep is of the paper's machine: rules = all, one controller per core
        if (r.get("rule_set") or "all") != "all" or int(r.get("channels") or 1) != 1:
            continue
        key = (r["design"], r["arch"], int(r["N"]), int(r["T"]))
        for tgt, col in _DONE_COLUMN.items():
            if r.get(col) in (None, ""):
                continue
            if current is not None and key in current \
                    and r.get(f"{tgt}_verilog_sha") != current[key]:
                continue
            done.add(key + (tgt,))
    tasks = []
    for d, a, n, t in configs:
        for tgt in targets:
            if tgt == "ecp5" and not (n in ecp5_n and t == ecp5_t):
                continue
            task = Task(d, a, n, t, tgt)
            if force or tuple(task) not in done:
                tasks.append(task)
    # long runs first so that the two workers finish together
    return sorted(tasks, key=lambda k: (k[4] != "ecp5", k[1] != "pipeline", -k[2]))


def current_shas(configs, *, log=None):
    """{config: sha of the Verilog the generator produces now} (elaborates every config)."""
    from .cli import verilog_sha
    from .source import from_generator

    out = {}
    for i, (d, a, n, t) in enumerate(configs):
        out[(d, a, n, t)] = verilog_sha(from_generator(design=d, arch=a, n=n, t=t).verilog)
        if log is not None and (i + 1) % 10 == 0:
            log(f"       elaborated {i + 1}/{len(configs)} configurations")
    return out


def _run(task, *, timeout_s, workroot, extra, log=None):
    d, a, n, t, tgt = task
    if log is not None:
        log(f"       start {task}")
    workdir = os.path.join(workroot, f"{d}_{a}_n{n}_t{t}_{tgt}")
    argv = [sys.executable, "-m", "synth", "--target", tgt, "--design", d, "--arch", a,
            "--n", str(n), "--t", str(t), "--json", "--workdir", workdir,
            "--timeout", str(timeout_s), "--quiet"] + list(extra)
    # both tool runs of a task are each limited; the task as a whole gets twice that plus slack
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=2 * timeout_s + 600)
    # exit status 1 with a result: the netlist check found mismatches; the row records them
    if proc.returncode not in (0, 1) or not proc.stdout.strip():
        raise RuntimeError(proc.stderr.strip().splitlines()[-1] if proc.stderr.strip()
                           else f"exit status {proc.returncode}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    with open(os.path.join(workdir, "result.json"), "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)
    return result


def run_sweep(tasks, *, csv_path, jobs=2, timeout_s=3600.0, workroot=None, extra=(),
              log=print, scheduler=None):
    """Run ``tasks`` on ``jobs`` workers (or on the Dask cluster at ``scheduler``); merge each
    result into ``csv_path`` as it arrives.

    Returns
    -------
    list of (Task, str)
        Failed tasks with their error.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, not {jobs!r}")
    import tempfile
    workroot = workroot or os.environ.get("SYNTH_WORKDIR") or os.path.join(
        tempfile.gettempdir(), "synth_runs")
    lock = threading.Lock()
    failures = []
    t0 = time.monotonic()
    total = len(tasks)
    log(f"sweep: {total} runs on {jobs} workers, limit {timeout_s:.0f} s per tool run")
    done = 0
    from distributed import as_completed

    from .explore.engine import open_client

    with open_client(workers=jobs, scheduler=scheduler, log=log) as client:
        futs = {client.submit(_run, k, timeout_s=timeout_s, workroot=workroot, extra=extra,
                              pure=False): k
                for k in tasks}
        for fut in as_completed(futs):
            task = futs[fut]
            with lock:
                done += 1
                elapsed = time.monotonic() - t0
                eta = elapsed / done * (total - done)
                try:
                    result = fut.result()
                except Exception as exc:  # report and carry on with the other runs
                    failures.append((task, str(exc)))
                    log(f"{done} of {total} done: {task}: FAILED: {exc}; elapsed "
                        f"{elapsed / 60:.1f} min, about {eta / 60:.1f} min left")
                    continue
                rules = result.get("rules")
                rows = merge(read_rows(csv_path), row_from_result(result, rules=rules))
                write_rows(csv_path, rows)
                key = ("NLUT", "v6_estimate_mhz") if task[4] == "xc6v" else ("fmax_mhz", "lut4")
                nc = result.get("netlist_check") or {}
                if nc.get("mismatches"):
                    failures.append((task, f"netlist check: {nc['mismatches']} mismatching "
                                           f"cycles"))
                log(f"{done} of {total} done: {task}: "
                    + ", ".join(f"{k}={result.get(k)}" for k in key)
                    + (f", netlist check {nc['mismatches']} mismatches in {nc['samples']:,} "
                       "samples" if nc else "")
                    + f", {result['wall_s']} s; elapsed {elapsed / 60:.1f} min, about "
                      f"{eta / 60:.1f} min left (estimate from the runs so far)")
    return failures
