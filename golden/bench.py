"""Throughput of the golden model (a benchmark, not a test): ``python -m golden.bench``.

Measures samples per second of the golden model :func:`golden.general.model.evaluate` (the
paper's divider) for the paper's controller on the 10,000-point MSE grid and on random samples,
the same with ``trace=True``, the sample-level Fuzzy-PI model (:func:`golden.fuzzypi.run`) and
its per-sample form (:class:`golden.fuzzypi.FuzzyPIStepper`, for closed loops). Prints a small table with the machine and versions.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from . import fuzzypi
from .general.convert import load_controller
from .general.model import evaluate
from .general.plan import make_general_plan, make_system_plan
from .machine import machine
from .mse import grid
from .quantise import to_fixed

__all__ = ["measure", "run_bench", "main"]


def measure(fn, samples: int, *, repeat: int = 3) -> dict:
    """Best wall and CPU time of ``repeat`` calls of ``fn()``, and the samples per second.

    The CPU time (this process only) is the figure to quote on a busy machine.
    """
    best = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return {"samples": samples, "seconds": best, "samples_per_s": samples / best,
            "cpu_seconds": cpu, "samples_per_cpu_s": samples / max(cpu, 1e-9)}


def run_bench(*, n: int = 12, t: int = 8, random_samples: int = 1_000_000, seed: int = 1):
    """Rows ``(case, measurement)`` for the paper's controller at (n, t)."""
    system = load_controller(None, n=n, t=t).system
    plan = make_system_plan(system)
    gp = make_general_plan(system)
    g0, g1 = grid()
    xg = np.stack([to_fixed(g0, gp.x).ravel(), to_fixed(g1, gp.x).ravel()], axis=1)
    rng = np.random.default_rng(seed)
    xr = rng.integers(gp.x.min_int, gp.x.max_int + 1, (random_samples, 2))
    s_fp = min(random_samples, 200_000)
    y = rng.integers(plan.ipm.y.min_int, plan.ipm.y.max_int + 1, s_fp)
    ysp = np.full(s_fp, 45 << n)
    s_step = min(random_samples, 20_000)
    # a slow ramp around the set point, so that the TS-FIM sees unsaturated inputs
    y_step = ((45 << n) + np.arange(s_step) - s_step // 2).tolist()

    def stepper():
        st = fuzzypi.FuzzyPIStepper(plan=plan)
        for v in y_step:
            st.step(45 << n, v)
    rows = [
        ("evaluate, 100x100 grid",
         measure(lambda: evaluate(gp, xg, divider="binary32"), len(xg))),
        (f"evaluate, {random_samples} random",
         measure(lambda: evaluate(gp, xr, divider="binary32"), random_samples, repeat=2)),
        ("evaluate(trace=True), 100x100 grid",
         measure(lambda: evaluate(gp, xg, trace=True, divider="binary32"), len(xg))),
        (f"fuzzypi.run, {s_fp} samples", measure(lambda: fuzzypi.run(plan, ysp, y), s_fp,
                                                 repeat=2)),
        (f"FuzzyPIStepper.step, {s_step} samples", measure(stepper, s_step, repeat=2)),
    ]
    return system, rows


def main(argv=None) -> int:
    """Print the benchmark table."""
    ap = argparse.ArgumentParser(prog="python -m golden.bench",
                                 description="Samples per second of the golden model.")
    ap.add_argument("--n", type=int, default=12, help="N (default 12)")
    ap.add_argument("--t", type=int, default=8, help="T (default 8)")
    ap.add_argument("--random", type=int, default=1_000_000, metavar="S",
                    help="random samples for the large case (default 1000000)")
    args = ap.parse_args(argv)
    if args.random < 1:
        ap.error(f"--random must be at least 1, not {args.random}")
    try:
        spec, rows = run_bench(n=args.n, t=args.t, random_samples=args.random)
    except ValueError as exc:
        ap.exit(2, f"{ap.prog}: error: {exc}\n")
    print(f"golden model throughput, paper controller N={spec.n} T={spec.t} "
          f"({len(spec.rules)} rules)")
    print(f"machine: {machine()}; one thread, best of repeats")
    print(f"load average: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print()
    print(f"| {'case':<36} | {'samples':>9} | {'wall s':>8} | {'samples/s':>11} | "
          f"{'CPU s':>8} | {'samples/CPU s':>13} |")
    print(f"|{'-' * 38}|{'-' * 11}|{'-' * 10}|{'-' * 13}|{'-' * 10}|{'-' * 15}|")
    for name, m in rows:
        print(f"| {name:<36} | {m['samples']:>9} | {m['seconds']:>8.4f} | "
              f"{m['samples_per_s']:>11.3e} | {m['cpu_seconds']:>8.4f} | "
              f"{m['samples_per_cpu_s']:>13.3e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
