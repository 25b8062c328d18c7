"""``python -m tb.loop``: the three-joint Fuzzy-PI Verilog in the closed loop (``make robot-rtl``).

``python -m tb.loop [--duration 10 | --samples S] [--n 16] [--t 10] [--arch oneshot ...]
[--sim verilator] [--report reports/robot_rtl.md] [--mutate [--mutate-joint J]
[--mutate-at K]] [--verilog-mutant NAME]``

Runs :mod:`tb.loop.cocotb_loop` for each architecture given and writes the report
(:mod:`tb.loop.report`). Exit status 0 when every run compared every sample with zero
mismatches, 1 otherwise. ``--mutate`` adds one LSB to one RTL torque at one sample, so the run
must fail (exit 1); ``--verilog-mutant`` simulates a one-LSB mutant of the Verilog
(:mod:`tb.loop.mutant`) instead, which must fail too. Neither writes a report unless
``--report`` is given.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time

from golden.plant import SAMPLE_PERIOD
from golden.setpoints import total_samples
from tb.loop.mutant import MUTANTS
from tb.loop.runner import ARCHS, ENGINES, run_loop
from tb.loop.settings import DEFAULT_MUTATE_AT, LoopSettings

__all__ = ["DEFAULT_REPORT", "samples_for", "main"]

#: Where the report goes.
DEFAULT_REPORT = "reports/robot_rtl.md"
def samples_for(duration: float) -> int:
    """Samples of ``duration`` seconds of plant time (a whole number of t_s, at most 10 s)."""
    total = total_samples()
    samples = round(duration / SAMPLE_PERIOD)
    if not (1 <= samples <= total) or abs(samples * SAMPLE_PERIOD - duration) > 1e-9:
        raise ValueError(f"duration must be a whole number of samples of {SAMPLE_PERIOD:g} s "
                         f"in (0, {total * SAMPLE_PERIOD:g}], not {duration!r}")
    return samples


def _save_records(runs) -> None:
    """The raw records of the runs, next to the build directories (``robot_rtl_runs.json``)."""
    from tb.launch import SIM_BUILD

    SIM_BUILD.mkdir(parents=True, exist_ok=True)
    rows = [{"name": r.name, "sim": r.sim, "arch": r.arch, "n": r.n, "t": r.t,
             "samples": r.settings.samples, "passed": r.passed, "failures": r.failures,
             "build_seconds": r.build_seconds, "run_seconds": r.run_seconds,
             "wall_seconds": r.wall_seconds, "record": r.record} for r in runs]
    (SIM_BUILD / "robot_rtl_runs.json").write_text(json.dumps(rows, indent=1) + "\n")


def _parser():
    ap = argparse.ArgumentParser(prog="python -m tb.loop",
                                 description="three-joint Fuzzy-PI Verilog in the loop of the "
                                             "arm, compared with the golden closed loop")
    length = ap.add_mutually_exclusive_group()
    length.add_argument("--duration", type=float, help="plant seconds from t = 0 (default 10)")
    length.add_argument("--samples", type=int, help="plant samples (1e-5 s each)")
    ap.add_argument("--n", type=int, default=16, help="fractional bits N (default 16)")
    ap.add_argument("--t", type=int, default=10, help="fractional bits T (default 10)")
    ap.add_argument("--arch", nargs="+", choices=ARCHS, default=["oneshot"],
                    help="architectures to run, in order (default oneshot)")
    ap.add_argument("--sim", choices=("verilator", "icarus"), default="verilator")
    ap.add_argument("--report", default=None,
                    help=f"report path (default {DEFAULT_REPORT}; none with --mutate)")
    ap.add_argument("--mutate", action="store_true",
                    help="add one LSB to one RTL torque at one sample (the run must fail)")
    ap.add_argument("--mutate-joint", type=int, default=1, help="joint of the mutant, 0..2")
    ap.add_argument("--mutate-at", type=int, default=None,
                    help=f"sample of the mutant (default {DEFAULT_MUTATE_AT})")
    ap.add_argument("--verilog-mutant", choices=MUTANTS, default=None,
                    help="simulate a one-LSB mutant of the generated Verilog (must fail)")
    ap.add_argument("--engine", choices=ENGINES, default=None,
                    help="direct: the Verilated top called through ctypes (tb.loop.direct, "
                         "the default on verilator); cocotb: through the cocotb scheduler "
                         "(the only one on icarus)")
    ap.add_argument("--quiet", action="store_true",
                    help="simulator output to test.log in the build directory")
    return ap


def main(argv=None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    try:
        if args.samples is not None:
            samples = args.samples
        else:
            samples = samples_for(10.0 if args.duration is None else args.duration)
        at = args.mutate_at if args.mutate_at is not None else min(DEFAULT_MUTATE_AT,
                                                                    samples - 1)
        settings = LoopSettings(samples=samples, mutate=args.mutate,
                                mutate_joint=args.mutate_joint, mutate_at=at)
    except (TypeError, ValueError) as exc:
        ap.error(str(exc))
    engine = args.engine or ("direct" if args.sim == "verilator" else "cocotb")
    if engine == "direct" and args.sim != "verilator":
        ap.error("--engine direct needs --sim verilator")
    command = "python -m tb.loop " + " ".join(shlex.quote(a) for a in
                                               (sys.argv[1:] if argv is None else argv))
    load = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    runs = []
    for arch in args.arch:
        print(f"{arch}: {samples} samples ({samples * SAMPLE_PERIOD:g} s of plant time) on "
              f"{args.sim}, N = {args.n}, T = {args.t}", flush=True)
        run = run_loop(sim=args.sim, arch=arch, n=args.n, t=args.t, settings=settings,
                       tag="robot", verilog_mutant=args.verilog_mutant, quiet=args.quiet,
                       engine=engine)
        runs.append(run)
        r = run.record
        if r is None:
            print(f"{run.name}: no result; {run.failures}", flush=True)
        else:
            print(f"{run.name}: {r['checked_valid']} samples compared, "
                  f"{r['torque_mismatches']} torque / {r['reference_torque_mismatches']} "
                  f"golden-run torque / {r['trajectory_mismatches']} trajectory mismatches, "
                  f"loop {r['seconds']:.1f} s ({r['samples_per_second']:.0f} samples/s), "
                  f"build {run.build_seconds:.1f} s, total {run.wall_seconds:.1f} s: "
                  f"{'pass' if run.passed else 'FAIL'}", flush=True)
    _save_records(runs)
    mutated = args.mutate or args.verilog_mutant is not None
    report = args.report if args.report is not None else (None if mutated else DEFAULT_REPORT)
    if report:
        from tb.loop.report import MUTANT_COMMAND, VERILOG_MUTANT_COMMAND, write_report

        path = write_report(report, runs, command=command, load=load, started=started,
                            mutant_command=MUTANT_COMMAND,
                            verilog_mutant_command=VERILOG_MUTANT_COMMAND)
        print(f"wrote {path}")
    return 0 if all(run.passed for run in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
