"""Command line of the golden model: ``python -m golden {mse,eval,bench,robot}``.

- ``mse --n N --t T [--spec FILE] [--json]``: golden and ideal-quantiser MSE on the paper's grid;
  exit status 1 when the ratio exceeds the limit (``golden.mse.RATIO_LIMIT``).
- ``mse --table [--out-dir DIR] [--spec FILE]``: the whole table (reports/mse.md, mse.csv and
  the control-surface PNG).
- ``mse --random COUNT [--seed FIRST] [--report FILE]``: the ratio of COUNT random specs; exit
  status 1 when fewer than 95 % are within the limit (reports/accuracy.md).
- ``eval --n N --t T [--spec FILE] --in IN.csv --out OUT.csv``: the golden TS-FIM on the points
  of a CSV file (float columns ``x0,x1``); writes ``x0_int,x1_int,vd_int,vd``.
- ``eval|mse --spec V2.toml | --fis FILE | --fll FILE [--n N --t T]``: a general system
  (docs/general.md §4): ``eval`` reads CSV columns named after its inputs in physical units and
  writes ``<input>_int`` per input and ``<output>_int,<output>`` per output
  (:mod:`golden.general.csv_eval`); ``mse`` gives per output the golden and ideal-quantiser MSE
  against float64 and the error in output LSBs (:mod:`golden.general.mse`).
- ``bench``: samples per second of the golden model.
- ``robot --n 12 14 16 [--duration 10] [--float] [--json] [--report]``: the closed loop of the
  Omni-class arm (docs/spec.md §6), final/RMS errors and overshoot per joint and segment.

Bad parameters (N, T, spec fields, file contents) print one ``error:`` line and exit with
status 2.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

__all__ = ["main", "build_parser"]

PROG = "python -m golden"


from .errors import CLIError  # noqa: E402 (one home for the command lines' user error)


def _general_system(args):
    """The FuzzySystem of --fis/--fll (the file's exact values) or of a v2 --spec; None for a
    v1 controller."""
    kind = "fis" if getattr(args, "fis", None) else "fll" if getattr(args, "fll", None) else None
    try:
        if kind is not None:
            if args.spec is not None:
                raise CLIError(f"--spec and --{kind} do not go together (give one)")
            from .general.importers import load_imported

            return load_imported(getattr(args, kind), kind, n=args.n, t=args.t)
        if args.spec is not None:
            from .general.spec_toml import is_v2, load_system

            if is_v2(args.spec):
                return load_system(args.spec, n=args.n, t=args.t)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc)) from None
    return None


def _check_rules(plan, args):
    """``--rules active``: the active-rule precondition of ``plan`` (a one-line error when it
    fails); the golden model computes every rule either way (the same values)."""
    if args.rules == "active":
        from .general.active import active_violation

        why = active_violation(plan)
        if why:
            raise CLIError(why)


def _general_plan(system, args):
    """The plan of a general system; an imported file's breakpoints are rounded to the grid
    (a warning states the largest change), the reference keeps the file's values."""
    from .general.model import divider_violation
    from .general.plan import make_general_plan

    imported = bool(getattr(args, "fis", None) or getattr(args, "fll", None))
    try:
        plan = make_general_plan(system, round_breakpoints=imported)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc)) from None
    if args.divider is None:
        args.divider = "fixed"
    why = divider_violation(plan, args.divider)
    if why:
        raise CLIError(f"--{why}")
    _check_rules(plan, args)
    return plan


def _spec(args):
    """The system of a v1 --spec file or of the paper's controller at --n, --t
    (:func:`golden.general.convert.load_controller`)."""
    from .general.convert import load_controller

    if args.spec is None and (args.n is None or args.t is None):
        raise CLIError("--n and --t are required (or a --spec file that sets n and t)")
    try:
        return load_controller(args.spec, n=args.n, t=args.t).system
    except (ValueError, TypeError) as exc:
        # the v1 loader's validation names the field and its allowed range
        raise CLIError(str(exc)) from None


