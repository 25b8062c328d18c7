"""Command line of the generator: ``python -m hdl_gen``.

Subcommands:

- ``generate``: one design, ``DIR/<name>.v`` and ``DIR/<name>.json``; for tsfimm, fuzzypi and
  fuzzypi3 also the FuseSoC core ``DIR/<name>.core`` and its testbench ``DIR/<name>_tb.v``
  (:mod:`hdl_gen.fusesoc`);
- ``verilog-all``: the paper's configurations into ``rtl_out/`` (``--check`` only compares);
- ``lint``: ``verilator --lint-only -Wall`` with the documented waivers on one design;
- ``import FILE -o SPEC.toml [--n N --t T]``: a MATLAB ``.fis`` or fuzzylite ``.fll`` file as a
  v2 spec (:mod:`golden.general.importers`);
- ``regmap --for DESIGN.json (--spec NEW.toml | --fis NEW.fis | --fll NEW.fll) [-o IMAGE.json]``:
  the AXI4-Lite image that loads a controller into a retunable core
  (:func:`hdl_gen.tunable.image_for`, docs/tunable.md).

Bad parameters give a one-line error naming the parameter and its allowed range, exit code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from golden.spec import N_RANGE, T_RANGE

__all__ = ["main", "parser", "build_from_args", "write_paper_configs", "stale_paper_configs",
           "import_to_toml"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # one line, no usage block
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m hdl_gen``."""
    p = _Parser(prog="python -m hdl_gen",
                description="Generate Verilog for the TS-FIM and Fuzzy-PI hardware.")
    p.add_argument("--version", action="version", version=f"hdl_gen {_version()}")
    sub = p.add_subparsers(dest="command", required=False, parser_class=_Parser,
                           metavar="COMMAND")

    g = sub.add_parser("generate", help="generate one design",
                       description="Write DIR/<name>.v and DIR/<name>.json for one design "
                                   "(and, for tsfimm/fuzzypi/fuzzypi3, the FuseSoC core "
                                   "DIR/<name>.core with its testbench DIR/<name>_tb.v).")
    _design_args(g)
    g.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")

    a = sub.add_parser("verilog-all", help="regenerate rtl_out/ for the paper's configurations",
                       description="TS-FIMM both variants at (N, T) = (8, 4) and (16, 10); "
                                   "Fuzzy-PI both variants at N = 8, 16 and T = 10.")
    a.add_argument("-o", "--out", default="rtl_out", metavar="DIR",
                   help="output directory (default: rtl_out)")
    a.add_argument("--check", action="store_true",
                   help="only compare: exit 1 and list the files that are stale or missing")

    im = sub.add_parser("import", help="a .fis or .fll file -> a v2 spec (TOML)",
                        description="Read a MATLAB .fis or fuzzylite .fll Takagi-Sugeno system "
                                    "and write it as a v2 spec (version = 2) that a user can "
                                    "read and edit, with its breakpoints rounded to the "
                                    "2^-T grid of the hardware (a warning states the largest "
                                    "change).")
    im.add_argument("file", metavar="FILE", help="the .fis or .fll file")
    im.add_argument("-o", "--out", required=True, metavar="SPEC.toml",
                    help="the v2 spec to write ('-' for stdout)")
    im.add_argument("--format", choices=("fis", "fll"), default=None,
                    help="the file's format (default: from its suffix)")
    im.add_argument("--n", type=int, default=None,
                    help=f"fractional bits N, {N_RANGE[0]}..{N_RANGE[1]} (default 12)")
    im.add_argument("--t", type=int, default=None,
                    help=f"fractional bits T, {T_RANGE[0]}..{T_RANGE[1]} (default 8)")

    rm = sub.add_parser("regmap", help="the AXI4-Lite image that loads a controller into a "
                                       "retunable core",
                        description="Write {\"writes\": [{\"addr\", \"data\"}, ...]} (data "
                                    "unsigned 32-bit words in map order, the commit last) "
                                    "that loads the controller of --spec/--fis/--fll into the "
                                    "retunable core DESIGN.json (--tunable consequents), "
                                    "quantised in the core's formats at its N and T "
                                    "(docs/tunable.md); a controller of another structure or "
                                    "a value the fields cannot hold is refused.")
    rm.add_argument("--for", dest="for_design", required=True, metavar="DESIGN.json",
                    help="the retunable core's JSON sidecar")
    src = rm.add_mutually_exclusive_group(required=True)
    src.add_argument("--spec", metavar="NEW.toml", help="the new controller (v1 or v2 spec)")
    src.add_argument("--fis", metavar="NEW.fis", help="the new controller, a MATLAB .fis file")
    src.add_argument("--fll", metavar="NEW.fll", help="the new controller, a fuzzylite .fll file")
    rm.add_argument("-o", "--out", default="-", metavar="IMAGE.json",
                    help="the image to write ('-' for stdout, the default)")

    li = sub.add_parser("lint", help="lint one design with verilator -Wall and the waivers",
                        description="Run verilator --lint-only -Wall (waivers of "
                                    "hdl_gen.lint.VERILATOR_WAIVERS) on one design.")
    _design_args(li)
    return p


