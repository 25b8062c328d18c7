"""The generator's options, declared once: every command line that builds a design reads them.

``python -m hdl_gen generate|lint``, ``python -m synth``, the bulk harness and the sweeps all
take the same design options. Each is one :class:`Option` entry of :data:`OPTIONS`: its flag,
its argparse arguments and the keyword of :func:`hdl_gen.generate.build` it fills. A command line
calls :func:`add_generator_args` to get them and :func:`generator_kwargs` to turn the parsed
arguments into the keywords of ``build``; a new generator option is one more entry here, and it
reaches every entry point at once.

``make`` reaches them through :func:`main`: ``python -m hdl_gen.options CMD ...`` runs ``CMD``
with one flag appended for each option whose make variable (the upper-case ``dest``: ``DESIGN``,
``ARCH``, ``N``, ``T``, ``SPEC``, ``FIS``, ``FLL``, ``STAGES``, ``NAME``, ...) is set and not
empty, so that ``make generate SPEC=my.toml NAME=ctl`` and any option added here work in every
make target without touching the Makefile.
"""

from __future__ import annotations

import argparse
import dataclasses
import re

from golden.spec import N_RANGE, T_RANGE

__all__ = ["Option", "OPTIONS", "add_generator_args", "generator_kwargs", "option_names",
           "make_variable", "argv_from_environment", "main"]


@dataclasses.dataclass(frozen=True)
class Option:
    """One generator option.

    Attributes
    ----------
    dest : str
        Attribute of the parsed arguments (and, unless ``keyword`` says otherwise, the keyword
        of :func:`hdl_gen.generate.build`).
    flags : tuple of str
        Command-line flags.
    kwargs : dict
        Further arguments of ``ArgumentParser.add_argument`` (type, choices, help, ...).
    keyword : str or None
        Keyword of ``build``, when it differs from ``dest``.
    convert : callable or None
        Applied to a given (non-None) value before it is passed to ``build``; with
        ``convert_args`` it is called as ``convert(value, args)`` (the other parsed arguments,
        e.g. ``--n``/``--t`` of an imported file).
    convert_args : bool
        See ``convert``.

    Options that fill the same ``build`` keyword (``--spec``, ``--fis``, ``--fll``) exclude
    each other.
    """

    dest: str
    flags: tuple
    kwargs: dict
    keyword: str | None = None
    convert: object = None
    convert_args: bool = False

    @property
    def build_keyword(self) -> str:
        return self.keyword or self.dest


def _cut_list(text):
    """``"in,mfm,out"`` -> ``("in", "mfm", "out")`` (an empty text is no cut)."""
    return tuple(s.strip() for s in text.split(",") if s.strip())


def _channels(text):
    """``--channels C``: an integer in :data:`hdl_gen.channels.CHANNELS_RANGE` (argparse type:
    anything else is the one-line usage error naming --channels and the range, exit 2)."""
    from .channels import CHANNELS_RANGE

    lo, hi = CHANNELS_RANGE
    try:
        value = int(text, 10)
    except (TypeError, ValueError):
        value = None
    if value is None or not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"must be an integer in {lo}..{hi} (the number of "
                                         f"controllers on one core), not {text!r}")
    return value


def _imported(kind):
    """``--fis``/``--fll``: the file as the FuzzySystem the hardware computes (breakpoints
    rounded to the 2^-T grid with a warning), at ``--n``/``--t`` (default the importer's)."""

    def load(value, args):
        from golden.general.importers import load_imported

        return load_imported(value, kind, n=getattr(args, "n", None),
                             t=getattr(args, "t", None), snap=True)

    return load


