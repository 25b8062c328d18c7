"""Input sets of the TS-FIMM benches, as raw ``[sV.N]`` integers.

Every function returns two equal-length int64 arrays ``(x0, x1)``; the benches wrap them in a
:class:`tb.harness.Stimulus` (and add valid gaps or resets where they test those).
"""

from __future__ import annotations

import numpy as np

from golden.quantise import to_fixed

__all__ = ["breakpoint_values", "sweep_values", "breakpoints", "mse_grid", "corners",
           "uniform", "gappy_valid", "reset_pattern"]

#: Points per axis of the MSE grid (docs/spec.md §4: a 100 x 100 grid of linspace(-1, 1, 100)).
GRID_POINTS = 100


def _clip(plan, values):
    x = plan.x
    return np.unique(np.clip(np.asarray(values, dtype=np.int64), x.min_int, x.max_int))


def breakpoint_values(plan, i: int) -> np.ndarray:
    """Every MF breakpoint of input ``i`` on the input grid, and one LSB either side.

    A breakpoint p (units 2^-T) lies at ``p * 2^(N-T)`` on the input grid when N >= T; when
    N < T it may fall between two input codes, and both neighbours are taken. Values are clipped
    to ``[sV.N]`` (a breakpoint at 1.0 becomes 1 - 2^-N).
    """
    n, t = plan.n, plan.t
    codes = []
    for mf in plan.inputs[i].mfs:
        for p in mf.points:
            if n >= t:
                centres = [p << (n - t)]
            else:
                lo = p >> (t - n)                       # floor(p * 2^(N-T))
                centres = [lo, lo + 1] if lo << (t - n) != p else [lo]
            for c in centres:
                codes += [c - 1, c, c + 1]
    return _clip(plan, codes)


def sweep_values(plan, rng, extra: int = 3) -> np.ndarray:
    """A few values for the other input: both ends, +-1/2, 0 and ``extra`` random codes."""
    x = plan.x
    half = 1 << (plan.n - 1)
    fixed = [x.min_int, -half, 0, half, x.max_int]
    return _clip(plan, fixed + list(rng.integers(x.min_int, x.max_int + 1, extra)))


def breakpoints(plan, rng) -> tuple:
    """Each input at each of its breakpoints (+-1 LSB), the other swept over a few values."""
    x0, x1 = [], []
    for i in (0, 1):
        sweep = sweep_values(plan, rng)
        for b in breakpoint_values(plan, i):
            for s in sweep:
                (x0 if i == 0 else x1).append(b)
                (x1 if i == 0 else x0).append(s)
    return np.array(x0, dtype=np.int64), np.array(x1, dtype=np.int64)


def mse_grid(plan) -> tuple:
    """The 100 x 100 MSE grid rounded to ``[sV.N]`` (``golden.quantise.to_fixed``), x0 major."""
    axis = to_fixed(np.linspace(-1.0, 1.0, GRID_POINTS), plan.x)
    x0, x1 = np.meshgrid(axis, axis, indexing="ij")
    return x0.ravel(), x1.ravel()


def corners(plan) -> tuple:
    """Saturation corners: -1 and 1 - 2^-N on each input, against each other, 0 and +-1 LSB."""
    x = plan.x
    edge = [x.min_int, x.min_int + 1, x.max_int - 1, x.max_int]
    others = edge + [0]
    pairs = [(a, b) for a in edge for b in others] + [(b, a) for a in edge for b in others]
    pairs = list(dict.fromkeys(pairs))
    return (np.array([p[0] for p in pairs], dtype=np.int64),
            np.array([p[1] for p in pairs], dtype=np.int64))


def uniform(plan, rng, count: int) -> tuple:
    """``count`` samples uniform over the whole input range."""
    x = plan.x
    return (rng.integers(x.min_int, x.max_int + 1, count, dtype=np.int64),
            rng.integers(x.min_int, x.max_int + 1, count, dtype=np.int64))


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
