"""Farming the points out with Dask: clients, submission, progress, resume.

:func:`open_client` gives a ``distributed.Client`` on one of three kinds of cluster:

* a ``LocalCluster`` of worker processes with one thread each, as many as the machine has cores
  (``workers`` to change it): a point runs one tool process at a time, so the number of workers
  is the number of tools running at once;
* an existing cluster at ``scheduler`` (``tcp://host:port``; its workers are started with
  ``dask worker ADDRESS`` in any folder of any machine that has this package installed, a
  plain ``pip install`` without a checkout, and sees the output folder);
* workers submitted as batch jobs through ``dask-jobqueue`` (``jobqueue`` = ``slurm``, ``pbs``
  or ``sge``; ``jobqueue_options`` are the cluster class's keywords: queue, account, walltime,
  cores, memory, ...).

:func:`run_sweep` submits one task per point (:func:`synth.explore.point.run_point`), merges each
result into ``DIR/results.csv`` as it arrives (so an interrupted sweep loses only the points in
flight), prints ``k of M done`` with an ETA and appends one line per finished point to
``DIR/log.jsonl`` and one per sweep to ``DIR/sweeps.jsonl``.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
import uuid

__all__ = ["JOBQUEUE_CLASSES", "open_client", "job_script", "run_sweep", "done_keys",
           "load_average"]

#: ``--jobqueue`` names and their ``dask_jobqueue`` classes.
JOBQUEUE_CLASSES = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster"}


def load_average() -> list:
    """The 1, 5 and 15 minute load averages (empty where the system has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def _jobqueue_class(kind):
    if kind not in JOBQUEUE_CLASSES:
        raise ValueError(f"jobqueue must be one of {', '.join(JOBQUEUE_CLASSES)}, not {kind!r}")
    import dask_jobqueue

    return getattr(dask_jobqueue, JOBQUEUE_CLASSES[kind])


def _job_options(kind, options):
    opts = dict(options or {})
    opts.setdefault("cores", 1)
    opts.setdefault("processes", 1)
    opts.setdefault("memory", "4GB")
    if kind == "sge" and "account" in opts:        # SGE calls the accounting string a project
        opts["project"] = opts.pop("account")
    return opts


def job_script(kind, options, scheduler="tcp://SCHEDULER:8786") -> str:
    """The batch script one worker job would be submitted with (nothing is submitted)."""
    cls = _jobqueue_class(kind)
    opts = _job_options(kind, options)
    for key in ("jobs", "scheduler_options", "dashboard_address", "n_workers"):
        opts.pop(key, None)
    return cls.job_cls(scheduler=scheduler, name="dask-worker", **opts).job_script()


def _jobqueue_cluster(kind, options):
    cls = _jobqueue_class(kind)
    opts = _job_options(kind, options)
    jobs = int(opts.pop("jobs", 1))
    cluster = cls(**opts)
    return cluster, jobs


@contextlib.contextmanager
def open_client(*, workers=None, scheduler=None, jobqueue=None, jobqueue_options=None,
                dashboard_address="127.0.0.1:0", log=print):
    """A ``distributed.Client`` on a local, existing or batch cluster (see the module doc).

    The dashboard address is printed through ``log``. The local cluster and the batch jobs
    are shut down on exit; an existing cluster is left running.
    """
    from distributed import Client, LocalCluster

    if sum(x is not None for x in (scheduler, jobqueue)) > 1:
        raise ValueError("give scheduler or jobqueue, not both")
    cluster = None
    if scheduler is not None:
        client = Client(scheduler)
        kind = f"scheduler {scheduler}"
    elif jobqueue is not None:
        cluster, jobs = _jobqueue_cluster(jobqueue, jobqueue_options)
        cluster.scale(jobs=jobs)
        client = Client(cluster)
        kind = f"{jobqueue} jobs ({jobs} requested)"
    else:
        n = workers or os.cpu_count() or 1
        if n < 1:
            raise ValueError(f"workers must be >= 1, not {n!r}")
        import dask

        # a worker holds one point at a time; the others wait at the scheduler for the first
        # free worker (points run for minutes: no prefetching onto busy workers)
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=dashboard_address)
        client = Client(cluster)
        kind = f"local cluster of {n} worker process{'es' if n > 1 else ''}, 1 thread each"
    try:
        log(f"dask: {kind}; dashboard {client.dashboard_link}")
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def done_keys(rows, *, retry_failed=False) -> dict:
    """``{point label: [(target, key), ...]}`` of the rows a sweep need not run again.

    A row counts when it has a key and no error; with ``retry_failed`` False a failed row with a
    key counts too (its failure would repeat on the same Verilog and tools).
    """
    out = {}
    for r in rows:
        if not r.get("key"):
            continue
        if r.get("error") and retry_failed:
            continue
        out.setdefault(r["point"], []).append((r["target"], r["key"]))
    return out


