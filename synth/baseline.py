"""Regression baselines: stored synthesis metrics with a tolerance per metric.

One JSON file per configuration and target in ``synth/baselines/``::

    {"config": {"design": "tsfimm", "arch": "oneshot", "N": 4, "T": 2}, "target": "xc6v",
     "tool": "Yosys 0.70 (...)", "metrics": {"NLUT": {"value": 1234, "rel_tol": 0.05}, ...}}

A metric passes when ``|new - value| <= max(abs_tol, rel_tol * |value|)``. Usage::

    python -m synth.baseline check RESULT.json     # RESULT.json from python -m synth --json
    python -m synth.baseline update RESULT.json    # write/overwrite the baseline
    python -m synth.baseline from-csv reports/synth.csv   # a baseline for every row of a sweep
"""

import argparse
import json
import os
import sys

__all__ = ["DEFAULT_TOLERANCES", "BASELINE_DIR", "baseline_name", "make_baseline", "check",
           "check_result", "load", "save", "results_from_csv", "main"]

BASELINE_DIR = os.path.join(os.path.dirname(__file__), "baselines")

#: Tolerances per metric and target. Yosys is deterministic, so area moves only when the design
#: or the tool changes; nextpnr's Fmax varies with placement, hence its wider band.
DEFAULT_TOLERANCES = {
    "xc6v": {"NR": {"rel_tol": 0.02}, "NLUT": {"rel_tol": 0.05}, "NMULT": {"abs_tol": 0},
             "CARRY4": {"rel_tol": 0.05}, "v6_estimate_mhz": {"rel_tol": 0.05}},
    "ecp5": {"ff": {"rel_tol": 0.02}, "lut4": {"rel_tol": 0.05}, "mult18": {"abs_tol": 0},
             "fmax_mhz": {"rel_tol": 0.10}},
}


def baseline_name(result):
    """File name of the baseline for a result (configuration if known, else the top module)."""
    cfg = {k: result.get(k) for k in ("design", "arch", "N", "T")}
    if None not in cfg.values():
        stem = f"{cfg['design']}_{cfg['arch']}_n{cfg['N']}_t{cfg['T']}"
    else:
        stem = result["top"]
    return f"{stem}_{result['target']}.json"


def make_baseline(result, tolerances=None):
    """Baseline dictionary for ``result``.

    ``tolerances`` defaults to :data:`DEFAULT_TOLERANCES` of the result's target.
    """
    target = result["target"]
    tols = tolerances or DEFAULT_TOLERANCES[target]
    metrics = {}
    for name, tol in tols.items():
        if name not in result:
            raise ValueError(f"result has no metric {name!r} (target {target})")
        metrics[name] = {"value": result[name], **tol}
    return {"config": {k: result[k] for k in ("design", "arch", "N", "T") if k in result},
            "top": result["top"], "target": target, "tool": result.get("tool"),
            "generator": result.get("generator"),
            "metrics": metrics}


def _within(new, entry):
    ref = entry["value"]
    allowed = max(entry.get("abs_tol", 0), entry.get("rel_tol", 0) * abs(ref))
    return abs(new - ref) <= allowed, allowed


def check(result, baseline):
    """Compare ``result`` with ``baseline``; return ``{"ok", "metrics", "text"}``."""
    if result["target"] != baseline["target"]:
        raise ValueError(f"result target {result['target']!r} != baseline target "
                         f"{baseline['target']!r}")
    rows, ok = {}, True
    lines = [f"baseline {baseline_name(result)} ({baseline.get('tool')}):"]
    for name, entry in baseline["metrics"].items():
        if name not in result:
            rows[name] = {"ok": False, "error": "missing"}
            ok = False
            lines.append(f"  {name}: MISSING from the result")
            continue
        good, allowed = _within(result[name], entry)
        ok &= good
        rows[name] = {"ok": good, "value": result[name], "baseline": entry["value"],
                      "allowed": allowed}
        lines.append(f"  {name}: {result[name]} vs {entry['value']} (+/- {allowed:g}) "
                     f"{'ok' if good else 'OUT OF TOLERANCE'}")
    return {"ok": ok, "metrics": rows, "text": "\n".join(lines)}


def load(name, directory=BASELINE_DIR):
    """Read the baseline ``name`` from ``directory``."""
    with open(os.path.join(directory, name)) as f:
        return json.load(f)


def save(baseline, name, directory=BASELINE_DIR):
    """Write ``baseline`` as ``directory/name`` (sorted keys, trailing newline)."""
    os.makedirs(directory, exist_ok=True)
    with open(os.path.join(directory, name), "w") as f:
        json.dump(baseline, f, indent=2, sort_keys=True)
        f.write("\n")


def check_result(result, directory=BASELINE_DIR):
    """Check ``result`` against its stored baseline (``FileNotFoundError`` if there is none)."""
    return check(result, load(baseline_name(result), directory))


#: CSV column of each baseline metric, per target.
_CSV_METRICS = {
    "xc6v": {"NR": "NR", "NLUT": "NLUT", "NMULT": "NMULT", "CARRY4": "CARRY4",
             "v6_estimate_mhz": "v6_estimate_mhz"},
    "ecp5": {"ff": "ecp5_ff", "lut4": "ecp5_lut4", "mult18": "ecp5_mult18",
             "fmax_mhz": "fmax_ecp5_mhz"},
}
_CSV_TOOL = {"xc6v": "xc6v_tool", "ecp5": "ecp5_tool"}


def results_from_csv(path):
    """Result dictionaries (one per row and target that was run) rebuilt from a sweep CSV."""
    from .results_csv import read_rows

    out = []
    for row in read_rows(path):
        for target, cols in _CSV_METRICS.items():
            if any(row.get(c) is None for c in cols.values()):
                continue
            r = {k: row[k] for k in ("design", "arch", "N", "T")}
            r.update({"target": target, "top": f"{row['design']}_{row['arch']}",
                      "tool": row.get(_CSV_TOOL[target]), "generator": row.get("generator")})
            r.update({m: row[c] for m, c in cols.items()})
            out.append(r)
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m synth.baseline", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=("check", "update", "from-csv"))
    p.add_argument("result", help="JSON printed by python -m synth --json (from-csv: the CSV)")
    p.add_argument("--dir", default=BASELINE_DIR)
    p.add_argument("--target", choices=("xc6v", "ecp5"), help="from-csv: only this target")
    a = p.parse_args(argv)
    if a.action == "from-csv":
        for r in results_from_csv(a.result):
            if a.target and r["target"] != a.target:
                continue
            save(make_baseline(r), baseline_name(r), a.dir)
            print(f"wrote {os.path.join(a.dir, baseline_name(r))}")
        return 0
    with open(a.result) as f:
        result = json.load(f)
    if a.action == "update":
        name = baseline_name(result)
        save(make_baseline(result), name, a.dir)
        print(f"wrote {os.path.join(a.dir, name)}")
        return 0
    rep = check_result(result, a.dir)
    print(rep["text"])
    return 0 if rep["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
