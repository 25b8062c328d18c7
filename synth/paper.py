"""The paper's numbers, read at run time from ``paper_results.csv`` and its dynamic-power table.

Both are package data of ``golden`` (``golden/data/``, see its ``README.md``).
"""

import csv
import os
import re

from golden.mse import PAPER_DATA

__all__ = ["paper_dir", "VARIANTS", "load_results", "paper_row", "load_power_references",
           "paper_sweep_configs"]


def paper_dir():
    """Directory of the paper's files: ``$PAPER_DIR`` or ``golden/data/`` in the package."""
    return os.environ.get("PAPER_DIR") or str(PAPER_DATA)

#: Paper variant name for (design, arch).
VARIANTS = {("tsfimm", "oneshot"): "TS-FIMM-OS", ("tsfimm", "pipeline"): "TS-FIMM-P",
            ("fuzzypi", "oneshot"): "Fuzzy-PI-OS", ("fuzzypi", "pipeline"): "Fuzzy-PI-P"}
_BY_VARIANT = {v: k for k, v in VARIANTS.items()}
_INT = ("N", "T", "NR", "NLUT", "NMULT")
_FLOAT = ("ts_ns", "Rs_Msps")


def load_results(path=None):
    """Rows of ``paper_results.csv`` with ``design``/``arch`` added and numbers converted."""
    path = path or os.path.join(paper_dir(), "paper_results.csv")
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if r["variant"] not in _BY_VARIANT:
                raise ValueError(f"unknown variant {r['variant']!r} in {path}")
            row = dict(r)
            row["design"], row["arch"] = _BY_VARIANT[r["variant"]]
            for k in _INT:
                row[k] = int(r[k])
            for k in _FLOAT:
                row[k] = float(r[k])
            rows.append(row)
    return rows


def paper_row(rows, design, arch, n, t):
    """The paper's row for a configuration, or None."""
    for r in rows:
        if (r["design"], r["arch"], r["N"], r["T"]) == (design, arch, n, t):
            return r
    return None


def paper_sweep_configs(rows):
    """Every (design, arch, N, T) of the paper's Tables 1-4, in table order."""
    seen, out = set(), []
    for r in rows:
        key = (r["design"], r["arch"], r["N"], r["T"])
        if key not in seen:
            seen.add(key)
            out.append(key)
    return out


def _strip(cell):
    cell = re.sub(r"\\multirow\{\d+\}\{\*\}\{(.*)\}\s*$", r"\1", cell.strip())
    cell = cell.replace("$", "").replace("\\,", " ").replace("\\approx", "").strip()
    return cell


def load_power_references(path=None):
    """Reference works of the paper's dynamic-power table (label TabComparisonDynamicPower).

    Parameters
    ----------
    path : str, optional
        LaTeX text holding the table; default ``paper_power_table.tex`` of :func:`paper_dir`.

    Returns
    -------
    list of dict
        ``ref`` (citation key and year as printed), ``fpga``, ``Ng_ref``, ``Fclk_ref_mhz``.
    """
    path = path or os.path.join(paper_dir(), "paper_power_table.tex")
    with open(path) as f:
        tex = f.read()
    end = tex.index(r"\label{TabComparisonDynamicPower}")
    begin = tex.rindex(r"\begin{tabular}", 0, end)
    body = tex[begin:end]
    refs = []
    for line in body.split(r"\\"):
        m = re.search(r"\\cite\{([^}]+)\}\s*\((\d{4})\)", line)
        if not m:
            continue
        cells = [_strip(c) for c in line.split("&")]
        refs.append({"ref": f"{m.group(1)} ({m.group(2)})", "fpga": cells[1],
                     "Ng_ref": float(cells[2]), "Fclk_ref_mhz": float(cells[3])})
    if not refs:
        raise ValueError(f"no rows found in the dynamic-power table of {path}")
    return refs
