"""The exploration grid: one axis per generator option of :data:`hdl_gen.options.OPTIONS`.

Every option declared there becomes a flag of ``python -m synth.explore`` taking a list of
values, with no change here: ``--n 8,12,16 --arch oneshot,pipeline --design tsfimm``. The grid
is the Cartesian product of the lists, in the order of ``OPTIONS``. Values are checked with the
option's own ``type`` and ``choices``. An option whose value is itself a comma list (it has a
``convert``, e.g. ``--stages in,mfm,out``) takes a ``;``-separated list of such values. The
token ``default`` in a list stands for "option not given" (the generator's default), e.g.
``--stages "default;in,out"``.

A point is a dict ``{dest: value}`` holding the options that were given; it is what a task
receives, what :func:`label` names and what :func:`generate_command` turns back into the
``python -m hdl_gen generate`` command line.
"""

from __future__ import annotations

import argparse
import itertools
import shlex

__all__ = ["GridError", "LIST_SEPARATOR", "NESTED_SEPARATOR", "DEFAULT_TOKEN", "add_axis_args",
           "parse_axes", "points", "label", "slug", "argv", "build_kwargs", "option_column",
           "option_columns", "point_from_row", "generate_command", "synth_command"]

#: Separator of the values of an axis.
LIST_SEPARATOR = ","
#: Separator of the values of an axis whose values are themselves comma lists.
NESTED_SEPARATOR = ";"
#: A list item meaning "this option not given".
DEFAULT_TOKEN = "default"


class GridError(ValueError):
    """A value of an axis is not allowed for its option (the message names the flag)."""


def _options():
    from hdl_gen.options import OPTIONS

    return tuple(OPTIONS)


def _designs():
    from synth.source import DESIGNS

    return DESIGNS


def _separator(opt) -> str:
    return NESTED_SEPARATOR if opt.convert is not None else LIST_SEPARATOR


def add_axis_args(parser: argparse.ArgumentParser) -> None:
    """Add one list-valued flag per generator option to ``parser``."""
    for opt in _options():
        sep = _separator(opt)
        choices = _designs() if opt.dest == "design" else opt.kwargs.get("choices")
        text = opt.kwargs.get("help", opt.dest).replace("%", "%%")
        if choices:
            text += f" (any of {', '.join(map(str, choices))})"
        kind = "comma list" if sep == LIST_SEPARATOR else "';'-separated list"
        parser.add_argument(*opt.flags, dest=opt.dest, default=None, metavar="LIST",
                            help=f"{text}; a {kind}, '{DEFAULT_TOKEN}' = not given")


def _typed(opt, text):
    flag = opt.flags[0]
    if text == DEFAULT_TOKEN:
        return None
    if text == "":
        raise GridError(f"{flag}: empty value in the list")
    typ = opt.kwargs.get("type")
    value = text
    if typ is not None:
        try:
            value = typ(text)
        except (TypeError, ValueError):
            name = getattr(typ, "__name__", str(typ))
            raise GridError(f"{flag}: {text!r} is not a valid {name}") from None
    choices = _designs() if opt.dest == "design" else opt.kwargs.get("choices")
    if choices is not None and value not in choices:
        raise GridError(f"{flag}: {text!r} is not one of {', '.join(map(str, choices))}")
    return value


def parse_axes(args) -> dict:
    """``{dest: tuple of values}`` for every option given on the command line.

    Raises
    ------
    GridError
        A value is not of the option's type or not one of its choices, or ``--design`` is
        missing.
    """
    axes = {}
    for opt in _options():
        raw = getattr(args, opt.dest, None)
        if raw is None:
            continue
        values = tuple(_typed(opt, s.strip()) for s in str(raw).split(_separator(opt)))
        seen = []
        for v in values:                 # a value given twice is one point
            if v not in seen:
                seen.append(v)
        axes[opt.dest] = tuple(seen)
    if not axes.get("design") or axes["design"] == (None,):
        raise GridError(f"--design: required, a comma list of {', '.join(_designs())}")
    return axes


def points(axes: dict) -> list:
    """The Cartesian product of ``axes`` in the order of ``OPTIONS``; None values left out."""
    order = [o.dest for o in _options() if o.dest in axes]
    out = []
    for combo in itertools.product(*(axes[d] for d in order)):
        out.append({d: v for d, v in zip(order, combo) if v is not None})
    return out


def label(point: dict) -> str:
    """``"design=tsfimm arch=oneshot n=8 t=4"``: the identity of a point in ``results.csv``."""
    return " ".join(f"{o.dest}={point[o.dest]}" for o in _options() if o.dest in point)


def slug(point: dict) -> str:
    """A file-name-safe form of :func:`label`."""
    parts = [str(point[o.dest]) if o.dest == "design" else f"{o.dest}-{point[o.dest]}"
             for o in _options() if o.dest in point]
    text = "_".join(parts)
    return "".join(c if c.isalnum() or c in "-." else "_" for c in text)[:120]


def argv(point: dict) -> list:
    """The generator flags of ``point`` (``["--design", "tsfimm", "--n", "8", ...]``)."""
    out = []
    for opt in _options():
        if opt.dest in point:
            out += [opt.flags[0], str(point[opt.dest])]
    return out


def build_kwargs(point: dict) -> dict:
    """Keywords of :func:`hdl_gen.generate.build` (through ``generator_kwargs``)."""
    from hdl_gen.options import generator_kwargs

    return generator_kwargs(argparse.Namespace(**point))


def option_column(dest: str) -> str:
    """Column of ``results.csv`` holding an option: the synth CSV's own (``design``, ``N``) or
    the option's name."""
    from synth.results_csv import COLUMNS

    if dest in COLUMNS:
        return dest
    if dest.upper() in COLUMNS:
        return dest.upper()
    return dest


def option_columns() -> list:
    """Columns of every option that the synth CSV does not already have, in ``OPTIONS`` order."""
    from synth.results_csv import COLUMNS

    return [option_column(o.dest) for o in _options() if option_column(o.dest) not in COLUMNS]


def point_from_row(row: dict) -> dict:
    """The point of a ``results.csv`` row (from its option columns)."""
    point = {}
    for opt in _options():
        value = row.get(option_column(opt.dest))
        if value not in (None, ""):
            point[opt.dest] = value
    return point


def generate_command(point: dict, out: str = "build/verilog") -> str:
    """``python -m hdl_gen generate ...`` that writes the Verilog of ``point``."""
    return shlex.join(["python", "-m", "hdl_gen", "generate", *argv(point), "-o", out])


def synth_command(point: dict, target: str) -> str:
    """``python -m synth --target ...`` that synthesises ``point``."""
    return shlex.join(["python", "-m", "synth", "--target", target, *argv(point)])