def _cmd_mse(args):
    from . import mse

    if getattr(args, "for_design", None) is not None:
        # the controller in the formats of a retunable core (docs/tunable.md)
        system, plan, args.divider = _for_design(args)
        return _cmd_mse_general(args, system, plan)
    system = _general_system(args)
    if system is not None:
        return _cmd_mse_general(args, system)
    if args.divider is None:
        args.divider = "binary32"
    if args.random is not None:
        return _cmd_mse_random(args, mse)
    if args.table:
        if args.divider != "binary32":
            raise CLIError("--table sweeps the paper's binary32 divider; leave out --divider "
                           "or --table")
        if args.rules == "active":
            raise CLIError("--rules and --table do not go together (the table is of all rules)")
        if args.json:
            raise CLIError("--json and --table do not go together (the table goes to files)")
        if args.spec is not None:
            _spec(argparse.Namespace(spec=args.spec, n=8, t=4))   # validate before the sweep
        rows = mse.write_reports(args.out_dir, spec_file=args.spec)
        worst = max(rows, key=lambda r: r["ratio"])
        for r in rows:
            print(f"N={r['n']:2d} T={r['t']:2d}  golden {r['mse']:.4e}  ideal "
                  f"{r['ideal_mse']:.4e}  ratio {r['ratio']:.4f}")
        print(f"wrote {args.out_dir}/mse.md, mse.csv, surface_n8_t4.png; worst ratio "
              f"{worst['ratio']:.4f} (limit {mse.RATIO_LIMIT})")
        return 0 if all(r["pass"] for r in rows) else 1
    try:
        r = mse.mse_point(_spec(args), divider=args.divider, rules=args.rules or "all")
    except ValueError as exc:              # the active-rule precondition
        raise CLIError(str(exc)) from None
    if args.json:
        print(json.dumps(r, sort_keys=True))
    else:
        print(f"N={r['n']} T={r['t']} divider {r['divider']}: golden MSE {r['mse']:.4e}, "
              f"ideal-quantiser MSE "
              f"{r['ideal_mse']:.4e}, ratio {r['ratio']:.4f} "
              f"({'pass' if r['pass'] else 'FAIL'}, limit {mse.RATIO_LIMIT})")
    return 0 if r["pass"] else 1


def _cmd_mse_general(args, system, plan=None):
    from .general.mse import mse_system

    if args.table or args.random is not None:
        raise CLIError("--table and --random are for v1 specs; a general system (v2 --spec, "
                       "--fis, --fll) or a core (--for) gives one line per output")
    try:
        plan = _general_plan(system, args) if plan is None else plan
        r = mse_system(system, plan=plan, divider=args.divider)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    if args.json:
        print(json.dumps(r, sort_keys=True))
    else:
        for o in r["outputs"]:
            print(f"{r['name'] or 'system'} N={r['n']} T={r['t']} output {o['output']}: golden "
                  f"MSE {o['mse']:.4e}, ideal-quantiser MSE {o['ideal_mse']:.4e}, ratio "
                  f"{o['ratio']:.4f}; at the rounded inputs max {o['max_lsb']:.3f} LSB, RMS "
                  f"{o['rms_lsb']:.3f} LSB from float64 on {r['samples']:,} grid points "
                  f"({'pass' if o['pass'] else 'FAIL'}, limit {r['limit']})")
    return 0 if r["pass"] else 1


def _add_for(p, verb: str) -> None:
    """The ``--for DESIGN.json`` option of ``eval`` and ``mse``: ``verb`` the controller in the
    formats of a retunable core."""
    p.add_argument("--for", dest="for_design", default=None, metavar="DESIGN.json",
                   help=f"{verb} the controller of --spec/--fis/--fll (or the paper's) in the "
                        "formats of the retunable core DESIGN.json (generated with --tunable "
                        "consequents or all): what that core computes once loaded with it; N "
                        "and T are the core's; a controller of another structure is refused")


