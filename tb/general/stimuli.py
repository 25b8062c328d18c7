"""Input sets of the general-system benches, as raw port integers (docs/numerics.md §1).

Every function returns an int64 array of shape ``(samples, k)``, column i the raw value of port
``x<i>`` in ``[-2^N, 2^N - 1]``; the benches wrap it in a :class:`tb.harness.Stimulus`
(:func:`columns`) and add valid gaps or resets where they test those. The sets are read from
the plan (:class:`golden.general.plan.GeneralPlan`): breakpoints from each MF's points (units
2^-T after the input's scaling), segment boundaries from each smooth MF's table.
"""

from __future__ import annotations

import itertools

import numpy as np

from tb.stimuli import gappy_valid, reset_pattern   # the TS-FIMM benches' patterns, reused

__all__ = ["columns", "breakpoint_codes", "breakpoints", "corners", "physical_grid",
           "uniform", "special", "gappy_valid", "reset_pattern"]


def _limits(plan) -> tuple:
    return -(1 << plan.n), (1 << plan.n) - 1


def _clip(plan, values) -> np.ndarray:
    lo, hi = _limits(plan)
    return np.unique(np.clip(np.asarray(values, dtype=np.int64), lo, hi))


def columns(raw) -> dict:
    """``{"x0": raw[:, 0], ...}``: the data of a :class:`tb.harness.Stimulus`."""
    raw = np.asarray(raw, dtype=np.int64)
    return {f"x{i}": np.ascontiguousarray(raw[:, i]) for i in range(raw.shape[1])}


def breakpoint_codes(plan, i: int) -> np.ndarray:
    """Every breakpoint of every MF of input ``i`` on the raw grid, and one code either side.

    A point P (units 2^-T) lies at ``P·2^(N-T)`` when N >= T; when N < T it may fall between
    two codes and both are taken. A smooth MF contributes its table's segment boundaries
    ``-2^N + j·2^(N+1-b)``. Clipped to the port's range (empty for an input without MFs).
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


def _sweep(plan, rng, i: int) -> np.ndarray:
    """Values another input takes while one input sits on its breakpoints: both ends, ±1/2,
    0, its own breakpoints and a few random codes."""
    lo, hi = _limits(plan)
    half = 1 << (plan.n - 1)
    fixed = [lo, -half, 0, half, hi] + list(rng.integers(lo, hi + 1, 3))
    return np.concatenate([_clip(plan, fixed), breakpoint_codes(plan, i)])


def breakpoints(plan, rng, *, per_code: int = 4) -> np.ndarray:
    """Each input at each of its breakpoint codes, ``per_code`` times, every other input drawn
    from its own sweep values (:func:`_sweep`)."""
    k = plan.k
    sweeps = [_sweep(plan, rng, j) for j in range(k)]
    rows = []
    for i in range(k):
        for b in breakpoint_codes(plan, i):
            for _ in range(per_code if k > 1 else 1):
                row = [int(sweeps[j][rng.integers(len(sweeps[j]))]) for j in range(k)]
                row[i] = int(b)
                rows.append(row)
    if not rows:                       # no input has an MF: the corners stand in
        return corners(plan)
    return np.array(rows, dtype=np.int64).reshape(-1, k)


def corners(plan, *, limit: int = 1024, rng=None) -> np.ndarray:
    """Every combination of ``-2^N, -2^N + 1, 0, 2^N - 2, 2^N - 1`` over the k inputs (5^k;
    above ``limit`` a seeded random subset of them, the all-min and all-max rows kept)."""
    lo, hi = _limits(plan)
    vals = (lo, lo + 1, 0, hi - 1, hi)
    k = plan.k
    if 5 ** k <= limit:
        return np.array(list(itertools.product(vals, repeat=k)), dtype=np.int64).reshape(-1, k)
    rng = np.random.default_rng(k) if rng is None else rng
    pick = rng.integers(0, 5, size=(limit - 2, k))
    rows = np.array(vals, dtype=np.int64)[pick]
    return np.vstack([np.full((1, k), lo), np.full((1, k), hi), rows])


def physical_grid(plan, count: int) -> np.ndarray:
    """A grid of ``G^k <= count`` points, ``G`` evenly spaced physical values over each input's
    declared range rounded to the port (``Scale.to_raw``): what a user feeds."""
    k = plan.k
    g = max(2, int(np.floor(count ** (1.0 / k) + 1e-9)))
    axes = []
    for inp in plan.inputs:
        x = np.linspace(float(inp.lo), float(inp.hi), g)
        axes.append(inp.scale.to_raw(x, plan.n))
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1).astype(np.int64)


def uniform(plan, rng, count: int) -> np.ndarray:
    """``count`` samples uniform over the whole raw box."""
    lo, hi = _limits(plan)
    return rng.integers(lo, hi + 1, size=(count, plan.k), dtype=np.int64)


def special(plan, rng, count: int, *, pool: int = 20000) -> np.ndarray:
    """Up to ``count`` samples where the arithmetic has its edge cases, picked from a random
    pool (uniform and breakpoint samples) by the golden model's trace: no rule fired for some
    output (DEN = 0, the MID value), exactly one rule fired, an output at a saturation limit,
    and the largest and smallest non-zero DEN."""
    from golden.general.model import evaluate

    cand = np.vstack([uniform(plan, rng, pool), breakpoints(plan, rng), corners(plan)])
    tr = evaluate(plan, cand, trace=True)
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
    if not picks:
        return cand[:count]
    idx = np.concatenate(picks)[:count]
    return cand[idx]
