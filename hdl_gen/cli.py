"""Command line of the generator: ``python -m hdl_gen``.

Subcommands:

- ``generate``: one design, ``DIR/<name>.v`` and ``DIR/<name>.json``;
- ``verilog-all``: the paper's configurations into ``rtl_out/`` (``--check`` only compares);
- ``lint``: ``verilator --lint-only -Wall`` with the documented waivers on one design.

Bad parameters give a one-line error naming the parameter and its allowed range, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from golden.spec import N_RANGE, T_RANGE

__all__ = ["main", "parser", "write_paper_configs", "stale_paper_configs"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # one line, no usage block
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m hdl_gen``."""
    from .generate import ARCHS, DESIGNS
    from .tsfimm import CUTS

    p = _Parser(prog="python -m hdl_gen",
                description="Generate Verilog for the TS-FIM and Fuzzy-PI hardware.")
    p.add_argument("--version", action="version", version=f"hdl_gen {_version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    g = sub.add_parser("generate", help="generate one design",
                       description="Write DIR/<name>.v and DIR/<name>.json for one design.")
    _design_args(g, DESIGNS, ARCHS, CUTS)
    g.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")

    a = sub.add_parser("verilog-all", help="regenerate rtl_out/ for the paper's configurations",
                       description="TS-FIMM both variants at (N, T) = (8, 4) and (16, 10); "
                                   "Fuzzy-PI both variants at N = 8, 16 and T = 10.")
    a.add_argument("-o", "--out", default="rtl_out", metavar="DIR",
                   help="output directory (default: rtl_out)")
    a.add_argument("--check", action="store_true",
                   help="only compare: exit 1 and list the files that are stale or missing")

    li = sub.add_parser("lint", help="lint one design with verilator -Wall and the waivers",
                        description="Run verilator --lint-only -Wall (waivers of "
                                    "hdl_gen.lint.VERILATOR_WAIVERS) on one design.")
    _design_args(li, DESIGNS, ARCHS, CUTS)
    return p


def _version():
    from . import __version__
    return __version__


def _design_args(p, designs, archs, cuts):
    p.add_argument("--design", required=True, choices=designs, help="design to generate")
    p.add_argument("--arch", choices=archs, default=None,
                   help="oneshot (latency 1) or pipeline (latency 4) for tsfimm/fuzzypi/"
                        "fuzzypi3 (default oneshot)")
    p.add_argument("--n", type=int, default=None,
                   help=f"fractional bits N of the signals, {N_RANGE[0]}..{N_RANGE[1]}")
    p.add_argument("--t", type=int, default=None,
                   help=f"fractional bits T of the MF constants, {T_RANGE[0]}..{T_RANGE[1]}")
    p.add_argument("--spec", default=None, metavar="FILE",
                   help="controller spec (TOML); default: the paper's controller")
    p.add_argument("--stages", default=None, metavar="CUTS",
                   help="explicit TS-FIMM register cuts, comma-separated, in order, from: "
                        + ",".join(cuts))
    p.add_argument("--width", type=int, default=None, help="fp2f: input width W")
    p.add_argument("--frac", type=int, default=None, help="fp2f: input fractional bits")


def _build(args):
    from .generate import build

    kw = {}
    if args.design == "fp2f":
        if args.width is not None:
            kw["width"] = args.width
        if args.frac is not None:
            kw["frac_bits"] = args.frac
    else:
        for name in ("width", "frac"):
            if getattr(args, name) is not None:
                raise ValueError(f"--{name} applies to --design fp2f only")
    if args.design in ("fp2f", "fdiv", "f2fp"):
        if args.design == "fdiv" and (args.n is not None or args.t is not None):
            raise ValueError("--n/--t do not apply to --design fdiv")
        if args.design == "f2fp" and args.t is not None:
            raise ValueError("--t does not apply to --design f2fp")
    else:
        for name, rng in (("n", N_RANGE), ("t", T_RANGE)):
            if getattr(args, name) is None and args.spec is None:
                raise ValueError(f"--{name} is required (an integer in [{rng[0]}, {rng[1]}])")
    stages = None
    if args.stages is not None:
        stages = tuple(s.strip() for s in args.stages.split(",") if s.strip())
    return build(args.design, args.arch, n=args.n, t=args.t, spec=args.spec, stages=stages, **kw)


def write_paper_configs(out) -> list:
    """Generate the paper's configurations into ``out``; return the written paths."""
    from .generate import build, paper_configs

    paths = []
    for design, arch, n, t in paper_configs():
        paths += build(design, arch, n=n, t=t).write(out)
    return paths


def stale_paper_configs(out) -> list:
    """Files of ``out`` that differ from a fresh generation (missing, changed or extra)."""
    from .generate import build, paper_configs

    out = Path(out)
    expected = {}
    for design, arch, n, t in paper_configs():
        g = build(design, arch, n=n, t=t)
        expected[f"{g.name}.v"] = g.verilog
        expected[f"{g.name}.json"] = g.meta_json
    stale = []
    for fname, text in sorted(expected.items()):
        path = out / fname
        if not path.exists() or path.read_text() != text:
            stale.append(fname)
    if out.is_dir():
        for path in sorted(out.iterdir()):
            if path.suffix in (".v", ".json") and path.name not in expected:
                stale.append(path.name)
    return stale


def main(argv=None) -> int:
    """Entry point; returns the exit code."""
    p = parser()
    args = p.parse_args(argv)
    try:
        if args.command == "generate":
            gen = _build(args)
            for path in gen.write(args.out):
                print(path)
        elif args.command == "verilog-all":
            if args.check:
                stale = stale_paper_configs(args.out)
                for name in stale:
                    print(f"stale: {Path(args.out) / name}")
                return 1 if stale else 0
            for path in write_paper_configs(args.out):
                print(path)
        elif args.command == "lint":
            from .lint import lint_verilog

            gen = _build(args)
            code, output = lint_verilog(gen.verilog, gen.name)
            sys.stdout.write(output)
            print(f"{gen.name}: verilator lint {'clean' if code == 0 else 'FAILED'}")
            return 0 if code == 0 else 1
    except (ValueError, TypeError) as exc:
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0
