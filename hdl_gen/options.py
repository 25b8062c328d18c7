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
    from .axis import INTERFACES
    from .generate import ARCHS, DESIGNS
    from .tsfimm import CUTS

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
            "help": "explicit TS-FIMM register cuts, comma-separated, in order, from: "
                    + ",".join(CUTS)}, convert=_cut_list),
        Option("interface", ("--interface",), {
            "choices": INTERFACES, "default": None,
            "help": "ports of tsfimm/fuzzypi/fuzzypi3: flat (default: clk, rst, in_valid, "
                    "out_valid) or axis (AXI4-Stream with back-pressure, aclk, aresetn)"}),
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
