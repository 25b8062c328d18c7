"""``python -m tb.bulk``: check a top against the golden model at simulator speed.

::

    python -m tb.bulk --design tsfimm --arch pipeline --n 16 --t 10 --samples 1000000 --json
    python -m tb.bulk --design tsfimm --arch oneshot --n 8 --t 4 --exhaustive
    python -m tb.bulk --design fuzzypi3 --arch pipeline --n 16 --t 10 --samples 200000 --gaps
    python -m tb.bulk --design tsfimm --arch pipeline --n 8 --t 4 --verilog net.v --top my_top
    python -m tb.bulk --design tsfimm --spec specs/two_outputs.toml --arch pipeline --gaps

Every generator option of :mod:`hdl_gen.options` is accepted and passed to the generator and,
through :mod:`tb.bulk.golden_side`, to the golden model (an option the golden model does not
know is refused, exit 2). ``--verilog FILE --top NAME`` simulates that netlist instead of the
generated Verilog; the options still give the golden model, the ports and the latency.

Exit status: 0 when every cycle matched, 1 on any mismatch (the first ones are shown in plain
words on stderr), 2 on bad arguments. With ``--json``, stdout is exactly one line,
``{"samples", "cycles", "mismatches", "first_mismatch", "samples_per_s", "build_s"}``, whatever
the outcome; progress goes to stderr. ``samples_per_s`` is the valid samples divided by the
seconds of simulation and comparison (stimulus, simulator, golden model; the build excluded).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

__all__ = ["build_parser", "main", "run"]

_DESIGNS = ("tsfimm", "fuzzypi", "fuzzypi3")


class _Usage(Exception):
    """Bad input: one line, exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    from hdl_gen.options import add_generator_args

    ap = argparse.ArgumentParser(prog="python -m tb.bulk",
                                 description="bulk Verilator check of a generated (or given) "
                                             "top against the golden model")
    add_generator_args(ap, designs=_DESIGNS)
    how = ap.add_mutually_exclusive_group()
    how.add_argument("--samples", type=int, default=None,
                     help="valid samples of the random stream (default 100000)")
    how.add_argument("--exhaustive", action="store_true",
                     help="every (x0, x1) pair of a TS-FIMM: 2^(2N+2) samples (a general "
                          "system with k = 1 or 2 inputs: every input combination)")
    ap.add_argument("--seed", type=int, default=1, help="stimulus seed (default 1)")
    ap.add_argument("--gaps", action="store_true",
                    help="a seeded in_valid pattern with idle cycles between samples")
    ap.add_argument("--verilog", metavar="FILE", default=None,
                    help="simulate this Verilog file instead of the generated one")
    ap.add_argument("--top", metavar="NAME", default=None,
                    help="top module of --verilog")
    ap.add_argument("--jobs", type=int, default=None,
                    help="golden-model threads (default: CPU count; 0: in the main thread)")
    ap.add_argument("--json", action="store_true",
                    help="one line of JSON on stdout, messages on stderr")
    return ap


def _err(msg):
    print(msg, file=sys.stderr, flush=True)


def _module_ports(text: str, top: str):
    match = re.search(rf"\bmodule\s+{re.escape(top)}\s*(#\s*\(.*?\)\s*)?\((.*?)\)\s*;", text,
                      re.S)
    if match is None:
        return None
    body = re.sub(r"//[^\n]*|/\*.*?\*/", "", match.group(2), flags=re.S)
    names = re.findall(r"([A-Za-z_][A-Za-z0-9_$]*)\s*(?:,|$)", body.strip() + ",")
    return set(names)


