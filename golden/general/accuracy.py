"""Accuracy of random exact general systems against float64 (the accuracy goal of
docs/numerics.md §4.2):
``python -m golden.general.accuracy [--seeds A..B] [--report FILE]`` (``make accuracy-general``).

For each seed and each t-norm, ``random_system(seed, exact=True, tnorm=...)`` (piecewise MFs,
dyadic weights, consequents exact after scaling) goes through
:func:`golden.general.mse.mse_system` (about 10 000 grid points, golden vs float64 at the
rounded inputs). The goal per output: at most 1 output LSB (max) and MSE at most
``golden.mse.RATIO_LIMIT`` (1.05) times the ideal quantiser's. The report counts the outputs
over each limit, for every system and for the systems whose constants are all exact after
scaling (``exact_constants``: every ramp exact at M, no weight or coefficient rounded; the
random systems' ramps mostly have widths that are not powers of two, so their slopes are
rounded), and lists the worst cases, with the plan's M and So.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings

import numpy as np

from .mse import RATIO_LIMIT, mse_system
from .plan import make_general_plan
from .random_system import random_system

__all__ = ["TNORMS", "exact_constants", "measure", "summary", "report", "main"]

TNORMS = ("min", "prod")


def exact_constants(plan, caught=()) -> bool:
    """Every ramp of ``plan`` exact at M and no plan warning (no rounded weight, breakpoint
    or coefficient): the premise of that goal."""
    return not caught and all(sp.exact for ip in plan.inputs for mf in ip.mfs
                              for sp in mf.ramps) and all(
        mf.table is None for ip in plan.inputs for mf in ip.mfs)


def measure(seed: int, tnorm: str) -> list:
    """One row per output of ``random_system(seed, exact=True, tnorm=tnorm)``."""
    system = random_system(seed, exact=True, tnorm=tnorm)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = make_general_plan(system)
    res = mse_system(system, plan=plan)
    rows = []
    for out in res["outputs"]:
        rows.append({"seed": seed, "tnorm": tnorm, "n": system.n, "k": system.k,
                     "rules": len(system.rules), "defuzz": system.defuzz, "m": plan.m,
                     "so": getattr(plan, "so", plan.m), "cf": plan.cf,
                     "warnings": len(caught), "exact": exact_constants(plan, caught),
                     "output": out["output"],
                     "max_lsb": out["max_lsb"], "ratio": out["ratio"],
                     "pass": out["max_lsb"] <= 1.0 and out["ratio"] <= RATIO_LIMIT})
    return rows


def summary(rows: list) -> dict:
    """Per t-norm: outputs, how many exceed 1 LSB / the ratio limit, the worst of each."""
    out = {}
    keys = [(tn, False) for tn in sorted({r["tnorm"] for r in rows})]
    keys += [(tn, True) for tn, _ in keys if any(r["exact"] and r["tnorm"] == tn for r in rows)]
    for tn, only_exact in keys:
        sel = [r for r in rows if r["tnorm"] == tn and (r["exact"] or not only_exact)]
        out[tn + (" (exact constants)" if only_exact else "")] = {
            "systems": len({r["seed"] for r in sel}), "outputs": len(sel),
            "over_lsb": sum(r["max_lsb"] > 1.0 for r in sel),
            "over_ratio": sum(r["ratio"] > RATIO_LIMIT for r in sel),
            "worst_lsb": max(r["max_lsb"] for r in sel),
            "worst_ratio": max(r["ratio"] for r in sel)}
    return out


def _machine() -> str:
    from ..machine import cpu_model

    cpu = cpu_model()
    return (f"{cpu} ({os.cpu_count()} cores, shared), {platform.system()} "
            f"{platform.machine()}; Python {platform.python_version()}, numpy {np.__version__}")


def report(rows: list, *, seeds: tuple, seconds: float) -> str:
    """The Markdown report."""
    s = summary(rows)
    lines = ["# Accuracy of random exact general systems against float64", "",
             f"Systems: `golden.general.random_system.random_system(seed, exact=True, "
             f"tnorm=...)` for seeds {seeds[0]}..{seeds[-1]}, each t-norm (k = 1..4 inputs, "
             f"sparse rule lists or full grids, OR, negation, dyadic weights, 1..3 outputs, "
             f"wtaver and wtsum, N and T random). Each through `golden.general.mse.mse_system`"
             f" (about 10 000 grid points): golden vs float64 at the rounded inputs, in output "
             f"LSBs, and MSE against the float64 system at the exact points over the ideal "
             f"quantiser's. Goal per output: max <= 1 LSB and ratio <= {RATIO_LIMIT}. "
             f"Strengths exact at So fractional bits (docs/general.md §3). \"exact "
             f"constants\": the systems whose every ramp is exact at M (widths of a power of "
             f"two) and whose plan rounds nothing; the others' ramps have widths that are not "
             f"powers of two, so their slopes (constants of the system) are rounded at "
             f"M <= N + 4 bits (docs/general.md §4, \"What is left\").", "",
             "| systems of | systems | outputs | over 1 LSB | ratio > 1.05 | worst LSB | "
             "worst ratio |", "|---|---|---|---|---|---|---|"]
    for tn, v in s.items():
        lines.append(f"| {tn} | {v['systems']} | {v['outputs']} | {v['over_lsb']} | "
                     f"{v['over_ratio']} | {v['worst_lsb']:.4f} | {v['worst_ratio']:.4f} |")
    lines += ["", "The ten worst outputs by max LSB, then by ratio:", "",
              "| seed | t-norm | N | k | rules | defuzz | M | So | cf | exact | output | "
              "max LSB | ratio | pass |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def row(r):
        return (f"| {r['seed']} | {r['tnorm']} | {r['n']} | {r['k']} | {r['rules']} | "
                f"{r['defuzz']} | {r['m']} | {r['so']} | {r['cf']} | "
                f"{'yes' if r['exact'] else 'no'} | {r['output']} | "
                f"{r['max_lsb']:.4f} | {r['ratio']:.4f} | {'yes' if r['pass'] else 'NO'} |")
    worst = sorted(rows, key=lambda r: -r["max_lsb"])[:10]
    lines += [row(r) for r in worst]
    lines += ["", "| seed | t-norm | N | k | rules | defuzz | M | So | cf | exact | output | "
              "max LSB | ratio | pass |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    lines += [row(r) for r in sorted(rows, key=lambda r: -r["ratio"])[:10]]
    lines += ["", f"Produced by `python -m golden.general.accuracy --seeds {seeds[0]}.."
              f"{seeds[-1]} --report FILE` (`make accuracy-general`) in {seconds:.0f} s on "
              f"{_machine()}.", ""]
    return "\n".join(lines)


def _seeds(text: str) -> tuple:
    try:
        a, b = (int(v) for v in text.split(".."))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seeds must be A..B (integers), not {text!r}")
    if not 0 <= a <= b:
        raise argparse.ArgumentTypeError(f"--seeds must be A..B with 0 <= A <= B, not {text!r}")
    return tuple(range(a, b + 1))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m golden.general.accuracy",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=_seeds, default=_seeds("0..199"),
                    help="seed range A..B (default 0..199)")
    ap.add_argument("--report", default=None, help="write the Markdown report here")
    args = ap.parse_args(argv)
    start = time.time()
    rows = []
    for seed in args.seeds:
        for tn in TNORMS:
            rows += measure(seed, tn)
    text = report(rows, seeds=args.seeds, seconds=time.time() - start)
    if args.report:
        with open(args.report, "w") as fh:
            fh.write(text)
    print(text)
    # exit 1 when a system inside the goal's premise (every constant exact) misses it
    return 0 if all(r["pass"] for r in rows if r["exact"]) else 1


if __name__ == "__main__":
    sys.exit(main())
