"""Non-dominated configurations and the "smallest that meets my constraints" query.

A row dominates another of the same target when it is at least as good in every objective and
strictly better in one. The objectives (:data:`OBJECTIVES`): Fmax (higher is better; ECP5
post-route, xc6v the timing ESTIMATE), LUTs, multipliers (DSP48E1 / MULT18X18D), MSE against
float64 and latency in clock cycles (lower is better). Only rows without an error and with
every objective filled take part. Targets are never compared with each other (a Virtex-6 LUT6
and an ECP5 LUT4 are not the same resource).
"""

from __future__ import annotations

__all__ = ["OBJECTIVES", "usable", "dominates", "pareto_front", "fronts_by", "pick"]

#: (column, sense): +1 higher is better, -1 lower is better.
OBJECTIVES = (("fmax_mhz", +1), ("lut", -1), ("dsp", -1), ("mse", -1), ("latency", -1))


def usable(row, objectives=OBJECTIVES) -> bool:
    """True when ``row`` succeeded and has every objective."""
    return not row.get("error") and all(row.get(c) is not None for c, _ in objectives)


def dominates(a, b, objectives=OBJECTIVES) -> bool:
    """True when ``a`` is at least as good as ``b`` everywhere and better somewhere."""
    better = False
    for col, sense in objectives:
        x, y = sense * float(a[col]), sense * float(b[col])
        if x < y:
            return False
        if x > y:
            better = True
    return better


def pareto_front(rows, objectives=OBJECTIVES) -> list:
    """The non-dominated rows among the usable ``rows`` (one target at a time), input order.

    Rows with identical objectives do not dominate each other; all of them are kept.
    """
    cand = [r for r in rows if usable(r, objectives)]
    targets = {r.get("target") for r in cand}
    if len(targets) > 1:
        raise ValueError(f"rows of several targets {sorted(map(str, targets))}: "
                         "compute one front per target")
    return [r for r in cand if not any(dominates(o, r, objectives) for o in cand if o is not r)]


def fronts_by(rows, columns, objectives=OBJECTIVES) -> dict:
    """``{group values: front}`` for the rows grouped by ``columns`` (e.g. ``("target",)``)."""
    groups = {}
    for r in rows:
        groups.setdefault(tuple(r.get(c) for c in columns), []).append(r)
    return {k: pareto_front(v, objectives) for k, v in sorted(groups.items(),
                                                                key=lambda kv: str(kv[0]))}


def pick(rows, *, fmax_min=None, mse_max=None, target=None, lut_max=None, dsp_max=None,
         latency_max=None):
    """The row with the fewest LUTs meeting every given constraint, or None.

    Ties go to fewer multipliers, then the higher Fmax, the lower MSE, the lower latency and
    the point's name. Only successful rows with a LUT count take part.
    """
    def ok(r):
        if r.get("error") or r.get("lut") is None:
            return False
        if target is not None and r.get("target") != target:
            return False
        for col, limit, sense in (("fmax_mhz", fmax_min, +1), ("mse", mse_max, -1),
                                  ("lut", lut_max, -1), ("dsp", dsp_max, -1),
                                  ("latency", latency_max, -1)):
            if limit is None:
                continue
            if r.get(col) is None:
                return False
            if (sense > 0 and float(r[col]) < limit) or (sense < 0 and float(r[col]) > limit):
                return False
        return True

    cand = [r for r in rows if ok(r)]
    if not cand:
        return None
    def num(r, col, missing):
        return float(r[col]) if r.get(col) is not None else missing

    inf = float("inf")
    return min(cand, key=lambda r: (float(r["lut"]), num(r, "dsp", inf),
                                    -num(r, "fmax_mhz", -inf), num(r, "mse", inf),
                                    num(r, "latency", inf), str(r.get("point"))))
