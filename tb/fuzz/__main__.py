"""``python -m tb.fuzz [--specs K] [--seed S] [--jobs J] [--report reports/fuzz.md]``.

Runs seeds S .. S + K - 1 (defaults: ``SPECS`` or 50 specs, ``FUZZ_SEED`` or 1000), prints
each seed and its counts, writes the Markdown report, exits 1 on any failure.
"""

import argparse
import os
import sys

from tb.fuzz.campaign import DEFAULT_SEED, MIN_RANDOM, timed_campaign, write_report


__all__ = ["main"]

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb.fuzz", description=__doc__.split("\n")[0])
    ap.add_argument("--specs", type=int, default=int(os.environ.get("SPECS", "50")),
                    help="number of random specs (default: $SPECS or 50)")
    ap.add_argument("--seed", type=int,
                    default=int(os.environ.get("FUZZ_SEED", str(DEFAULT_SEED))),
                    help=f"first seed (default: $FUZZ_SEED or {DEFAULT_SEED})")
    ap.add_argument("--jobs", type=int, default=2, help="specs built and run at once")
    ap.add_argument("--samples", type=int, default=MIN_RANDOM,
                    help=f"random samples per spec, at least {MIN_RANDOM}")
    ap.add_argument("--rules", choices=("all", "active"), default="all",
                    help="TS-FIMM rule set; active fuzzes random specs that satisfy its "
                         "precondition (default all)")
    ap.add_argument("--report", default=None,
                    help="Markdown report to write (default reports/fuzz.md, "
                         "reports/fuzz_active.md for --rules active)")
    args = ap.parse_args(argv)
    if args.specs < 1:
        ap.error(f"--specs must be at least 1, not {args.specs}")
    if args.samples < MIN_RANDOM:
        ap.error(f"--samples must be at least {MIN_RANDOM}, not {args.samples}")
    seeds = range(args.seed, args.seed + args.specs)
    print(f"fuzz: seeds {seeds.start} .. {seeds.stop - 1}", flush=True)
    records, seconds = timed_campaign(seeds, jobs=args.jobs, random_samples=args.samples,
                                      rules=args.rules)
    command = (f"python -m tb.fuzz --specs {args.specs} --seed {args.seed} "
               f"--samples {args.samples}" + ("" if args.rules == "all" else
                                              f" --rules {args.rules}"))
    report = args.report or ("reports/fuzz.md" if args.rules == "all" else
                             f"reports/fuzz_{args.rules}.md")
    path = write_report(records, report, command=command, seconds=seconds)
    bad = [r["seed"] for r in records if not r["ok"]]
    print(f"fuzz: {len(records)} specs, {len(records) - len(bad)} passed, "
          f"{sum(r['checked_valid'] for r in records)} valid outputs compared, "
          f"{sum(r['mismatches'] for r in records)} mismatches; report {path}", flush=True)
    if bad:
        print(f"fuzz: failing seeds {bad}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
