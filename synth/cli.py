"""Command line of ``python -m synth``: one synthesis run, one JSON object."""

import argparse
import hashlib
import json
import os
import sys
import tempfile
import time

from . import __version__
from .ecp5 import PLACER_TIMING_WEIGHT
from .netlist_check import DEFAULT_SAMPLES
from .source import DESIGNS, from_file, from_generator

__all__ = ["main", "build_parser", "run_one", "default_workdir", "verilog_sha", "meta_fields",
           "DEFAULT_SEEDS"]

#: ECP5: how many nextpnr seeds ``python -m synth`` tries, in turn, while the target clock is
#: missed (a met request costs one run). The deep pipelines' post-route Fmax moves by up to
#: 20 % from seed to seed (docs/deep_pipeline.md, "Seeds").
DEFAULT_SEEDS = 4


def verilog_sha(text):
    """Short SHA-256 of a Verilog text, so that a sweep can tell a stale row from a current one."""
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def default_workdir(top, target):
    """Per-run directory outside the source tree (``$SYNTH_WORKDIR`` or the system temp dir)."""
    root = os.environ.get("SYNTH_WORKDIR") or os.path.join(tempfile.gettempdir(), "synth_runs")
    return os.path.join(root, f"{top}_{target}")


def build_parser():
    """The argument parser of ``python -m synth``."""
    p = argparse.ArgumentParser(
        prog="python -m synth",
        description="Synthesise a generated TS-FIMM / Fuzzy-PI configuration (or any Verilog) "
                    "with Yosys for Virtex-6 (area + timing ESTIMATE) or with Yosys + nextpnr "
                    "for ECP5 (post-route Fmax).")
    from hdl_gen.timing import TARGETS

    p.add_argument("--target", required=True, choices=TARGETS,
                   help="flow (xc6v: Yosys + the timing estimate; ecp5: Yosys + nextpnr), and "
                        "the delay model the cuts of --fmax are placed for")
    from hdl_gen.options import add_generator_args

    # --target is this command's own (flow and delay model at once)
    add_generator_args(p, design_required=False, designs=DESIGNS, exclude=("target",))
    p.add_argument("--verilog", help="synthesise this Verilog file instead of generating")
    p.add_argument("--top", help="top module of --verilog")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--workdir", help="directory for tool files (default: temp dir)")
    p.add_argument("--timeout", type=float, default=3600.0,
                   help="limit per tool run in seconds (default 3600)")
    p.add_argument("--route-ps", type=int, default=None,
                   help="xc6v estimate: routing delay per net in ps (default: the model's)")
    p.add_argument("--no-timing", action="store_true", help="xc6v: skip the timing estimate")
    p.add_argument("--no-wrapper", action="store_true",
                   help="ecp5: do not add input registers (Fmax then omits input paths)")
    p.add_argument("--freq", type=float, default=None,
                   help="ecp5: nextpnr's target clock in MHz (default: --fmax, else 25)")
    p.add_argument("--seed", type=int, default=None,
                   help="ecp5: place and route with this nextpnr seed only")
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, metavar="K",
                   help="ecp5: place with the nextpnr seeds 1..K in turn without --tmg-ripup "
                        "until one meets the target clock; if none does, again with it, "
                        "aimed within reach of the runs before, and report the best run "
                        "(default %(default)s; the JSON's seed_runs lists each run; "
                        "synth/README.md)")
    p.add_argument("--no-tmg-ripup", action="store_true",
                   help="ecp5: without router2's timing-driven rip-up (--tmg-ripup)")
    p.add_argument("--placer-timing-weight", type=int, default=PLACER_TIMING_WEIGHT, metavar="W",
                   help="ecp5: the heap placer's timing weight (nextpnr's "
                        "--placer-heap-timingweight; default %(default)s, nextpnr's own 10)")
    p.add_argument("--clock-pin", default="auto", metavar="SITE",
                   help="ecp5: package pin of the clock, or none (left to the placer); default "
                        "auto: G2 (a primary clock input) with --fmax, none otherwise")
    p.add_argument("--router", default="router2", choices=("router1", "router2"))
    p.add_argument("--check-baseline", action="store_true",
                   help="compare with synth/baselines and exit 1 when out of tolerance")
    p.add_argument("--quiet", action="store_true",
                   help="no phase lines (generate, yosys, nextpnr placing/routing) on stderr")
    p.add_argument("--netlist-check", type=int, default=None, metavar="SAMPLES",
                   help="simulate the synthesised netlist (Yosys's cell models and ours, "
                        "Verilator) on SAMPLES random samples against the golden model; "
                        f"default {DEFAULT_SAMPLES:,} for a generated design, 0 turns it off "
                        "(the JSON key netlist_check is then null)")
    return p


