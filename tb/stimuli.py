"""Input sets of the TS-FIM bench for k inputs, as raw port integers (docs/numerics.md §1),
and the valid-gap and reset patterns every bench uses.

Every input set is an int64 array of shape ``(samples, k)``, column i the raw value of port
``x<i>`` in ``[-2^N, 2^N - 1]``; the benches wrap it in a :class:`tb.harness.Stimulus`
(:func:`columns`) and add valid gaps (:func:`gappy_valid`) or resets (:func:`reset_pattern`)
where they test those. The sets are read from the plan (:class:`golden.general.plan.GeneralPlan`
of the system, the paper's controller included): breakpoints from each MF's points (units 2^-T
after the input's scaling), segment boundaries from each smooth MF's table.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["columns", "breakpoint_codes", "sweep_values", "breakpoints", "corners", "mse_grid",
           "uniform", "exact_quotients", "special", "gappy_valid", "reset_pattern"]

#: :func:`exact_quotients` tries every input combination when there are at most this many,
#: else :data:`EXACT_POOL` uniform samples.
EXACT_SCAN = 1 << 22
EXACT_POOL = 1 << 20


def _limits(plan) -> tuple:
    return -(1 << plan.n), (1 << plan.n) - 1


def _clip(plan, values) -> np.ndarray:
    lo, hi = _limits(plan)
    return np.unique(np.clip(np.asarray(values, dtype=np.int64), lo, hi))


def columns(raw) -> dict:
    """``{"x0": raw[:, 0], ...}``: the data of a :class:`tb.harness.Stimulus`.

    Parameters
    ----------
    raw : array_like
        ``(samples, k)`` raw input codes.
    """
    raw = np.asarray(raw, dtype=np.int64)
    return {f"x{i}": np.ascontiguousarray(raw[:, i]) for i in range(raw.shape[1])}


def breakpoint_codes(plan, i: int) -> np.ndarray:
    """Every breakpoint of every MF of input ``i`` on the raw grid, and one code either side.

    A point P (units 2^-T) lies at ``P·2^(N-T)`` when N >= T; when N < T it may fall between
    two codes and both are taken. A smooth MF contributes its table's segment boundaries
    ``-2^N + j·2^(N+1-b)``. Clipped to the port's range (a breakpoint at 1.0 of the paper's
    controller becomes 1 - 2^-N; empty for an input without MFs).

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    i : int
        The input.
    """
    n, t = plan.n, plan.t
    codes = []
    for mf in plan.inputs[i].mfs:
        centres = []
        if mf.table is not None:
            step = 1 << mf.table.shift
            centres = list(range(-(1 << n), 1 << n, step))
        for p in mf.points:
            if n >= t:
                centres.append(p << (n - t))
            else:
                lo = p >> (t - n)
                centres += [lo, lo + 1] if lo << (t - n) != p else [lo]
        for c in centres:
            codes += [c - 1, c, c + 1]
    return _clip(plan, codes) if codes else np.zeros(0, dtype=np.int64)


def sweep_values(plan, rng, extra: int = 3) -> np.ndarray:
    """Values another input takes while one sits on its breakpoints: both ends, ±1/2, 0 and
    ``extra`` random codes.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    rng : numpy.random.Generator
    extra : int
        Random codes added.
    """
    lo, hi = _limits(plan)
    half = 1 << (plan.n - 1)
    return _clip(plan, [lo, -half, 0, half, hi] + list(rng.integers(lo, hi + 1, extra)))


def breakpoints(plan, rng, *, per_code: int = 4) -> np.ndarray:
    """Each input at each of its breakpoint codes (:func:`breakpoint_codes`) with the other
    inputs elsewhere: with two inputs, against every value of the other's
    :func:`sweep_values` (both ends, ±1/2, 0, random codes); then, for any k, ``per_code`` rows
    with every other input drawn from its sweep values and its own breakpoint codes.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    rng : numpy.random.Generator
    per_code : int
        Rows per breakpoint code with the other inputs drawn at random (k >= 2).
    """
    k = plan.k
    fixed = [sweep_values(plan, rng) for _ in range(k)]
    pools = [np.concatenate([fixed[j], breakpoint_codes(plan, j)]) for j in range(k)]
    rows = []
    for i in range(k):
        for b in breakpoint_codes(plan, i):
            if k == 1:
                rows.append([int(b)])
                continue
            if k == 2:
                for v in fixed[1 - i]:
                    rows.append([int(b), int(v)] if i == 0 else [int(v), int(b)])
            for _ in range(per_code):
                row = [int(pools[j][rng.integers(len(pools[j]))]) for j in range(k)]
                row[i] = int(b)
                rows.append(row)
    if not rows:                       # no input has an MF: the corners stand in
        return corners(plan)
    return np.array(rows, dtype=np.int64).reshape(-1, k)


def corners(plan, *, limit: int = 1024, rng=None) -> np.ndarray:
    """Every combination of ``-2^N, -2^N + 1, 0, 2^N - 2, 2^N - 1`` over the k inputs (5^k;
    above ``limit`` a seeded random subset of them, the all-min and all-max rows kept): the
    saturation corners, each input at an end against the others at theirs and at 0.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    limit : int
        Most rows.
    rng : numpy.random.Generator, optional
        Draws the subset (default seeded by k).
    """
    lo, hi = _limits(plan)
    vals = (lo, lo + 1, 0, hi - 1, hi)
    k = plan.k
    if 5 ** k <= limit:
        return np.array(list(itertools.product(vals, repeat=k)), dtype=np.int64).reshape(-1, k)
    rng = np.random.default_rng(k) if rng is None else rng
    pick = rng.integers(0, 5, size=(limit - 2, k))
    rows = np.array(vals, dtype=np.int64)[pick]
    return np.vstack([np.full((1, k), lo), np.full((1, k), hi), rows])


def mse_grid(system, plan, step: int = 1) -> np.ndarray:
    """The grid of the MSE figures (``golden.general.mse.grid_points``: ``linspace`` of
    P = ceil(10000^(1/k)) points over each input's declared range, the paper's 100 x 100 grid
    of [-1, 1]² for two inputs) rounded to the ports as ``golden.general.mse.mse_system``
    rounds it (``Scale.to_raw``), input 0 major; ``step`` > 1 keeps every step-th point of
    each axis and its last (a coarser grid for a slow simulator).

    Parameters
    ----------
    system : golden.general.system.FuzzySystem
    plan : golden.general.plan.GeneralPlan
        Its plan (the input scales).
    step : int
        Stride on each axis (1: the whole grid).
    """
    from golden.general.mse import grid_points

    points, x = grid_points(system)
    if step > 1:
        keep = sorted(set(range(0, points, step)) | {points - 1})
        idx = np.indices((points,) * plan.k).reshape(plan.k, -1).T
        x = x[np.isin(idx, keep).all(axis=1)]
    return np.column_stack([ip.scale.to_raw(np.clip(x[:, j], inp.lo, inp.hi), plan.n)
                            for j, (inp, ip) in enumerate(zip(system.inputs, plan.inputs))]
                           ).astype(np.int64)


def uniform(plan, rng, count: int) -> np.ndarray:
    """``count`` samples uniform over the whole raw box.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    rng : numpy.random.Generator
    count : int
    """
    lo, hi = _limits(plan)
    return rng.integers(lo, hi + 1, size=(count, plan.k), dtype=np.int64)


def exact_quotients(plan, rng, count: int) -> np.ndarray:
    """Up to ``count`` samples at which the fixed divider's quotient of some output is exact
    before its rounding (``golden.quotient.fixed_rounding``: its ``top`` a multiple of its
    ``bottom``, an exact half of a quotient; negative and positive NUM). There
    the divider's rounding bias and its last step's comparison decide the result, and a
    system with smooth MFs meets such a sample about once in 10^5, never by chance in a
    stream of a few thousand. Every input combination is tried when there are at most
    :data:`EXACT_SCAN` (k·(N + 1) <= 22 bits), else :data:`EXACT_POOL` uniform ones; an empty
    array for a ``wtsum`` system (no quotient)."""
    from golden.general.model import evaluate
    from golden.quotient import fixed_rounding

    if plan.defuzz != "wtaver":
        return np.zeros((0, plan.k), dtype=np.int64)
    lo, hi = _limits(plan)
    n = plan.n
    if (hi - lo + 1) ** plan.k <= EXACT_SCAN:
        axes = [np.arange(lo, hi + 1, dtype=np.int64)] * plan.k
        cand = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
    else:
        cand = uniform(plan, rng, EXACT_POOL)
    found = []
    for start in range(0, len(cand), 1 << 18):
        part = cand[start:start + (1 << 18)]
        tr = evaluate(plan, part, trace=True, divider="fixed")
        num = np.asarray(tr["num"]).astype(object)
        den = np.asarray(tr["den"]).astype(object)
        exact = np.zeros(len(part), dtype=bool)
        for o, op in enumerate(plan.outputs):
            d = den[:, o]
            top, bottom = fixed_rounding(num[:, o], d, n=n, zf=op.zf)
            nz = d != 0
            exact[nz] |= (top[nz] % bottom[nz]) == 0
        found.append(part[exact])
    got = np.concatenate(found) if found else np.zeros((0, plan.k), dtype=np.int64)
    if len(got) > count:
        got = got[np.sort(rng.choice(len(got), size=count, replace=False))]
    return got.astype(np.int64)


def special(plan, rng, count: int, *, pool: int = 20000, divider: str = "fixed") -> np.ndarray:
    """Up to ``count`` samples where the arithmetic has its edge cases, picked from a random
    pool (uniform, breakpoint and corner samples) by the golden model's trace: no rule fired
    for some output (DEN = 0, the MID value), exactly one rule fired, an output at a
    saturation limit, and the largest and smallest non-zero DEN; with the fixed divider also
    the exact quotients (:func:`exact_quotients`, searched beyond the pool).

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    rng : numpy.random.Generator
    count : int
        Most samples.
    pool : int
        Uniform samples of the pool.
    divider : str
        The quotient of the trace (the saturated outputs depend on it).
    """
    from golden.general.model import evaluate

    cand = np.vstack([uniform(plan, rng, pool), breakpoints(plan, rng), corners(plan)])
    tr = evaluate(plan, cand, trace=True, divider=divider)
    vd = np.asarray(tr["vd"], dtype=np.int64)
    den = np.asarray(tr["den"]).astype(object)
    fired = (np.asarray(tr["o"]) > 0).astype(bool)    # O may exceed int64 (object array)
    lo, hi = _limits(plan)
    picks = []
    share = max(1, count // 6)

    def take(mask):
        idx = np.flatnonzero(mask)
        if idx.size:
            picks.append(rng.choice(idx, size=min(share, idx.size), replace=False))

    take(np.any(den == 0, axis=1))
    take(fired.sum(axis=1) == 1)
    take(np.any(vd == lo, axis=1))
    take(np.any(vd == hi, axis=1))
    dsum = np.array([sum(int(v) for v in row) for row in den], dtype=object)
    order = np.argsort(np.array([float(v) for v in dsum]), kind="stable")
    nz = order[[float(dsum[j]) > 0 for j in order]]
    if nz.size:
        picks.append(nz[:share])
        picks.append(nz[-share:])
    exact = exact_quotients(plan, rng, count // 3) if divider == "fixed" else \
        np.zeros((0, plan.k), dtype=np.int64)
    if not picks:
        return np.vstack([exact, cand[:count - len(exact)]])
    idx = np.concatenate(picks)[:count - len(exact)]
    return np.vstack([exact, cand[idx]])


def gappy_valid(rng, count: int) -> np.ndarray:
    """``in_valid`` with random gaps: single idle cycles, bursts of both, and long pauses.

    Parameters
    ----------
    rng : numpy.random.Generator
    count : int
        Cycles; at least 2, so that the pattern has both a valid and an idle cycle (the first
        cycle is valid and, when the random draw left no gap, the last one is idle).
    """
    if count < 2:
        raise ValueError(f"count must be at least 2 (a valid and an idle cycle), not {count}")
    valid = (rng.random(count) < 0.6).astype(np.int64)
    # a few long bursts and long pauses, so the pipeline is both full and empty
    for _ in range(max(1, count // 400)):
        start = int(rng.integers(0, max(1, count - 40)))
        valid[start:start + int(rng.integers(10, 40))] = int(rng.integers(0, 2))
    valid[0] = 1
    if valid.all():
        valid[-1] = 0
    return valid


def reset_pattern(rng, count: int, latency: int) -> np.ndarray:
    """``rst`` with four resets of 1 and 3 cycles while the pipeline is full.

    One reset in each quarter of the stream, at a random place at least ``latency + 4`` cycles
    after the quarter starts and 8 before it ends, so each is followed by a clean refill.

    Parameters
    ----------
    rng : numpy.random.Generator
    count : int
        Cycles, at least ``4 * (latency + 16)``.
    latency : int
        The design's latency.
    """
    quarter = count // 4
    if quarter < latency + 16:
        raise ValueError(f"count must be at least {4 * (latency + 16)} for latency {latency}, "
                         f"not {count}")
    rst = np.zeros(count, dtype=np.int64)
    for j in range(4):
        p = int(rng.integers(j * quarter + latency + 4, (j + 1) * quarter - 8))
        rst[p:p + (1 if j % 2 == 0 else 3)] = 1
    return rst
