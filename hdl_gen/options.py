"""The generator's options, declared once: every command line that builds a design reads them.

``python -m hdl_gen generate|lint``, ``python -m synth``, the bulk harness and the sweeps all
take the same design options. Each is one :class:`Option` entry of :data:`OPTIONS`: its flag,
its argparse arguments and the keyword of :func:`hdl_gen.generate.build` it fills. A command line
calls :func:`add_generator_args` to get them and :func:`generator_kwargs` to turn the parsed
arguments into the keywords of ``build``; a new generator option is one more entry here, and it
reaches every entry point at once.
"""

from __future__ import annotations

import argparse
import dataclasses

from golden.spec import N_RANGE, T_RANGE

__all__ = ["Option", "OPTIONS", "add_generator_args", "generator_kwargs", "option_names"]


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
        Applied to a given (non-None) value before it is passed to ``build``.
    """

    dest: str
    flags: tuple
    kwargs: dict
    keyword: str | None = None
    convert: object = None

    @property
    def build_keyword(self) -> str:
        return self.keyword or self.dest


def _cut_list(text):
    """``"in,mfm,out"`` -> ``("in", "mfm", "out")`` (an empty text is no cut)."""
    return tuple(s.strip() for s in text.split(",") if s.strip())


def _options():
    from .generate import ARCHS, DESIGNS
    from .ipm import IPM_CUTS
    from .quotient import DIVIDERS
    from .timing import TARGETS
    from .tsfimm import CUTS, MFM_CUTS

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
            "help": "controller spec (TOML); default: the paper's controller"}),
        Option("stages", ("--stages",), {
            "default": None, "metavar": "CUTS",
            "help": "explicit register cuts, comma-separated, in order, from: "
                    + ",".join(CUTS) + " and the fine cuts " + ",".join(IPM_CUTS) + " (Fuzzy-PI "
                    "IPM, first), " + ",".join(MFM_CUTS) + ",wm_in,wm_pp,wm_p,t1..tD-1 (adder tree "
                    "levels),fp2f_a,fp2f_l<k>,d1..d26 (divider steps),f2fp_s,f2fp_r (binary32) / "
                    "d1..dK-1 "
                    "(fixed)"}, convert=_cut_list),
        Option("divider", ("--divider",), {
            "choices": DIVIDERS, "default": None,
            "help": "quotient of the TS-FIM: binary32 (the paper's FP2F/FDiv/F2FP, default) "
                    "or fixed (correctly rounded integer division)"}),
        Option("fmax", ("--fmax",), {
            "type": float, "default": None, "metavar": "MHZ",
            "help": "with --arch pipeline: place the register cuts for this clock (MHz) on "
                    "--target"}),
        Option("target", ("--target",), {
            "choices": TARGETS, "default": None,
            "help": "device whose delay model places the cuts for --fmax: "
                    + ", ".join(TARGETS)}),
        Option("width", ("--width",), {"type": int, "default": None,
                                       "help": "fp2f: input width W"}),
        Option("frac", ("--frac",), {"type": int, "default": None,
                                     "help": "fp2f: input fractional bits"},
               keyword="frac_bits"),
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


def add_generator_args(parser: argparse.ArgumentParser, *, design_required=True, designs=None,
                       exclude=()) -> None:
    """Add every generator option to ``parser``.

    Parameters
    ----------
    design_required : bool
        ``--design`` is required (a command that can also take ``--verilog`` sets False).
    designs : sequence of str or None
        Restrict the choices of ``--design``.
    exclude : sequence of str
        ``dest`` of options this command does not take.
    """
    for opt in OPTIONS:
        if opt.dest in exclude:
            continue
        kwargs = dict(opt.kwargs)
        if opt.dest == "design":
            kwargs["required"] = design_required
            if designs is not None:
                kwargs["choices"] = tuple(designs)
        parser.add_argument(*opt.flags, dest=opt.dest, **kwargs)


def generator_kwargs(args) -> dict:
    """Keywords of :func:`hdl_gen.generate.build` from parsed arguments.

    Options that were not given (None) are left out, so ``build`` applies its own defaults;
    ``design`` is included.
    """
    kw = {}
    for opt in OPTIONS:
        value = getattr(args, opt.dest, None)
        if value is None:
            continue
        kw[opt.build_keyword] = opt.convert(value) if opt.convert else value
    return kw