def _append_jsonl(path, record):
    with open(path, "a") as f:
        f.write(json.dumps(record, sort_keys=True) + "\n")


def _eta(elapsed, finished_work, remaining):
    if finished_work == 0:
        return "ETA unknown"
    return f"ETA {elapsed / finished_work * remaining / 60:.1f} min"


def run_sweep(points, *, client, out, targets, settings=None, task=None, retry_failed=False,
              argv=None, log=print, on_result=None) -> dict:
    """Run every point of ``points`` on ``client``; merge the results into ``out/results.csv``.

    Parameters
    ----------
    points : list of dict
        From :func:`synth.explore.grid.points`.
    task : callable, optional
        The point function (default :func:`synth.explore.point.run_point`); it is called as
        ``task(point, targets=, out=, settings=, done=)`` and returns its result dict.
    on_result : callable, optional
        Called as ``on_result(result, finished, total)`` after each point has been written.

    Returns
    -------
    dict
        ``points``, ``ran``, ``skipped``, ``failed``, ``wall_s``, ``workers``, ``sweep``.
    """
    from distributed import as_completed

    from .grid import label
    from .point import error_rows, run_point
    from .results import merge, read_rows, write_rows

    task = task or run_point
    out = os.path.abspath(out)
    os.makedirs(out, exist_ok=True)
    csv_path = os.path.join(out, "results.csv")
    rows = read_rows(csv_path)
    done = done_keys(rows, retry_failed=retry_failed)
    # unique even for two sweeps started in the same second by one process: the id names the
    # sweep's lines in log.jsonl and its Dask task keys (a reused key could hand back the
    # result of the earlier sweep's task)
    sweep_id = (f"{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}-{os.getpid()}-"
                f"{uuid.uuid4().hex[:8]}")
    workers = len(client.scheduler_info().get("workers", {}))
    record = {"sweep": sweep_id, "argv": list(argv) if argv is not None else sys.argv[1:],
              "points": len(points), "targets": list(targets), "workers": workers,
              "load_start": load_average(), "started_utc": time.strftime(
                  "%Y-%m-%d %H:%M:%S", time.gmtime())}
    total = len(points)
    log(f"explore: {total} points x {', '.join(targets)} on {workers} workers; "
        f"{sum(len(v) for v in done.values())} results already in {csv_path}")
    t0 = time.monotonic()
    futures = {}
    for i, p in enumerate(points):
        fut = client.submit(task, p, targets=tuple(targets), out=out, settings=settings,
                            done=done.get(label(p), []), key=f"explore-{sweep_id}-{i}",
                            pure=False)
        futures[fut] = p
    counts = {"ran": 0, "skipped": 0, "failed": 0}
    finished = 0
    try:
        for fut in as_completed(futures):
            p = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:   # the worker died or the task could not run
                msg = " ".join(f"worker: {type(exc).__name__}: {exc}".split())[:400]
                res = {"label": label(p), "status": "failed", "worker": "", "wall_s": None,
                       "rows": error_rows(p, targets, msg)}
            finished += 1
            counts[res["status"]] += 1
            if res["rows"]:
                rows = merge(rows, res["rows"])
                write_rows(csv_path, rows)
            _append_jsonl(os.path.join(out, "log.jsonl"),
                          {"sweep": sweep_id, "point": res["label"], "status": res["status"],
                           "worker": res.get("worker"), "wall_s": res.get("wall_s"),
                           "errors": [r["error"] for r in res["rows"] if r.get("error")]})
            elapsed = time.monotonic() - t0
            errs = [r["error"] for r in res["rows"] if r.get("error")]
            note = f" FAILED: {errs[0]}" if errs else ""
            log(f"[{finished} of {total} done] {res['label']}: {res['status']}"
                f" ({res.get('wall_s')} s){note}; elapsed {elapsed / 60:.1f} min, "
                f"{_eta(elapsed, counts['ran'] + counts['failed'], total - finished)}")
            if on_result is not None:
                on_result(res, finished, total)
    except BaseException:
        client.cancel(list(futures))
        record.update(counts, interrupted=True, wall_s=round(time.monotonic() - t0, 1),
                      load_end=load_average())
        _append_jsonl(os.path.join(out, "sweeps.jsonl"), record)
        raise
    record.update(counts, interrupted=False, wall_s=round(time.monotonic() - t0, 1),
                  load_end=load_average())
    _append_jsonl(os.path.join(out, "sweeps.jsonl"), record)
    log(f"explore: {total} points in {record['wall_s']} s: {counts['ran']} ran, "
        f"{counts['skipped']} unchanged (skipped), {counts['failed']} failed; {csv_path}")
    return {"points": total, **counts, "wall_s": record["wall_s"], "workers": workers,
            "sweep": sweep_id}