def _cmd_mse_random(args, mse):
    from pathlib import Path

    if (args.table or args.spec is not None or args.n is not None or args.t is not None
            or args.fis is not None or args.fll is not None):
        raise CLIError("--random draws its own specs: no --table, --spec, --fis, --fll, --n or "
                       "--t with it")
    if args.random < 1 or args.seed < 0:
        raise CLIError(f"--random must be >= 1 and --seed >= 0, not {args.random}, {args.seed}")
    rows = mse.random_specs(range(args.seed, args.seed + args.random))
    passed = sum(r["pass"] for r in rows)
    rate = passed / len(rows)
    if args.json:
        print(json.dumps({"seeds": [args.seed, args.seed + args.random - 1], "passed": passed,
                          "specs": len(rows), "rate": rate,
                          "worst": max(r["ratio"] for r in rows)}, sort_keys=True))
    else:
        for r in rows:
            if not r["pass"]:
                print(f"seed {r['seed']}: N={r['n']} T={r['t']} ratio {r['ratio']:.4f} FAIL")
        print(f"random specs, seeds {args.seed}..{args.seed + args.random - 1}: {passed} of "
              f"{len(rows)} within {mse.RATIO_LIMIT} ({rate:.1%}, target "
              f"{mse.RANDOM_PASS_RATE:.0%}); worst ratio {max(r['ratio'] for r in rows):.4f}")
    if args.report:
        try:
            Path(args.report).write_text(mse.random_report(rows))
        except OSError as exc:
            raise CLIError(f"cannot write --report {args.report}: {exc.strerror}") from None
    return 0 if rate >= mse.RANDOM_PASS_RATE else 1


#: Inputs of the eval workers, set before they are forked (so nothing large is pickled).
_EVAL_WORK = []


def _eval_piece(index):
    from .csv_io import parse_body, write_results
    from .general.model import evaluate_pair
    from .quantise import to_fixed

    spec, plan, layout, pieces, divider = _EVAL_WORK[0]
    body, first_line = pieces[index]
    x = parse_body(body, layout, first_line)
    outside = [int(np.count_nonzero((v < -1.0) | (v > 1.0))) for v in x]
    x0_int, x1_int = (to_fixed(v, plan.x) for v in x)
    vd = evaluate_pair(plan, x0_int, x1_int, divider=divider)
    sc = plan.outputs[0].scale
    if (sc.center, sc.scale) == (0.0, 1.0):
        return write_results(x0_int, x1_int, vd, spec.n, header=False), outside, x[0].size
    # consequents beyond [-1, 1): the output's scale is wider, vd its physical value
    from .csv_io import int_field, write_columns
    from .general.csv_eval import phys_decimal

    text = write_columns(("x0_int", "x1_int", "vd_int", "vd"),
                         [int_field(x0_int), int_field(x1_int), int_field(vd),
                          phys_decimal(vd, sc, spec.n)])
    return text.split(b"\n", 1)[1], outside, x[0].size


def _eval_bytes(spec, data, *, warn=None, jobs=None, divider: str = "binary32",
                rules: str = "all") -> bytes:
    from .csv_io import CSVError, extra_columns_warning, split_body, split_header
    from .general.plan import make_general_plan

    try:
        layout, body = split_header(data)
    except CSVError as exc:
        raise CLIError(str(exc)) from None
    message = extra_columns_warning(layout)
    if message and warn is not None:
        warn(message)
    try:
        plan = make_general_plan(spec)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc)) from None
    _check_rules(plan, argparse.Namespace(rules=rules))
    if jobs is None:
        jobs = 1        # two processes measured slower on the shared, loaded 2-core machine
    pieces = split_body(body, layout.first_line, max(1, jobs)) or [("", layout.first_line)]
    _EVAL_WORK[:] = [(spec, plan, layout, pieces, divider)]
    try:
        import threading

        # fork only from a single-threaded process (forking threads can deadlock)
        if jobs > 1 and len(pieces) > 1 and threading.active_count() == 1:
            import multiprocessing

            # fork: the workers inherit the text and the plan; each parses, evaluates and
            # formats its share of the lines, in order
            with multiprocessing.get_context("fork").Pool(len(pieces)) as pool:
                parts = list(pool.imap(_eval_piece, range(len(pieces))))
        else:
            parts = [_eval_piece(j) for j in range(len(pieces))]
    except CSVError as exc:
        raise CLIError(str(exc)) from None
    finally:
        _EVAL_WORK.clear()
    if warn is not None:
        outside = [sum(p[1][i] for p in parts) for i in (0, 1)]
        rows = sum(p[2] for p in parts)
        if sum(outside):
            q = plan.x
            where = ", ".join(f"x{i}: {k:,}" for i, k in enumerate(outside) if k)
            warn(f"{sum(outside):,} of {2 * rows:,} inputs ({where}) were outside [-1, 1] "
                 f"and were clamped to [{q.min_value:g}, {q.max_value!r}] ({q.paper_name})")
    return b"x0_int,x1_int,vd_int,vd\n" + b"".join(p[0] for p in parts)