def _options():
    from .axis import INTERFACES
    from .generate import ARCHS, DESIGNS
    from .ipm import IPM_CUTS
    from .quotient import DIVIDERS
    from .timing import TARGETS
    from .fuzzypi import RULES

    return (
        Option("design", ("--design",), {"choices": DESIGNS, "help": "design to generate"}),
        Option("arch", ("--arch",), {
            "choices": ARCHS, "default": None,
            "help": "oneshot or pipeline for tsfimm/fuzzypi/fuzzypi3 (default oneshot)"}),
        Option("n", ("--n",), {
            "type": int, "default": None,
            "help": f"fractional bits N of the signals, {N_RANGE[0]}..{N_RANGE[1]} "
                    "(default: the spec's)"}),
        Option("t", ("--t",), {
            "type": int, "default": None,
            "help": f"fractional bits T of the MF constants, {T_RANGE[0]}..{T_RANGE[1]} "
                    "(default: the spec's)"}),
        Option("spec", ("--spec",), {
            "default": None, "metavar": "FILE",
            "help": "controller spec (TOML): a v1 file (the paper's two-input format) or a v2 "
                    "file (version = 2, a general system); default: the paper's controller. "
                    "fuzzypi/fuzzypi3 need two inputs, one output and the Fuzzy-PI gains ([pi] "
                    "in v1, [fuzzypi] in v2)"}),
        Option("fis", ("--fis",), {
            "default": None, "metavar": "FILE",
            "help": "instead of --spec: a MATLAB .fis file (Takagi-Sugeno) imported as a "
                    "general system (breakpoints rounded to the 2^-T grid with a warning; N, T "
                    "from --n/--t, default 12, 8)"},
               keyword="spec", convert=_imported("fis"), convert_args=True),
        Option("fll", ("--fll",), {
            "default": None, "metavar": "FILE",
            "help": "instead of --spec: a fuzzylite .fll file (Takagi-Sugeno) imported as a "
                    "general system (as --fis)"},
               keyword="spec", convert=_imported("fll"), convert_args=True),
        Option("stages", ("--stages",), {
            "default": None, "metavar": "CUTS",
            "help": "explicit register cuts, comma-separated, in order, from: in,mfm,om,wm,"
                    "sum,out (the coarse cuts), " + ",".join(IPM_CUTS) + " (Fuzzy-PI IPM, first), "
                    "mfm_1..mfm_K (MF steps),om_1..om_K (strength steps),wm_in,t1..tD-1 (adder "
                    "tree levels),fp2f_a,fp2f_z<k>,fp2f_l<k>,fp2f_g,fp2f,d1..d27,div,"
                    "f2fp_t,f2fp_h<k>,f2fp_s,f2fp_r (binary32) / fp2f_c,fp2f,d1..dK,div,sign "
                    "(fixed)"}, convert=_cut_list),
        Option("divider", ("--divider",), {
            "choices": DIVIDERS, "default": None,
            "help": "quotient of the TS-FIM's weighted average: binary32 (the paper's "
                    "FP2F/FDiv/F2FP, the default for the paper's controller and a v1 spec) or fixed (correctly rounded "
                    "integer division, the default for a v2 spec, --fis, --fll); binary32 "
                    "is refused for a wtsum system (it has no quotient)"}),
        Option("fmax", ("--fmax",), {
            "type": float, "default": None, "metavar": "MHZ",
            "help": "with --arch pipeline: place the register cuts for this clock (MHz) on "
                    "--target"}),
        Option("target", ("--target",), {
            "choices": TARGETS, "default": None,
            "help": "device whose delay model places the cuts for --fmax: "
                    + ", ".join(TARGETS)}),
        Option("rules", ("--rules",), {
            "choices": RULES, "default": None,
            "help": "all: every rule computed (default); active: only the rules that can "
                    "fire, 2^k cells for k inputs (needs at most two adjacent non-zero MFs per "
                    "input value and the full rule grid; same output bit for bit)"}),
        Option("channels", ("--channels",), {
            "type": _channels, "default": None, "metavar": "C",
            "help": "fuzzypi: C independent controllers time multiplexed on one core, 1..4096 "
                    "(default 1, the one-controller machine): ports in_ch and out_ch (ceil(log2 "
                    "C) bits) beside the samples and results, in_ready (0 for C cycles after "
                    "reset; with --interface axis: s_axis_tid, m_axis_tid, in_ready in "
                    "s_axis_tready); the state of each channel in LUT RAM (C <= 64) or block RAM; "
                    "default the spec's number of [[fuzzypi.channels]] entries (per-channel "
                    "kp, ki, vmin, vmax). fuzzypi3: 3, the three joints on one core (docs/channels.md)"}),
        Option("tunable", ("--tunable",), {
            "choices": ("none", "consequents", "all"), "default": None,
            "help": "none (default): every constant fixed in the Verilog; consequents: every "
                    "rule's consequent coefficients and weight in a register bank on an "
                    "AXI4-Lite slave (s_axil_*), rewritten and committed atomically while the "
                    "core runs, the formats the widest the structure allows (docs/tunable.md; "
                    "tsfimm, and the TS-FIM of fuzzypi/fuzzypi3, any --channels and --interface; "
                    "all: also the MFs' breakpoints, slopes, table samples and a Fuzzy-PI's kp, ki "
                    "(and on one channel vmin, vmax))"}),
        Option("interface", ("--interface",), {
            "choices": INTERFACES, "default": None,
            "help": "ports of tsfimm/fuzzypi/fuzzypi3 (any system, v2 and imported too): "
                    "flat (default: clk, rst, in_valid, out_valid) or axis (AXI4-Stream with "
                    "back-pressure, aclk, aresetn; s_axis_tdata x0..x{k-1}, m_axis_tdata the "
                    "outputs, each sign-extended to whole bytes, the first lowest)"}),
        Option("width", ("--width",), {"type": int, "default": None,
                                       "help": "fp2f: input width W"}),
        Option("frac", ("--frac",), {"type": int, "default": None,
                                     "help": "fp2f: input fractional bits"},
               keyword="frac_bits"),
        Option("name", ("--name",), {
            "default": None, "metavar": "NAME",
            "help": "top-level module name and file stem (a Verilog identifier); default: "
                    "<design>_<arch>_n<N>_t<T>, plus _s<hash of the spec> for a spec other "
                    "than the paper's (changes with every retuned constant)"}),
    )


