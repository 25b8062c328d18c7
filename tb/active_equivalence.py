"""``--rules active`` against ``--rules all``: the same output at every input pair, N = 8.

``python -m tb.active_equivalence [--report reports/active_equivalence.md]``

For each configuration (spec, architecture) both tops are generated, built with Verilator and
driven with every (x0, x1) pair one per clock (:mod:`tb.cocotb_exhaustive`); each is compared
on every cycle with the golden model (every rule), and the two output streams are compared
with each other, value for value. Specs: the paper's controller (T = 4 and 10), ``specs/example_5x3.toml``
and random specs that satisfy the active-rule precondition
(:func:`golden.spec.random_active_spec`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["CONFIGS", "compare", "main"]

#: (label, spec factory, arch, generator options) at N = 8.
CONFIGS = (
    ("paper T=4", lambda: _paper(4), "oneshot", {}),
    ("paper T=4", lambda: _paper(4), "pipeline",
     {"fmax": 100, "target": "ecp5", "divider": "fixed"}),
    ("random_active_spec(2)", lambda: _random(2), "oneshot", {"divider": "fixed"}),
    ("paper T=10", lambda: _paper(10), "pipeline", {"fmax": 100, "target": "ecp5"}),
    ("example_5x3 T=4", lambda: _example(), "oneshot", {}),
    ("random_active_spec(1)", lambda: _random(1), "pipeline", {}),
)


def _paper(t):
    from golden.spec import paper_controller

    return paper_controller(n=8, t=t)


def _example():
    from golden.spec import load_spec

    return load_spec(Path(__file__).resolve().parent.parent / "specs" / "example_5x3.toml",
                     n=8, t=4)


def _random(seed):
    from golden.spec import random_active_spec

    return random_active_spec(seed, n=8)


def compare(label, spec, arch, options=None, *, sim="verilator") -> dict:
    """Both rule sets of one configuration on every pair; a record of counts."""
    from tb.launch import SIM_BUILD, build, config_name, generate, run

    options = dict(options or {})
    streams, rec = {}, {"config": label, "arch": arch, "n": spec.n, "t": spec.t, "sim": sim,
                        "options": " ".join(f"--{k} {v}" for k, v in options.items()) or "-"}
    for rules in ("all", "active"):
        design = generate("tsfimm", arch=arch, spec=spec, rules=rules, **options)
        rec[f"{rules}_latency"] = design.meta["latency"]
        build_dir = SIM_BUILD / config_name("tsfimm", sim=sim, arch=arch, n=spec.n, t=spec.t,
                                            tag=f"exh_{design.name}")
        build_dir.mkdir(parents=True, exist_ok=True)
        spec_path = build_dir / "spec.toml"
        spec_path.write_text(spec.to_toml())
        dump = build_dir / "vd.npy"
        handle = build(design, sim=sim, build_dir=build_dir)
        t0 = time.perf_counter()
        result = run(handle, test_module="tb.cocotb_exhaustive",
                     env={"TB_DESIGN": "tsfimm", "TB_ARCH": arch, "TB_N": spec.n,
                          "TB_T": spec.t, "TB_SPEC": str(spec_path), "TB_DUMP": str(dump)})
        rec[f"{rules}_name"] = design.name
        rec[f"{rules}_checked"] = result.total("checked_valid")
        rec[f"{rules}_mismatches"] = result.total("mismatches")
        rec[f"{rules}_seconds"] = round(time.perf_counter() - t0, 1)
        streams[rules] = np.load(dump)
    a, b = streams["all"], streams["active"]
    rec["pairs"] = int(a.size)
    rec["differ"] = int(np.count_nonzero(a != b)) if a.size == b.size else -1
    rec["ok"] = (a.size == b.size == (1 << (2 * (spec.n + 1))) and rec["differ"] == 0
                 and rec["all_mismatches"] == rec["active_mismatches"] == 0)
    return rec


def report_markdown(records, *, command, seconds) -> str:
    from tb.fuzz.campaign import tool_versions

    tools = tool_versions()
    lines = ["# `--rules active` against `--rules all`: every input pair at N = 8", "",
             "Both tops of each configuration are generated, built with Verilator and driven "
             "with every (x0, x1) pair of [s9.8] x [s9.8] (262,144 pairs, one per clock); each "
             "is compared on every cycle with the golden model "
             "`golden.general.model.evaluate` (every rule), "
             "and the two output streams with each other.", "",
             f"Command: `{command}`  ",
             f"Machine: {tools['machine']} (shared, loaded); {tools['verilator']}; cocotb "
             f"{tools['cocotb']}.  ", f"Wall time: {seconds / 60:.1f} min.", "",
             "| spec | arch | options | latency all / active | pairs | all: mismatches vs "
             "golden | active: mismatches vs golden | pairs where active != all | result |",
             "|---|---|---|---:|---:|---:|---:|---:|---|"]
    for r in records:
        lines.append(f"| {r['config']} | {r['arch']} | {r['options']} | {r['all_latency']} / "
                     f"{r['active_latency']} | {r['pairs']} | {r['all_mismatches']} | "
                     f"{r['active_mismatches']} | {r['differ']} | "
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
        print(f"{label} {arch} {r['options']}: {r['pairs']} pairs, {r['differ']} differ, mismatches "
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
