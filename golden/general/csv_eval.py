"""``python -m golden eval`` for a v2 spec: the golden model of a general system on the points
of a CSV file whose columns are the input names, in physical units.

Per row the output has each input's raw port value ``<input>_int``, then for each output its
raw value ``<output>_int`` and its physical value ``<output>`` (the exact decimal of
c_y + s_y·VD·2^-N, docs/numerics.md §1). Inputs outside their declared range are clamped to it
first (one warning says how many).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..csv_io import (exact_decimal, extra_columns_warning, int_field, parse_body,
                      split_header, write_columns)
from .model import evaluate
from .plan import make_general_plan
from .system import FuzzySystem

__all__ = ["eval_system_csv", "output_columns", "phys_decimal"]


def output_columns(system: FuzzySystem) -> tuple:
    """The header of the result: ``<input>_int`` per input, ``<output>_int,<output>`` per
    output."""
    return tuple(f"{i.name}_int" for i in system.inputs) + tuple(
        c for o in system.outputs for c in (f"{o.name}_int", o.name))


def phys_decimal(raw, scale, n: int) -> np.ndarray:
    """Byte matrix of the exact decimal text of c + s·raw·2^-N (``scale`` a
    :class:`golden.general.scaling.Scale` whose centre is a multiple of s·2^-N, as every
    output's is)."""
    e = scale.exponent
    d = Fraction(scale.center) / Fraction(scale.scale) * (1 << n)
    if d.denominator != 1:
        raise ValueError(f"output centre {scale.center} is not a multiple of its LSB "
                         f"{scale.scale}·2^-{n}")
    total = np.asarray(raw, dtype=np.int64) + int(d)       # value = total·2^(e - N)
    frac = n - e
    if frac < 0:
        total = total << -frac
        frac = 0
    return exact_decimal(total, frac)


def eval_system_csv(system: FuzzySystem, data, *, plan=None, warn=None,
                    divider: str = "fixed") -> bytes:
    """The result CSV (bytes) of the golden model of ``system`` on CSV ``data`` (str or bytes)
    with one float column per input, named after it. ``plan``: the system's plan (default
    ``make_general_plan(system)``; an importer's has its breakpoints rounded); ``divider``:
    the quotient of a ``wtaver`` system (``golden.general.model.evaluate``). ``warn``
    receives one line per thing worth saying (ignored columns, clamped inputs). Bad CSV:
    :class:`golden.csv_io.CSVError` naming the line."""
    plan = make_general_plan(system) if plan is None else plan
    layout, body = split_header(data, columns=[i.name for i in system.inputs])
    message = extra_columns_warning(layout)
    if message and warn is not None:
        warn(message)
    cols = parse_body(body, layout)
    names = output_columns(system)
    rows = cols[0].shape[0]
    if rows == 0:
        return (",".join(names) + "\n").encode()
    n = system.n
    raw, outside = [], []
    for inp, ip, x in zip(system.inputs, plan.inputs, cols):
        outside.append(int(np.count_nonzero((x < inp.lo) | (x > inp.hi))))
        raw.append(ip.scale.to_raw(np.clip(x, inp.lo, inp.hi), n))
    if sum(outside) and warn is not None:
        where = ", ".join(f"{inp.name}: {c:,} outside [{inp.lo:g}, {inp.hi:g}]"
                          for inp, c in zip(system.inputs, outside) if c)
        warn(f"{sum(outside):,} of {rows * system.k:,} inputs ({where}) were clamped to their "
             f"input's range")
    vd = evaluate(plan, np.column_stack(raw), divider=divider)["vd"]
    fields = [int_field(r) for r in raw]
    for o, op in enumerate(plan.outputs):
        fields += [int_field(vd[:, o]), phys_decimal(vd[:, o], op.scale, n)]
    return write_columns(names, fields)
