"""``DIR/results.csv`` of an exploration: one row per point and synthesis target.

The columns are those of ``reports/synth.csv`` (:data:`synth.results_csv.COLUMNS`, read at run
time so that columns added there appear here too), the generator options that the synth CSV
does not already hold (:func:`synth.explore.grid.option_columns`) and the exploration's own:

==================  =========================================================================
``point``           the point's options, ``dest=value`` in ``OPTIONS`` order (its identity)
``target``          ``xc6v`` or ``ecp5``
``top``             Verilog top module
``fmax_mhz``        ECP5: post-route Fmax; xc6v: the Virtex-6 timing ESTIMATE
``lut``, ``dsp``    LUTs and multipliers of the target (xc6v: NLUT, NMULT = DSP48E1; ECP5:
                    LUT4, MULT18X18D)
``mse``             golden model against float64 on the 100 x 100 grid (``golden.mse``)
``ideal_mse``       the ideal quantiser's MSE on the same grid
``check``...        bit-exact check: backend, valid samples compared, mismatches, seconds
``verilog_sha``     SHA of the generated Verilog (16 hex digits, as ``synth.cli``)
``tool_versions``   synthesis tools of the worker that ran the point
``key``             SHA of (Verilog SHA, target, tool versions, flow settings, check backend):
                    a row whose key is unchanged is not run again
``wall_s``          wall time of the point on its worker (all targets of one task)
``worker``          host:pid of the Dask worker
``error``           empty when the point succeeded, else ``stage: message``
==================  =========================================================================
"""

from __future__ import annotations

import csv
import os
import re

__all__ = ["EXTRA_COLUMNS", "TEXT_COLUMNS", "columns", "read_rows", "merge", "write_rows",
           "row_id"]

#: The exploration's own columns (after the synth CSV's and the option columns).
EXTRA_COLUMNS = ["top", "fmax_mhz", "lut", "dsp", "mse", "ideal_mse", "check", "check_samples",
                 "check_mismatches", "check_s", "verilog_sha", "tool_versions", "key", "wall_s",
                 "worker", "error"]

#: Columns never read as numbers (hex digests may be all digits).
TEXT_COLUMNS = {"point", "target", "design", "arch", "generator", "top", "check", "verilog_sha",
                "tool_versions", "key", "worker", "error", "dsp_regs", "v6_path", "xc6v_tool",
                "ecp5_tool", "ecp5_wrapper", "ecp5_router"}

_INT = re.compile(r"^-?\d+$")
_FLOAT = re.compile(r"^-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-?inf$|^nan$")


def columns() -> list:
    """Every column in order: point, target, the synth CSV's, the options', the exploration's."""
    from synth.results_csv import COLUMNS

    from .grid import option_columns

    out = ["point", "target"]
    for c in list(COLUMNS) + option_columns() + EXTRA_COLUMNS:
        if c not in out:
            out.append(c)
    return out


def _text_columns():
    from hdl_gen.options import OPTIONS

    from .grid import option_column

    # options without a numeric type hold text (a spec path, a list of cuts, a choice)
    return TEXT_COLUMNS | {option_column(o.dest) for o in OPTIONS
                           if o.kwargs.get("type") not in (int, float)}


def _convert(row, text):
    out = {}
    for k, v in row.items():
        if v in (None, ""):
            out[k] = None
        elif k in text:
            out[k] = v
        elif _INT.match(v):
            out[k] = int(v)
        elif _FLOAT.match(v):
            out[k] = float(v)
        else:
            out[k] = v
    return out


def read_rows(path) -> list:
    """Rows of ``path`` with numbers converted and empty cells None; [] when there is no file."""
    if not os.path.exists(path):
        return []
    text = _text_columns()
    with open(path, newline="") as f:
        return [_convert(r, text) for r in csv.DictReader(f)]


def row_id(row) -> tuple:
    """(point, target): one row per point and target."""
    return (row["point"], row["target"])


def merge(rows, new_rows) -> list:
    """``rows`` with each of ``new_rows`` replacing the row of the same point and target."""
    index = {row_id(r): i for i, r in enumerate(rows)}
    out = [dict(r) for r in rows]
    for new in new_rows:
        i = index.get(row_id(new))
        if i is None:
            index[row_id(new)] = len(out)
            out.append(dict(new))
        else:
            out[i] = dict(new)
    return out


def _order(row):
    return ({"tsfimm": 0, "fuzzypi": 1}.get(row.get("design"), 2), str(row.get("arch") or ""),
            int(row.get("N") or 0), int(row.get("T") or 0), str(row["point"]),
            str(row["target"]))


def write_rows(path, rows) -> None:
    """Write ``rows`` sorted by design, arch, N, T, point, target (temp file, then rename)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    cols = columns()
    extra = sorted({k for r in rows for k in r} - set(cols))
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols + extra, lineterminator="\n")
        w.writeheader()
        for r in sorted(rows, key=_order):
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols + extra})
    os.replace(tmp, path)