def _generator_kwargs(args):
    """Keywords of ``hdl_gen.generate.build`` for the parsed ``args`` (the flow's --target is
    the generator's target only with --fmax)."""
    from hdl_gen.options import generator_kwargs

    kw = generator_kwargs(args)
    kw.pop("target", None)
    if kw.get("fmax") is not None:
        kw["target"] = args.target
    return kw


def _source(args):
    from . import tools

    if args.verilog:
        if not args.top:
            raise ValueError("--verilog needs --top NAME")
        if not os.path.isfile(args.verilog):
            raise ValueError(f"--verilog {args.verilog}: "
                             f"{'is a directory' if os.path.isdir(args.verilog) else 'no such file'}")
        src = from_file(args.verilog, top=args.top)
        if args.design and args.arch and args.n is not None and args.t is not None:
            src.config.update({"design": args.design, "arch": args.arch, "N": args.n,
                               "T": args.t})
        return src
    # --target is the flow here; it is the generator's target (delay model) only with --fmax
    kw = _generator_kwargs(args)
    if "design" not in kw:
        raise ValueError("missing --design (or give --verilog FILE --top NAME)")
    source = next((getattr(args, key) for key in ("spec", "fis", "fll")
                   if getattr(args, key, None)), None)
    tools.progress(f"generate {kw['design']}" + (f" from {source}" if source else ""))
    src = from_generator(**kw)
    tools.progress(f"generated {src.top} ({src.verilog.count(chr(10)):,} lines of Verilog)")
    return src