def _command_list(p) -> str:
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return "\n".join(f"  {c.dest:<12}  {c.help}" for c in sub._choices_actions)


def _version():
    from . import __version__
    return __version__


def _design_args(p):
    from .options import add_generator_args

    add_generator_args(p, design_default="tsfimm")


def build_from_args(args):
    """The :class:`hdl_gen.generate.Generated` that ``generate`` writes for parsed arguments."""
    from .generate import REGISTRY, build
    from .options import generator_kwargs

    kw = generator_kwargs(args)
    design = kw.pop("design")
    entry = REGISTRY[design]
    flags = {"width": "--width", "frac_bits": "--frac", "n": "--n", "t": "--t",
             "spec": "--spec", "stages": "--stages", "arch": "--arch", "channels": "--channels"}
    for key, flag in flags.items():
        if key in kw and key not in entry.options:
            raise ValueError(f"{flag} does not apply to --design {design}")
    if "arch" in entry.options:     # a controller: its resolutions from --n/--t or the spec
        for key, rng in (("n", N_RANGE), ("t", T_RANGE)):
            if key not in kw and "spec" not in kw:
                raise ValueError(f"--{key} is required (an integer in [{rng[0]}, {rng[1]}]) "
                                 f"or give --spec FILE")
    return build(design, kw.pop("arch", None), **kw)


def import_to_toml(path, kind=None, *, n=None, t=None) -> str:
    """The v2 spec text of a ``.fis``/``.fll`` file, as the hardware computes it (breakpoints
    rounded to the 2^-T grid); checked to load back to the same system."""
    from golden.general.importers import FORMATS, load_imported
    from golden.general.spec_toml import loads_system, to_toml

    if kind is None:
        kind = Path(path).suffix.lower().lstrip(".")
        if kind not in FORMATS:
            raise ValueError(f"{path}: cannot tell the format from the suffix; give --format "
                             f"{' or '.join(FORMATS)}")
    import warnings

    from golden.spec import SpecWarning

    system = load_imported(path, kind, n=n, t=t, snap=True)
    text = to_toml(system)
    try:
        with warnings.catch_warnings():     # the import warned already (coverage)
            warnings.simplefilter("ignore", SpecWarning)
            back = loads_system(text, source=Path(path).name)
    except ValueError as exc:
        raise ValueError(f"{Path(path).name} imports, but not as a v2 spec: {exc}") from None
    if back != system:
        raise ValueError(f"{Path(path).name}: the v2 spec does not read back to the imported "
                         f"system")
    return text