def run(args, *, log=_err) -> tuple:
    """Run the check of parsed arguments; returns ``(record, mismatch_list)``."""
    from hdl_gen.generate import build as hdl_build
    from hdl_gen.options import generator_kwargs
    from tb.bulk.check import NOMINAL_RATE, check_stream, estimate_line
    from tb.bulk.golden_side import UnknownOption, golden_config
    from tb.bulk.stimulus import exhaustive_count
    from tb.bulk.verilated import build_library, ports_of

    kwargs = generator_kwargs(args)
    if (args.verilog is None) != (args.top is None):
        raise _Usage("--verilog and --top go together (the netlist and its top module)")
    if args.samples is not None and args.samples < 1:
        raise _Usage(f"--samples must be at least 1, not {args.samples}")
    if args.jobs is not None and args.jobs < 0:
        raise _Usage(f"--jobs must be 0 or more, not {args.jobs}")
    if args.exhaustive and kwargs["design"] != "tsfimm":
        raise _Usage("--exhaustive is for --design tsfimm (the controllers carry state)")
    try:
        gen = hdl_build(**kwargs)
    except (TypeError, ValueError) as exc:
        raise _Usage(f"generator: {exc}") from None
    try:
        cfg = golden_config(kwargs, gen.meta)
    except (UnknownOption, TypeError, ValueError) as exc:
        raise _Usage(f"golden model: {exc}") from None
    latency = int(gen.meta["latency"])
    inputs, outputs = ports_of(gen.meta)
    if args.exhaustive and len(inputs) > 2:
        raise _Usage(f"--exhaustive is for tops with one or two data inputs; this general "
                     f"system has k = {len(inputs)} (give --samples)")
    if args.verilog is not None:
        path = Path(args.verilog)
        if not path.is_file():
            raise _Usage(f"--verilog: no such file {args.verilog}")
        verilog, top = path.read_text(), args.top
        found = _module_ports(verilog, top)
        if found is None:
            raise _Usage(f"--top: {args.verilog} has no module {top!r}")
        wanted = {p["name"] for p in gen.meta["ports"]}
        if not wanted <= found:
            raise _Usage(f"--top: module {top} lacks the ports {sorted(wanted - found)} of "
                         f"{gen.name}")
    else:
        verilog, top = gen.verilog, gen.name
    samples = exhaustive_count(inputs) if args.exhaustive else (args.samples or 100_000)
    if samples >= 10 * NOMINAL_RATE:      # about 10 s or more: say so before the build
        log(f"{top}: " + estimate_line(samples, "exhaustive" if args.exhaustive else "random"))
    lib = build_library(verilog, top=top, inputs=inputs, outputs=outputs,
                        lint_waive_all=args.verilog is not None, log=log)
    log(f"{top}: {'built in %.1f s' % lib.build_seconds if lib.build_seconds else 'cached'}; "
        f"latency {latency}; {samples:,} {'exhaustive' if args.exhaustive else 'random'} "
        f"samples{' with gaps' if args.gaps else ''}, seed {args.seed}")
    res = check_stream(lib, cfg, latency=latency, samples=samples,
                       kind="exhaustive" if args.exhaustive else "random", seed=args.seed,
                       gaps=args.gaps, jobs=args.jobs, progress=log)
    record = {"samples": res.samples, "cycles": res.cycles, "mismatches": res.mismatches,
              "first_mismatch": res.first[0].as_dict() if res.first else None,
              "samples_per_s": round(res.samples_per_s, 1),
              "build_s": round(lib.build_seconds, 2)}
    log(f"{top}: {res.samples:,} samples in {res.cycles:,} cycles, {res.mismatches} "
        f"mismatching cycles; {res.seconds:.2f} s ({res.samples_per_s:,.0f} samples/s, "
        f"simulator thread {res.sim_seconds:.2f} s, CPU {res.cpu_seconds:.2f} s)")
    return record, res.first


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        record, first = run(args)
    except _Usage as exc:
        _err(f"python -m tb.bulk: error: {exc}")
        return 2
    except RuntimeError as exc:           # a Verilator build that failed
        _err(f"python -m tb.bulk: error: {exc}")
        if args.json:
            print(json.dumps({"samples": 0, "cycles": 0, "mismatches": None,
                              "first_mismatch": None, "samples_per_s": 0.0, "build_s": None,
                              }), flush=True)
        return 1
    if first:
        _err(f"MISMATCH: {record['mismatches']} cycle(s) differ from the golden model; "
             f"the first:")
        for m in first:
            _err("  " + m.describe())
    if args.json:
        print(json.dumps(record, sort_keys=False), flush=True)
    return 1 if record["mismatches"] else 0


if __name__ == "__main__":
    sys.exit(main())