class _Lazy:
    """:data:`OPTIONS`, built on first use (the option table reads the component modules)."""

    def __iter__(self):
        return iter(_options())

    def __len__(self):
        return len(_options())


#: Every generator option, in the order of ``--help``.
OPTIONS = _Lazy()


def option_names() -> tuple:
    """The ``dest`` of every generator option."""
    return tuple(o.dest for o in OPTIONS)


def _shown(value) -> str:
    """A default as ``--help`` shows it (a list as its values, space-separated)."""
    if isinstance(value, (list, tuple)):
        return " ".join(map(str, value))
    return str(value)


def add_generator_args(parser: argparse.ArgumentParser, *, design_required=True, designs=None,
                       exclude=(), design_default=None, many=(), defaults=None,
                       helps=None) -> None:
    """Add every generator option to ``parser``.

    Parameters
    ----------
    design_required : bool
        ``--design`` is required (a command that can also take ``--verilog`` sets False).
    designs : sequence of str or None
        Restrict the choices of ``--design``.
    exclude : sequence of str
        ``dest`` of options this command does not take.
    design_default : str or None
        The design when ``--design`` is not given (then it is not required).
    many : sequence of str
        ``dest`` of options that take one or more values (``nargs="+"``, a list), e.g. a
        command that runs every given design.
    defaults : dict or None
        ``dest`` -> this command's default, instead of the table's (``--help`` shows it).
    helps : dict or None
        ``dest`` -> this command's help text, instead of the table's.
    """
    defaults = dict(defaults or {})
    helps = dict(helps or {})
    for opt in OPTIONS:
        if opt.dest in exclude:
            continue
        kwargs = dict(opt.kwargs)
        if opt.dest == "design":
            kwargs["required"] = design_required and design_default is None
            if design_default is not None:
                kwargs["default"] = design_default
                kwargs["help"] = f"{kwargs['help']} (default {design_default})"
            if designs is not None:
                kwargs["choices"] = tuple(designs)
        if opt.dest in many:
            kwargs["nargs"] = "+"
        if opt.dest in defaults:
            kwargs["default"] = defaults[opt.dest]
            text = re.sub(r"\s*\(default[^()]*\)$", "", kwargs.get("help", ""))
            kwargs["help"] = f"{text} (default {_shown(defaults[opt.dest])})"
        if opt.dest in helps:
            kwargs["help"] = helps[opt.dest]
        parser.add_argument(*opt.flags, dest=opt.dest, **kwargs)


def generator_kwargs(args) -> dict:
    """Keywords of :func:`hdl_gen.generate.build` from parsed arguments.

    Options that were not given (None) are left out, so ``build`` applies its own defaults;
    ``design`` is included.
    """
    kw = {}
    given = {}
    if getattr(args, "arch", None) == "oneshot" and getattr(args, "stages", None) is not None:
        raise ValueError("--arch oneshot and --stages do not go together: --stages sets the "
                         "register cuts itself (give one)")
    for opt in OPTIONS:
        value = getattr(args, opt.dest, None)
        if value is None:
            continue
        key = opt.build_keyword
        if key in given:
            raise ValueError(f"{given[key]} and {opt.flags[0]} do not go together (give one)")
        given[key] = opt.flags[0]
        if opt.convert is None:
            kw[key] = value
        else:
            kw[key] = opt.convert(value, args) if opt.convert_args else opt.convert(value)
    return kw


def make_variable(option: Option) -> str:
    """The make (environment) variable of an option: its ``dest`` in upper case."""
    return option.dest.upper()


def argv_from_environment(environ) -> list:
    """Command-line flags of every option whose make variable is set and not empty."""
    argv = []
    for opt in OPTIONS:
        value = environ.get(make_variable(opt), "").strip()
        if not value:
            continue
        if opt.kwargs.get("action") == "store_true":
            if value.lower() in ("1", "yes", "true", "on"):
                argv.append(opt.flags[0])
            continue
        argv += [opt.flags[0], value]
    return argv


def main(argv=None) -> int:
    """``python -m hdl_gen.options CMD ...``: run CMD with the options from make variables."""
    import os
    import sys

    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: python -m hdl_gen.options CMD [ARG ...]\n"
              "Run CMD with the generator options given as make variables appended: "
              + ", ".join(f"{make_variable(o)} -> {o.flags[0]}" for o in OPTIONS))
        return 0 if argv else 2
    import shlex

    full = argv + argv_from_environment(os.environ)
    print(shlex.join(full), file=sys.stderr, flush=True)
    os.execvp(full[0], full)


if __name__ == "__main__":
    main()
