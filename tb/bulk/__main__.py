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
generated Verilog; the options still give the golden model and the ports. Its latency is
``--latency K`` when given, else the one the generator wrote into ``FILE``'s JSON sidecar
(``FILE`` with the suffix ``.json``, whose design, N, T and divider must then agree with the
options), else that of the options when they name the pipeline (``--arch``, ``--stages``,
``--fmax``); otherwise it is an error (a netlist's latency is not guessed).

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
    add_generator_args(ap, designs=_DESIGNS, design_default="tsfimm")
    how = ap.add_mutually_exclusive_group()
    how.add_argument("--samples", type=int, default=None,
                     help="valid samples of the random stream (default 100000)")
    how.add_argument("--exhaustive", action="store_true",
                     help="every (x0, x1) pair of a TS-FIMM: 2^(2N+2) samples (a general "
                          "system with k = 1 or 2 inputs: every input combination)")
    ap.add_argument("--seed", type=int, default=1,
                    help="stimulus seed, an integer >= 0 (default 1)")
    ap.add_argument("--gaps", action="store_true",
                    help="a seeded in_valid pattern with idle cycles between samples")
    ap.add_argument("--verilog", metavar="FILE", default=None,
                    help="simulate this Verilog file instead of the generated one")
    ap.add_argument("--top", metavar="NAME", default=None,
                    help="top module of --verilog")
    ap.add_argument("--latency", type=int, default=None, metavar="K",
                    help="with --verilog: clock cycles from a sample to its result, >= 1 "
                         "(default: the latency in the file's JSON sidecar)")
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


#: Parameters of a sidecar that must agree with the options (default when absent).
_SIDECAR_KEYS = (("design", None), ("n", None), ("t", None), ("divider", "binary32"),
                 ("spec", "paper"))


def _sidecar(path: Path):
    """The generator's meta data next to ``path`` (``<stem>.json``), or None when there is no
    such file or it is not the generator's (e.g. a Yosys JSON netlist)."""
    side = path.with_suffix(".json")
    if not side.is_file():
        return None
    try:
        meta = json.loads(side.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(meta, dict) or meta.get("generator") != "hdl_gen" \
            or not isinstance(meta.get("latency"), int) \
            or not isinstance(meta.get("parameters"), dict):
        return None
    return meta


def _netlist_latency(args, path: Path, meta: dict) -> int:
    """The latency of the ``--verilog`` netlist: ``--latency``, its sidecar's, or the options'
    when they name the pipeline; a one-line :class:`_Usage` otherwise or on a disagreement."""
    if args.latency is not None:
        return args.latency
    pipeline_given = any(getattr(args, k, None) is not None for k in ("arch", "stages", "fmax"))
    side = _sidecar(path)
    if side is None:
        if pipeline_given:
            return int(meta["latency"])
        raise _Usage(f"--verilog {args.verilog}: its latency is unknown (no generator sidecar "
                     f"{path.with_suffix('.json').name}); give --latency K or the --arch/"
                     f"--stages/--fmax it was generated with")
    name = path.with_suffix(".json").name
    ours, theirs = meta["parameters"], side["parameters"]
    for key, default in _SIDECAR_KEYS:
        if ours.get(key, default) != theirs.get(key, default):
            raise _Usage(f"--verilog {args.verilog}: its sidecar {name} has {key} = "
                         f"{theirs.get(key, default)}, the options {key} = "
                         f"{ours.get(key, default)}; give the options it was generated with")
    if pipeline_given and int(meta["latency"]) != side["latency"]:
        raise _Usage(f"--verilog {args.verilog}: its sidecar {name} has latency "
                     f"{side['latency']}, the options' design {meta['latency']}; give the "
                     f"options it was generated with (or --latency K)")
    return int(side["latency"])


def run(args, *, log=_err) -> tuple:
    """Run the check of parsed arguments; returns ``(record, mismatch_list)``."""
    from hdl_gen.generate import build as hdl_build
    from hdl_gen.options import generator_kwargs
    from tb.bulk.check import NOMINAL_RATE, check_stream, estimate_line
    from tb.bulk.golden_side import UnknownOption, golden_config
    from tb.bulk.stimulus import exhaustive_count
    from tb.bulk.verilated import build_library, ports_of

    try:
        kwargs = generator_kwargs(args)
    except (TypeError, ValueError, FileNotFoundError) as exc:
        raise _Usage(str(exc)) from None
    if (args.verilog is None) != (args.top is None):
        raise _Usage("--verilog and --top go together (the netlist and its top module)")
    if args.samples is not None and args.samples < 1:
        raise _Usage(f"--samples must be at least 1, not {args.samples}")
    if args.seed < 0:
        raise _Usage(f"--seed must be an integer >= 0, not {args.seed}")
    if args.latency is not None and args.verilog is None:
        raise _Usage("--latency is the latency of a --verilog netlist; give --verilog FILE "
                     "--top NAME, or leave --latency out (the generator's)")
    if args.latency is not None and args.latency < 1:
        raise _Usage(f"--latency must be an integer >= 1, not {args.latency}")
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
        latency = _netlist_latency(args, path, gen.meta)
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
