"""``python -m tb.fuzz [--specs K] [--seed S] [--jobs J] [--samples R] [--sim SIM] [--report FILE]``.

Runs seeds S .. S + K - 1 (defaults: ``SPECS`` or 50 seeds, ``FUZZ_SEED`` or 1000), each one
random configuration of :func:`tb.fuzz.campaign.fuzz_case` (a random general system, some with
smooth MFs, or a random v1 spec, and every generator option drawn), prints each seed and its
counts, writes the Markdown report (default ``reports/fuzz.md``), exits 1 on any failure and 2,
with one line, on a bad value. ``--seed S --specs 1`` reproduces seed S.
"""

import argparse
import os
import sys

from tb.fuzz.campaign import DEFAULT_SEED, MIN_RANDOM

__all__ = ["main", "parser"]

PROG = "python -m tb.fuzz"


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _env_int(name, default):
    text = os.environ.get(name, "").strip()
    try:
        return int(text) if text else default
    except ValueError:
        return text          # argparse's type=int names the bad value in one line


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m tb.fuzz``."""
    from tb.launch import SIMULATORS

    ap = _Parser(prog=PROG, description=__doc__.split("\n")[0])
    ap.add_argument("--specs", type=int, default=_env_int("SPECS", 50),
                    help="number of seeds (default: $SPECS or 50)")
    ap.add_argument("--seed", type=int, default=_env_int("FUZZ_SEED", DEFAULT_SEED),
                    help=f"first seed, >= 0 (default: $FUZZ_SEED or {DEFAULT_SEED})")
    ap.add_argument("--jobs", type=int, default=1,
                    help="seeds built and run at once (default 1)")
    ap.add_argument("--samples", type=int, default=MIN_RANDOM,
                    help=f"random samples one per clock per seed, at least {MIN_RANDOM} "
                         f"(default {MIN_RANDOM})")
    ap.add_argument("--sim", choices=SIMULATORS, default="verilator",
                    help="simulator (default verilator)")
    ap.add_argument("--report", default="reports/fuzz.md",
                    help="Markdown report to write (default reports/fuzz.md)")
    return ap


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    for flag, value, low in (("--specs", args.specs, 1), ("--seed", args.seed, 0),
                             ("--jobs", args.jobs, 1), ("--samples", args.samples, MIN_RANDOM)):
        if not isinstance(value, int):
            ap.error(f"argument {flag}: invalid int value: {value!r}")
        if value < low:
            ap.error(f"{flag} must be at least {low}, not {value}")
    from tb.fuzz.campaign import timed_campaign, write_report

    seeds = range(args.seed, args.seed + args.specs)
    print(f"fuzz: seeds {seeds.start} .. {seeds.stop - 1}", flush=True)
    records, seconds = timed_campaign(seeds, jobs=args.jobs, random_samples=args.samples,
                                      sim=args.sim)
    command = (f"{PROG} --specs {args.specs} --seed {args.seed} --samples {args.samples}"
               + ("" if args.sim == "verilator" else f" --sim {args.sim}"))
    path = write_report(records, args.report, command=command, seconds=seconds)
    bad = [r["seed"] for r in records if not r["ok"]]
    print(f"fuzz: {len(records)} seeds, {len(records) - len(bad)} passed, "
          f"{sum(r['checked_valid'] for r in records)} valid outputs compared, "
          f"{sum(r['mismatches'] for r in records)} mismatches; report {path}", flush=True)
    if bad:
        print(f"fuzz: failing seeds {bad}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