def regmap_image(args) -> str:
    """The JSON text of ``python -m hdl_gen regmap`` (see its ``--help``)."""
    import json
    import warnings

    from golden.general.tunable import core_formats
    from golden.spec import SpecWarning

    from .tunable import image_for

    where = f"--for {args.for_design}"
    try:
        with open(args.for_design) as fh:
            meta = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{where}: cannot read the design's JSON ({exc})") from None
    fm = core_formats(meta, where)
    if args.spec is not None:
        from golden.general.convert import load_controller

        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always", SpecWarning)
            own = load_controller(args.spec).system
        for w in seen:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if (own.n, own.t) != (fm.n, fm.t):
            warnings.warn(f"{args.spec}: n = {own.n}, t = {own.t}; the core's N = {fm.n}, "
                          f"T = {fm.t} are used", SpecWarning, stacklevel=2)
        system = load_controller(args.spec, n=fm.n, t=fm.t).system
        if meta.get("design") == "fuzzypi3" and not (system.fuzzypi or {}).get("channels"):
            # the three joints as the generator makes them (each joint's torque limits)
            from .generate import _joint_sources, _joints_as_channels

            system = _joints_as_channels(_joint_sources(args.spec, fm.n, fm.t)).system
    else:
        from golden.general.importers import load_imported

        kind = "fis" if args.fis else "fll"
        system = load_imported(getattr(args, kind), kind, n=fm.n, t=fm.t, snap=True)
    return json.dumps(image_for(meta, system, where), indent=1) + "\n"


def _check_out_dir(out: Path) -> None:
    """A one-line ValueError when ``out`` cannot be (or become) a writable directory."""
    for parent in [out, *out.parents]:
        if parent.exists():
            if not parent.is_dir():
                what = "is a file" if parent == out else f"is below the file {parent}"
                raise ValueError(f"-o {out} {what}; give a directory")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise ValueError(f"-o {out}: {parent} is not writable (permission denied)")
            return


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


def _write_out(out: str, text: str) -> None:
    """``text`` to stdout (``-o -``) or into the file ``out`` (its path printed)."""
    if out == "-":
        sys.stdout.write(text)
        return
    try:
        Path(out).write_text(text)
    except OSError as exc:
        raise ValueError(f"-o {out}: cannot write ({exc.strerror or exc})") from None
    print(out)


def main(argv=None) -> int:
    """Entry point; returns the exit code."""
    p = parser()
    args = p.parse_args(argv)
    if args.command is None:
        print(f"{p.prog}: give a command:\n{_command_list(p)}\n"
              f"`{p.prog} COMMAND --help` shows its options.", file=sys.stderr)
        return 2
    from golden.spec import one_line_warnings

    one_line_warnings(p.prog)
    from . import progress

    try:
        if args.command in ("generate", "lint"):
            progress.enable(p.prog)     # a line per phase that takes more than a few seconds
        if args.command == "generate":
            from .fusesoc import write_core

            out = Path(args.out)
            _check_out_dir(out)
            gen = build_from_args(args)
            try:
                with progress.phase(f"writing {gen.name} and its testbench",
                                    is_large=progress.large(gen.meta["parameters"].get("rules"))):
                    paths = gen.write(out) + write_core(gen, out)
            except OSError as exc:
                raise ValueError(f"-o {args.out}: cannot write {exc.filename or out} "
                                 f"({exc.strerror or exc})") from None
            for path in paths:
                print(path)
        elif args.command == "verilog-all":
            if args.check:
                stale = stale_paper_configs(args.out)
                for name in stale:
                    print(f"stale: {Path(args.out) / name}")
                return 1 if stale else 0
            for path in write_paper_configs(args.out):
                print(path)
        elif args.command == "import":
            _write_out(args.out, import_to_toml(args.file, args.format, n=args.n, t=args.t))
        elif args.command == "regmap":
            _write_out(args.out, regmap_image(args))
        elif args.command == "lint":
            from .lint import lint_verilog

            gen = build_from_args(args)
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
    finally:
        progress.disable()
    return 0
