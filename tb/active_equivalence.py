"""``--rules active`` against ``--rules all``: the same output at every input pair, N = 8.

``python -m tb.active_equivalence [--report reports/active_equivalence.md]``

For each configuration (spec, architecture) both tops are generated, built with Verilator and
driven through the bulk harness (:mod:`tb.bulk`, ``kind="exhaustive"``) with every (x0, x1)
pair one per clock; each is compared on every cycle with the golden model (every rule). Both
equal to the golden model on every pair means they equal each other on every pair. Specs: the
paper's controller (T = 4 and 10), ``specs/example_5x3.toml`` and random specs that satisfy the
active-rule precondition (:func:`golden.general.random_system.random_active_grid_system`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

__all__ = ["CONFIGS", "compare", "main"]

#: (label, spec factory, arch, generator options) at N = 8. A factory gives the generator's
#: ``spec`` (None: the paper's controller) and its N, T.
CONFIGS = (
    ("paper T=4", lambda: _paper(4), "oneshot", {}),
    ("paper T=4", lambda: _paper(4), "pipeline",
     {"fmax": 100, "target": "ecp5", "divider": "fixed"}),
    ("random_active_grid_system(2)", lambda: _random(2), "oneshot", {"divider": "fixed"}),
    ("paper T=10", lambda: _paper(10), "pipeline", {"fmax": 100, "target": "ecp5"}),
    ("example_5x3 T=4", lambda: _example(), "oneshot", {}),
    ("random_active_grid_system(1)", lambda: _random(1), "pipeline", {"divider": "binary32"}),
)


def _paper(t):
    return None, 8, t


def _example():
    return str(Path(__file__).resolve().parent.parent / "specs" / "example_5x3.toml"), 8, 4


def _random(seed):
    from golden.general.random_system import random_active_grid_system

    system = random_active_grid_system(seed, n=8)
    return system, system.n, system.t


def compare(label, source, arch, options=None) -> dict:
    """Both rule sets of one configuration (``source``: a factory's ``(spec, n, t)``) on every
    pair (the bulk harness); a record of counts."""
    from hdl_gen.generate import build as hdl_build
    from tb.bulk.check import check_stream
    from tb.bulk.golden_side import golden_config
    from tb.bulk.stimulus import exhaustive_count
    from tb.bulk.verilated import build_library, ports_of

    spec, n, t = source
    options = dict(options or {})
    rec = {"config": label, "arch": arch, "n": n, "t": t,
           "options": " ".join(f"--{k} {v}" for k, v in options.items()) or "-"}
    for rules in ("all", "active"):
        kwargs = {"design": "tsfimm", "arch": arch, "spec": spec, "n": n, "t": t,
                  "rules": rules, **options}
        gen = hdl_build(**kwargs)
        inputs, outputs = ports_of(gen.meta)
        lib = build_library(gen.verilog, top=gen.name, inputs=inputs, outputs=outputs)
        t0 = time.perf_counter()
        res = check_stream(lib, golden_config(kwargs, gen.meta),
                           latency=int(gen.meta["latency"]), samples=exhaustive_count(inputs),
                           kind="exhaustive", seed=1, gaps=False)
        rec[f"{rules}_latency"] = gen.meta["latency"]
        rec[f"{rules}_name"] = gen.name
        rec[f"{rules}_checked"] = res.samples
        rec[f"{rules}_mismatches"] = res.mismatches
        rec[f"{rules}_seconds"] = round(time.perf_counter() - t0, 1)
    rec["pairs"] = 1 << (2 * (n + 1))
    rec["ok"] = (rec["all_checked"] == rec["active_checked"] == rec["pairs"]
                 and rec["all_mismatches"] == rec["active_mismatches"] == 0)
    return rec


def report_markdown(records, *, command, seconds) -> str:
    from tb.fuzz.campaign import tool_versions

    tools = tool_versions()
    lines = ["# `--rules active` against `--rules all`: every input pair at N = 8", "",
             "Both tops of each configuration are generated, built with Verilator and driven "
             "through the bulk harness (`tb.bulk`) with every (x0, x1) pair of [s9.8] x [s9.8] "
             "(262,144 pairs, one per clock); each is compared on every cycle with the golden "
             "model `golden.general.model.evaluate` (every rule), so where both match it on "
             "every pair they equal each other.", "",
             f"Command: `{command}`  ",
             f"Machine: {tools['machine']} (shared, loaded); {tools['verilator']}.  ",
             f"Wall time: {seconds / 60:.1f} min.", "",
             "| spec | arch | options | latency all / active | pairs | all: mismatches vs "
             "golden | active: mismatches vs golden | result |",
             "|---|---|---|---:|---:|---:|---:|---|"]
    for r in records:
        lines.append(f"| {r['config']} | {r['arch']} | {r['options']} | {r['all_latency']} / "
                     f"{r['active_latency']} | {r['pairs']} | {r['all_mismatches']} | "
                     f"{r['active_mismatches']} | "
                     f"{'equal' if r['ok'] else 'DIFFERENT'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb.active_equivalence",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--report", default="", help="write the Markdown report here (rewritten "
                                                  "after every configuration)")
    ap.add_argument("--only", default="", metavar="I,J",
                    help="run only these entries of CONFIGS (0-based indices)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    records = []
    chosen = ([CONFIGS[int(i)] for i in args.only.split(",") if i.strip()] if args.only
              else CONFIGS)
    for label, make, arch, options in chosen:
        records.append(compare(label, make(), arch, options))
        r = records[-1]
        print(f"{label} {arch} {r['options']}: {r['pairs']} pairs, mismatches "
              f"{r['all_mismatches']}/{r['active_mismatches']} -> "
              f"{'equal' if r['ok'] else 'DIFFERENT'}", flush=True)
        if args.report:
            path = Path(args.report)
            path.parent.mkdir(parents=True, exist_ok=True)
            command = ("python -m tb.active_equivalence --report " + args.report
                       + (f" --only {args.only}" if args.only else ""))
            path.write_text(report_markdown(records, command=command,
                                            seconds=time.perf_counter() - t0))
    return 0 if all(r["ok"] for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())
