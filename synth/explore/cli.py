"""Command line of ``python -m synth.explore``: sweep, report, pick.

Sweep (every generator option of ``hdl_gen.options.OPTIONS`` takes a list)::

    python -m synth.explore --design tsfimm --arch oneshot,pipeline --n 4,6,8 --t 4 \\
        --target xc6v --out build/explore [--workers 2 | --scheduler tcp://host:8786 |
        --jobqueue slurm --queue short --walltime 02:00:00 --jobs 8]

Report from the CSV only::

    python -m synth.explore --report --out build/explore [--md reports/explore.md]

Pick the smallest configuration meeting constraints::

    python -m synth.explore --pick --out build/explore --fmax-min 100 --mse-max 1e-8 [--json]

Exit status: 0 done, 1 some point failed (recorded in ``results.csv``) or nothing meets the
``--pick`` constraints, 2 bad arguments, 130 interrupted (the same command resumes).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

__all__ = ["build_parser", "main"]

PROG = "python -m synth.explore"


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser():
    """The argument parser (the grid flags come from ``hdl_gen.options.OPTIONS``)."""
    from .check import BACKENDS, SIMULATORS
    from .engine import JOBQUEUE_CLASSES
    from .grid import add_axis_args

    p = _Parser(prog=PROG, description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_argument_group("grid (one axis per generator option)")
    add_axis_args(g)
    s = p.add_argument_group("sweep")
    s.add_argument("--target", default="xc6v", metavar="LIST",
                   help="synthesis targets: xc6v, ecp5 or xc6v,ecp5 (default xc6v)")
    s.add_argument("--out", default="build/explore", metavar="DIR",
                   help="output folder: results.csv, explore.md, work files "
                        "(default build/explore)")
    s.add_argument("--check", default="auto", choices=BACKENDS,
                   help="bit-exact check: tb.bulk when it exists (auto), the cocotb streams, "
                        "or none (default auto)")
    s.add_argument("--check-samples", type=int, default=300, metavar="K",
                   help="random samples of the short check (default 300)")
    s.add_argument("--check-sim", default="icarus", choices=SIMULATORS,
                   help="simulator of the cocotb check (default icarus)")
    s.add_argument("--seed", type=int, default=1, help="seed of the check's stimuli")
    s.add_argument("--timeout", type=float, default=3600.0, metavar="S",
                   help="limit per tool run in seconds (default 3600)")
    s.add_argument("--freq", type=float, default=25.0, metavar="MHZ",
                   help="ecp5: nextpnr target clock (default 25; a point with an fmax "
                        "generator option is routed for that clock)")
    s.add_argument("--ecp5-seed", type=int, default=1, help="ecp5: nextpnr seed")
    s.add_argument("--router", default="router2", choices=("router1", "router2"))
    s.add_argument("--retry-failed", action="store_true",
                   help="run failed points again (default: a failed point whose Verilog and "
                        "tools are unchanged keeps its error)")
    s.add_argument("--dry-run", action="store_true", help="list the points and stop")
    c = p.add_argument_group("cluster (default: a local cluster, one worker per core)")
    c.add_argument("--workers", type=int, default=None,
                   help="local cluster: worker processes (default: the number of cores)")
    c.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on the existing Dask cluster at ADDRESS (tcp://host:port)")
    c.add_argument("--jobqueue", choices=tuple(JOBQUEUE_CLASSES),
                   help="start the workers as batch jobs through dask-jobqueue")
    for flag, kind, text in (("--queue", str, "queue / partition"),
                             ("--account", str, "accounting string (SGE: project)"),
                             ("--walltime", str, "wall time of each job, e.g. 02:00:00"),
                             ("--cores", int, "cores per job (default 1)"),
                             ("--memory", str, "memory per job (default 4GB)"),
                             ("--jobs", int, "jobs to submit (default 1)")):
        c.add_argument(flag, type=kind, default=None, help=f"jobqueue: {text}")
    c.add_argument("--jobqueue-option", action="append", default=[], metavar="KEY=VALUE",
                   help="jobqueue: any further keyword of the cluster class, VALUE as JSON or "
                        "text, e.g. job_extra_directives='[\"--qos=low\"]' (repeatable)")
    r = p.add_argument_group("report and pick")
    r.add_argument("--report", action="store_true",
                   help="rebuild the report from DIR/results.csv (no tool runs)")
    r.add_argument("--md", metavar="FILE",
                   help="report file (default DIR/explore.md); its PNG is written beside it")
    r.add_argument("--speed-json", metavar="FILE",
                   help="include the serial/parallel measurement of python -m "
                        "synth.explore.speed")
    r.add_argument("--pick", action="store_true",
                   help="print the configuration with the fewest LUTs meeting the constraints")
    r.add_argument("--fmax-min", type=float, metavar="MHZ")
    r.add_argument("--mse-max", type=float)
    r.add_argument("--lut-max", type=float)
    r.add_argument("--dsp-max", type=float)
    r.add_argument("--latency-max", type=float)
    r.add_argument("--json", action="store_true",
                   help="--pick: one line of JSON, the row's CSV keys plus 'command'")
    return p


def _targets(p, text):
    from .point import TARGETS

    targets = tuple(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    bad = [t for t in targets if t not in TARGETS]
    if not targets or bad:
        p.error(f"--target: {bad[0] if bad else text!r} is not one of {', '.join(TARGETS)} "
                "(a comma list)")
    return targets


def _jobqueue_options(p, a):
    opts = {k: getattr(a, k) for k in ("queue", "account", "walltime", "cores", "memory", "jobs")
            if getattr(a, k) is not None}
    for item in a.jobqueue_option:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            p.error(f"--jobqueue-option: {item!r} is not KEY=VALUE")
        try:                             # lists, numbers, booleans as JSON; else a string
            opts[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            opts[key.strip()] = value
    return opts


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    from .grid import GridError, label, parse_axes, points

    argv = list(sys.argv[1:] if argv is None else argv)
    p = build_parser()
    a = p.parse_args(argv)
    if a.pick:
        if "--target" not in argv:
            a.target = None
        return _pick_main(p, a)
    md = a.md or os.path.join(a.out, "explore.md")
    if a.report and a.design is None:
        from .report import write_report

        write_report(out_dir=a.out, md_path=md, speed_json=a.speed_json)
        print(f"wrote {md}")
        return 0
    try:
        axes = parse_axes(a)
    except GridError as exc:
        p.error(str(exc))
    targets = _targets(p, a.target)
    if a.check_samples < 1:
        p.error(f"--check-samples must be >= 1, not {a.check_samples}")
    if a.timeout <= 0:
        p.error(f"--timeout must be > 0, not {a.timeout:g}")
    if a.workers is not None and a.workers < 1:
        p.error(f"--workers must be >= 1, not {a.workers}")
    if a.scheduler and a.jobqueue:
        p.error("--scheduler and --jobqueue exclude each other")
    grid = points(axes)
    if a.dry_run:
        for pt in grid:
            print(label(pt))
        print(f"{len(grid)} points x {len(targets)} targets")
        return 0
    from .engine import open_client, run_sweep
    from .point import Settings
    from .report import write_report

    settings = Settings(check=a.check, check_samples=a.check_samples, check_sim=a.check_sim,
                        seed=a.seed, timeout_s=a.timeout, ecp5_freq=a.freq,
                        ecp5_seed=a.ecp5_seed, router=a.router)
    log = lambda s: print(s, flush=True)  # noqa: E731
    try:
        with open_client(workers=a.workers, scheduler=a.scheduler, jobqueue=a.jobqueue,
                         jobqueue_options=_jobqueue_options(p, a), log=log) as client:
            summary = run_sweep(grid, client=client, out=a.out, targets=targets,
                                settings=settings, retry_failed=a.retry_failed, argv=argv,
                                log=log)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; {os.path.join(a.out, 'results.csv')} holds the finished "
              "points, the same command resumes", file=sys.stderr)
        return 130
    write_report(out_dir=a.out, md_path=md, speed_json=a.speed_json)
    print(f"wrote {md}")
    return 1 if summary["failed"] else 0


def _pick_main(p, a):
    from .grid import generate_command, point_from_row, synth_command
    from .pareto import pick
    from .results import read_rows

    csv_path = os.path.join(a.out, "results.csv")
    if not os.path.exists(csv_path):
        p.error(f"--out: no results.csv in {a.out!r} (run a sweep first)")
    target = None if a.target is None else _targets(p, a.target)
    if target is not None and len(target) != 1:
        p.error("--pick takes one --target (or none: every target)")
    row = pick(read_rows(csv_path), fmax_min=a.fmax_min, mse_max=a.mse_max,
               target=None if target is None else target[0], lut_max=a.lut_max,
               dsp_max=a.dsp_max, latency_max=a.latency_max)
    if row is None:
        print(f"{PROG}: no configuration in {csv_path} meets the constraints", file=sys.stderr)
        return 1
    point = point_from_row(row)
    command = generate_command(point)
    if a.json:
        print(json.dumps({**row, "command": command}))
        return 0
    est = " (ESTIMATE)" if row["target"] == "xc6v" else ""
    print(f"{row['point']} on {row['target']}: {row['lut']} LUT, {row['dsp']} DSP, "
          f"Fmax {row['fmax_mhz']} MHz{est}, MSE {row['mse']:.3e}, latency {row['latency']}")
    print(command)
    print(synth_command(point, row["target"]))
    return 0