def _check_workdir(workdir):
    if os.path.exists(workdir) and not os.path.isdir(workdir):
        raise ValueError(f"--workdir {workdir} is a file, not a directory")
    try:
        os.makedirs(workdir, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--workdir {workdir}: cannot create it ({exc.strerror})") from None
    if not os.access(workdir, os.W_OK):
        raise ValueError(f"--workdir {workdir}: not writable")


def _rules(meta):
    """Number of rules from the generator's metadata (F0*F1), or None."""
    for d in (meta, meta.get("parameters", {}), meta.get("plan", {})):
        if d.get("rules") is not None:
            return int(d["rules"])
        for f0, f1 in (("f0", "f1"), ("F0", "F1")):
            if d.get(f0) is not None and d.get(f1) is not None:
                return int(d[f0]) * int(d[f1])
    return None


def _clock_pin(args):
    """The ECP5 clock pin of ``--clock-pin`` (auto: :data:`synth.ecp5.CLOCK_PIN` with --fmax)."""
    from .ecp5 import CLOCK_PIN

    pin = args.clock_pin
    if pin == "auto":
        return CLOCK_PIN if args.fmax is not None else None
    if pin == "none":
        return None
    if not pin.isalnum() or not pin[0].isalpha():
        raise ValueError(f"--clock-pin must be a package pin such as {CLOCK_PIN}, auto or none, "
                         f"not {pin!r}")
    return pin.upper()


def _plan_netlist_check(args, src):
    """The netlist check of this run (before any tool runs, so that an impossible one given
    explicitly is a one-line error at once): ``(NetlistCheck or None, reason skipped or None)``."""
    from .netlist_check import plan_check

    requested = args.netlist_check is not None
    generated = not args.verilog
    samples = args.netlist_check if requested else (DEFAULT_SAMPLES if generated else 0)
    kwargs = _generator_kwargs(args) if generated else None
    return plan_check(samples, kwargs=kwargs, meta=src.meta, requested=requested)


def _run_netlist_check(args, src, check, workdir, result):
    """Run the check on the netlist in ``workdir``; put ``netlist_check`` into ``result``.

    Returns the reason when the netlist cannot be simulated (a cell with no model) and the
    check was not asked for explicitly; raises ValueError when it was."""
    from . import tools
    from .netlist_check import NETLIST_FILE, check_netlist
    from .wrapper import WRAPPER_SUFFIX

    wrapped = args.target == "ecp5" and not args.no_wrapper
    top = src.top + WRAPPER_SUFFIX if wrapped else src.top
    # the timing wrapper registers every input: one cycle more from a sample to its result
    latency = int(src.meta["latency"]) + int(wrapped)
    try:
        result["netlist_check"] = check_netlist(
            check, netlist_path=os.path.join(workdir, NETLIST_FILE), top=top,
            target=args.target, latency=latency, input_delay=int(wrapped),
            log=tools.progress)
    except ValueError as exc:
        if args.netlist_check is not None:
            raise
        tools.progress(f"netlist check skipped: {exc}")
        return str(exc)
    return None


def meta_fields(meta):
    """The result's fields that come from the generator's metadata ``meta`` (the JSON written
    beside the Verilog; empty for a Verilog file of unknown origin: only ``rule_set``)."""
    meta = meta or {}
    out = {"rule_set": meta.get("parameters", {}).get("rule_set") or "all"}
    if not meta:
        return out
    out["latency"] = meta.get("latency")
    params = meta.get("parameters", {})
    # the option columns stay empty for the paper's configurations (the generator's
    # defaults: binary32, the preset cuts); a wtsum system has no divider
    deep = params.get("divider") not in (None, "binary32") or "fmax_mhz" in params
    out["divider"] = params.get("divider") if deep else None
    out["fmax_target_mhz"] = params.get("fmax_mhz")
    out["fmax_target_device"] = params.get("target")
    out["stages"] = list(meta.get("stages") or []) if deep else None
    if meta.get("placement"):
        out["placement"] = meta["placement"]
    out["rules"] = _rules(meta)
    if meta.get("generator"):
        out["generator"] = f"{meta['generator']} {meta.get('version', '')}".strip()
    # --channels C (fuzzypi, fuzzypi3): C controllers on one core, their state in
    # "lutram" or "bram" (docs/channels.md); one controller otherwise
    out["channels"] = int(meta.get("channels") or params.get("channels") or 1)
    out["state_memory"] = meta.get("state_memory")
    # --tunable: what the core's AXI4-Lite register bank retunes (docs/tunable.md)
    out["tunable"] = params.get("tunable") or "none"
    return out


def _seeds(args):
    """The nextpnr seeds to try: ``--seed S`` alone, else 1 .. ``--seeds K``."""
    if args.seed is not None:
        if args.seed < 0:
            raise ValueError(f"--seed must be an integer >= 0, not {args.seed}")
        return (args.seed,)
    if not 1 <= args.seeds <= 100:
        raise ValueError(f"--seeds must be an integer from 1 to 100, not {args.seeds}")
    return tuple(range(1, args.seeds + 1))


def run_one(args):
    """Run the flow chosen by the parsed ``args``; return the result dictionary."""
    from . import tools

    t0 = time.monotonic()
    if args.netlist_check is not None and args.netlist_check < 0:
        raise ValueError(f"--netlist-check must be an integer >= 0 (samples; 0 turns the check "
                         f"off), not {args.netlist_check}")
    if not 0 <= args.placer_timing_weight <= 1000:
        raise ValueError(f"--placer-timing-weight must be an integer from 0 to 1000, not "
                         f"{args.placer_timing_weight}")
    seeds = _seeds(args)
    if args.workdir:
        _check_workdir(args.workdir)
    src = _source(args)
    workdir = args.workdir or default_workdir(src.top, args.target)
    _check_workdir(workdir)
    check, skipped = _plan_netlist_check(args, src)
    if args.target == "xc6v":
        from .xc6v import run_xc6v
        result = run_xc6v(src, workdir=workdir, timeout_s=args.timeout,
                          timing=not args.no_timing)
        if args.route_ps is not None and not args.no_timing:
            from .v6_timing import estimate
            with open(os.path.join(workdir, "netlist.json")) as f:
                est = estimate(json.load(f), top=src.top, route_ps=args.route_ps)
            result.update(v6_estimate=est, v6_estimate_ns=est["period_ns"],
                          v6_estimate_mhz=est["fmax_mhz"])
        versions = {"yosys": tools.yosys_version()}
    else:
        from .ecp5 import run_ecp5
        freq = args.freq if args.freq is not None else (args.fmax or 25.0)
        result = run_ecp5(src, workdir=workdir, timeout_s=args.timeout, freq_mhz=freq,
                          seeds=seeds, router=args.router, wrapper=not args.no_wrapper,
                          clock_pin=_clock_pin(args), tmg_ripup=not args.no_tmg_ripup,
                          timing_weight=args.placer_timing_weight)
        versions = {"yosys": tools.yosys_version(), "nextpnr-ecp5": tools.nextpnr_ecp5_version()}
    result["verilog_sha"] = verilog_sha(src.verilog)
    result.update(meta_fields(src.meta))
    result["netlist_check"] = None
    if check is not None:
        skipped = _run_netlist_check(args, src, check, workdir, result)
    if skipped:
        result["netlist_check_skipped"] = skipped
    result["tool_versions"] = versions
    result["synth_version"] = __version__
    from golden.machine import cpu_model

    result["machine"] = f"{cpu_model()}, {os.cpu_count()} cores"
    result["workdir"] = workdir
    result["wall_s"] = round(time.monotonic() - t0, 1)
    return result


def _summary(r):
    if r["target"] == "xc6v":
        s = (f"{r['top']} on {r['device']} (Yosys mapping): NR={r['NR']} ({r['PNR']:.2f} %), "
             f"NLUT={r['NLUT']} ({r['PNLUT']:.2f} %), NMULT={r['NMULT']} ({r['PNMULT']:.2f} %), "
             f"CARRY4={r['CARRY4']}")
        if "v6_estimate_mhz" in r:
            s += (f"\n  Virtex-6 timing ESTIMATE: {r['v6_estimate_ns']} ns = "
                  f"{r['v6_estimate_mhz']} MHz ({r['v6_estimate']['model']})")
    else:
        s = (f"{r['top']} on {r['device']}: Fmax={r['fmax_mhz']} MHz post-route "
             f"(wrapper: {r['wrapper']}), LUT4={r['lut4']}, FF={r['ff']}, "
             f"MULT18X18D={r['mult18']}")
    nc = r.get("netlist_check")
    if nc:
        s += (f"\n  netlist check: {nc['samples']:,} samples, {nc['mismatches']} mismatching "
              f"cycles ({nc['wall_s']} s: Verilator build {nc['build_s']} s)")
    elif r.get("netlist_check_skipped"):
        s += f"\n  netlist check skipped: {r['netlist_check_skipped']}"
    return s + f"\n  {r['wall_s']} s wall, {r['tool_versions']}"


def main(argv=None):
    """Entry point of ``python -m synth``; returns the exit status."""
    from golden.spec import one_line_warnings

    from . import tools

    parser = build_parser()
    args = parser.parse_args(argv)
    one_line_warnings(parser.prog)
    tools.set_progress(None if args.quiet else tools.Progress(sys.stderr))
    try:
        result = run_one(args)
        tools.progress(f"done: {result.get('top', '')} on {args.target}")
    except (ValueError, TypeError, RuntimeError) as exc:
        parser.exit(2, f"python -m synth: error: {exc}\n")
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        parser.exit(2, f"python -m synth: error:{where}: {exc.strerror or exc}\n")
    finally:
        tools.set_progress(None)
    status = 0
    nc = result.get("netlist_check")
    if nc and nc["mismatches"]:
        status = 1
        print(f"python -m synth: NETLIST MISMATCH: {nc['mismatches']} of {nc['cycles']:,} cycles "
              f"of the {args.target} netlist differ from the golden model; the first: "
              f"{nc['first_mismatch']}", file=sys.stderr)
    if args.check_baseline:
        from .baseline import baseline_name, check_result
        try:
            report = check_result(result)
        except FileNotFoundError:
            parser.exit(2, f"python -m synth: error: no baseline {baseline_name(result)} in "
                           "synth/baselines (create it with python -m synth.baseline update)\n")
        result["baseline_check"] = report
        status = max(status, 0 if report["ok"] else 1)
    if args.json:
        json.dump(result, sys.stdout, sort_keys=True)
        sys.stdout.write("\n")
    else:
        print(_summary(result))
        if args.check_baseline:
            print(result["baseline_check"]["text"])
    return status