def _for_design(args):
    """``eval --for DESIGN.json``: ``(system, plan, divider)`` of the controller given by
    --spec/--fis/--fll (or the paper's) in the formats of the retunable core DESIGN.json
    (golden.general.tunable); a controller of another structure is a one-line error."""
    from .general.tunable import core_formats, core_plan

    try:
        with open(args.for_design) as fh:
            meta = json.load(fh)
    except (OSError, ValueError) as exc:
        raise CLIError(f"--for {args.for_design}: cannot read the design's JSON ({exc})") \
            from None
    where = f"--for {args.for_design}"
    try:
        fm = core_formats(meta, where)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    for key, v in (("n", fm.n), ("t", fm.t)):
        if getattr(args, key) not in (None, v):
            raise CLIError(f"--{key} {getattr(args, key)}: the core {args.for_design} is "
                           f"{key.upper()} = {v} (leave --{key} out)")
    kind = "fis" if args.fis else "fll" if args.fll else None
    try:
        if kind is not None:
            if args.spec is not None:
                raise CLIError(f"--spec and --{kind} do not go together (give one)")
            from .general.importers import load_imported

            system = load_imported(getattr(args, kind), kind, n=fm.n, t=fm.t, snap=True)
        else:
            from .general.convert import load_controller

            system = load_controller(args.spec, n=fm.n, t=fm.t).system
        plan = core_plan(meta, system, where)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc)) from None
    divider = (meta.get("parameters") or {}).get("divider") \
        or (meta.get("general") or {}).get("divider") or "fixed"
    if args.divider not in (None, divider):
        raise CLIError(f"--divider {args.divider}: the core {args.for_design} divides with "
                       f"{divider} (leave --divider out)")
    # --rules: both rule sets compute the same outputs (docs/numerics.md §5)
    _check_rules(plan, args)
    return system, plan, divider


def _cmd_eval(args):
    if getattr(args, "for_design", None) is not None:
        system, plan, args.divider = _for_design(args)
    else:
        system = _general_system(args)
    if getattr(args, "for_design", None) is not None:
        pass
    elif system is None:
        spec = _spec(args)
        if args.divider is None:
            args.divider = "binary32"
    else:
        plan = _general_plan(system, args)
    try:
        if args.input == "-":
            data = sys.stdin.buffer.read()
        else:
            with open(args.input, "rb") as fh:
                data = fh.read()
    except OSError as exc:
        raise CLIError(f"cannot read --in {args.input}: {exc.strerror}") from None

    def warn(line):
        print(f"{PROG}: warning: {line}", file=sys.stderr)

    if args.jobs is not None and args.jobs < 1:
        raise CLIError(f"--jobs must be a positive integer, not {args.jobs}")
    if system is not None:
        from .csv_io import CSVError
        from .general.csv_eval import eval_system_csv

        try:
            result = eval_system_csv(system, data, plan=plan, warn=warn,
                                     divider=args.divider)
        except (CSVError, ValueError) as exc:
            raise CLIError(str(exc)) from None
    else:
        result = _eval_bytes(spec, data, warn=warn, jobs=args.jobs, divider=args.divider,
                             rules=args.rules or "all")
    if args.output == "-":
        sys.stdout.flush()
        sys.stdout.buffer.write(result)
        sys.stdout.buffer.flush()
    else:
        try:
            with open(args.output, "wb") as fh:
                fh.write(result)
        except OSError as exc:
            raise CLIError(f"cannot write --out {args.output}: {exc.strerror}") from None
    return 0


def _cmd_bench(args):
    from . import bench

    return bench.main(["--n", str(args.n), "--t", str(args.t), "--random", str(args.random)])


#: The options of ``mse`` and ``eval`` that mean what they mean to the generator: read from its
#: table (hdl_gen.options) so that the two command lines cannot drift apart.
SHARED_OPTIONS = ("n", "t", "spec", "fis", "fll", "divider", "rules")


def _add_spec_args(p, required):
    from hdl_gen.options import add_generator_args, option_names

    n_t = "; required unless --spec sets it (or for --fis/--fll, default 12, 8)"
    add_generator_args(
        p, exclude=[d for d in option_names() if d not in SHARED_OPTIONS],
        helps={
            # differ on purpose: --n/--t have no default for the paper's controller here (the
            # generator's default design has one; an MSE or eval names its resolution)
            **({"n": "fractional bits N of the signals (4..20)" + n_t,
                "t": "fractional bits T of the MF constants (2..12)" + n_t} if required else {}),
            # differs on purpose: the golden model evaluates a system, it builds no design
            "spec": "spec (TOML): v1 (the paper's controller format) or v2 (version = 2, a "
                    "general system, docs/general.md), both evaluated by the one golden model "
                    "(golden.general.model); default the paper's controller (docs/spec.md §3)",
        })


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m golden``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description="Bit-exact golden model of the TS-FIM / Fuzzy-PI controller.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("mse", help="MSE against float64 on the paper's 100 x 100 grid",
                       description="Golden-model and ideal-quantiser MSE against the float64 "
                                   "reference on the 100 x 100 grid of paper §6.1 (docs/spec.md §4).")
    _add_spec_args(p, required=True)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (mse, ideal_mse, ratio, ...)")
    p.add_argument("--table", action="store_true",
                   help="the whole sweep N in {8..16} x T in {4..10}: write mse.md, mse.csv "
                        "and surface_n8_t4.png into --out-dir; exit 1 if any ratio > 1.05")
    p.add_argument("--out-dir", default="reports", metavar="DIR",
                   help="directory of the --table reports (default: reports)")
    p.add_argument("--random", type=int, default=None, metavar="COUNT",
                   help="instead: COUNT random specs "
                        "(golden.general.random_system.random_grid_system) from --seed; "
                        "exit 1 if fewer than 95%% are within the limit")
    p.add_argument("--seed", type=int, default=1000, help="first seed of --random (default 1000)")
    p.add_argument("--report", default=None, metavar="FILE",
                   help="with --random: write a Markdown summary to FILE")
    _add_for(p, "measure")
    p.set_defaults(func=_cmd_mse)

    p = sub.add_parser("eval", help="evaluate the golden TS-FIM on the points of a CSV file",
                       description="Round the float points of IN (columns x0,x1) to [sV.N] "
                                   "and write x0_int,x1_int,vd_int,vd per row to OUT.")
    _add_spec_args(p, required=True)
    p.add_argument("--in", dest="input", required=True, metavar="IN.csv",
                   help="input CSV with float columns x0,x1 ('-' for stdin)")
    p.add_argument("--out", dest="output", required=True, metavar="OUT.csv",
                   help="output CSV ('-' for stdout)")
    p.add_argument("--jobs", type=int, default=None, metavar="J",
                   help="processes that parse, evaluate and write a share of the rows each "
                        "(default 1)")
    _add_for(p, "evaluate")
    p.set_defaults(func=_cmd_eval)

    p = sub.add_parser("bench", help="samples per second of the golden model",
                       description="Samples per second of golden.general.model.evaluate on "
                                   "the MSE grid and on random samples.")
    p.add_argument("--n", type=int, default=12, help="N (default 12)")
    p.add_argument("--t", type=int, default=8, help="T (default 8)")
    p.add_argument("--random", type=int, default=1_000_000, metavar="S",
                   help="random samples (default 1000000)")
    p.set_defaults(func=_cmd_bench)
    from .robot import add_robot_parser

    add_robot_parser(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    from .spec import one_line_warnings

    parser = build_parser()
    args = parser.parse_args(argv)
    one_line_warnings(PROG)
    try:
        return args.func(args)
    except (CLIError, FileNotFoundError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
