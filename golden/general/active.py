"""The active-rule precondition of a general system (docs/numerics.md §5, "Active rules").

When every input some rule reads has MFs of which, at every raw input, at most two are
non-zero and those two are adjacent in their declaration order (MF j and j + 1), and the rules
are the full grid over those inputs (every rule an ``and`` of exactly one MF per such input,
no negation, each combination exactly once, every rule driving every output), then at any
input only the rules of the 2 × 2 × … cell of MFs j_i, j_i + 1 can have a non-zero strength:
every other rule has a zero degree in its min or its product, hence O_r = 0 exactly, and adds
exactly 0 to NUM and DEN. The active machine (``hdl_gen.general_active``) computes those
cells only, and gives the SAME integers as the dense model: its golden is
:func:`golden.general.model.evaluate`. Weights are allowed (a cell selects its rule's W).

The precondition is decided exactly on the plan: the degrees of every MF at every raw input
[-2^N, 2^N - 1] (:func:`golden.general.model.degree`, the model's own arithmetic, so vertical
edges, rounding at the feet of a ramp and tables are all accounted for).

- :func:`active_violation`: None when it holds, else a one-line reason naming the input (its
  MFs and the raw input where they overlap) or the rule.
- :func:`active_grid`: the :class:`ActiveGrid` the hardware reads: the grid inputs, their MF
  counts, the rule of each MF combination and, per grid input, the :class:`InputPairs` map
  raw x -> j (the pair j, j + 1 holding every non-zero MF at x).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .model import degree
from .plan import GeneralPlan

__all__ = ["InputPairs", "ActiveGrid", "active_violation", "active_grid", "active_cells"]


@dataclass(frozen=True)
class InputPairs:
    """Which adjacent pair of MFs (j, j + 1) is active at each raw input of one input.

    ``count`` MFs (F); ``bounds`` raw inputs, increasing; ``values`` one j per interval:
    j = ``values[#{b in bounds : x >= b}]``, 0 <= j <= max(F - 2, 0). At every raw x every MF
    that is non-zero at x is MF j or j + 1 (F = 1: j = 0, the single MF). Where the choice is
    free (one or no MF non-zero) j keeps its neighbour's value, so ``bounds`` has as few
    entries as possible.
    """

    input_index: int
    count: int
    bounds: tuple
    values: tuple

    def pair(self, raw) -> np.ndarray:
        """j at raw inputs ``raw`` (int64 array)."""
        idx = np.searchsorted(np.asarray(self.bounds, dtype=np.int64),
                              np.asarray(raw, dtype=np.int64), side="right")
        return np.asarray(self.values, dtype=np.int64)[idx]


@dataclass(frozen=True)
class ActiveGrid:
    """The grid of a system that satisfies the precondition.

    ``inputs``: the inputs some rule reads, increasing (the others are don't-care in every
    rule); ``counts``: their MF counts F_g; ``rules``: ``{(mf of inputs[0], mf of inputs[1],
    …): rule index}`` for every combination; ``pairs``: an :class:`InputPairs` per grid input.
    :attr:`cells` = prod_g min(F_g, 2): 2^k for k grid inputs with two MFs or more.
    """

    inputs: tuple
    counts: tuple
    rules: dict
    pairs: tuple

    @property
    def cells(self) -> int:
        return math.prod(min(f, 2) for f in self.counts)

    def rule(self, mfs) -> int:
        """The rule of MF combination ``mfs`` (one MF index per grid input)."""
        return self.rules[tuple(mfs)]


def _check_plan(plan):
    if not isinstance(plan, GeneralPlan):
        raise TypeError(f"plan must be a GeneralPlan (golden.general.plan.make_general_plan), "
                        f"not {plan!r}")
    return plan


def _nonzero(plan: GeneralPlan, i: int, raw: np.ndarray) -> np.ndarray:
    """(MFs, raw) bool: MF j of input i non-zero at each raw input."""
    return np.stack([degree(mf, raw, plan=plan) > 0 for mf in plan.inputs[i].mfs])


def _pairs(plan: GeneralPlan, i: int, raw: np.ndarray, nz: np.ndarray) -> InputPairs:
    f = nz.shape[0]
    if f == 1:
        return InputPairs(i, 1, (), (0,))
    top = f - 2
    count = nz.sum(axis=0)
    first = np.argmax(nz, axis=0)
    # allowed j: [lo, hi] per raw input
    lo = np.where(count == 0, 0, np.where(count == 2, first, np.maximum(first - 1, 0)))
    hi = np.where(count == 0, top, np.where(count == 2, first, np.minimum(first, top)))
    change = np.flatnonzero((np.diff(lo) != 0) | (np.diff(hi) != 0)) + 1
    starts = np.concatenate([[0], change])
    bounds, values = [], []
    cur_lo, cur_hi = int(lo[0]), int(hi[0])
    for s in starts[1:]:
        a, b = int(lo[s]), int(hi[s])
        if max(a, cur_lo) <= min(b, cur_hi):
            cur_lo, cur_hi = max(a, cur_lo), min(b, cur_hi)
            continue
        values.append(cur_lo)
        bounds.append(int(raw[s]))
        cur_lo, cur_hi = a, b
    values.append(cur_lo)
    return InputPairs(i, f, tuple(bounds), tuple(values))


def _mf_violation(plan: GeneralPlan, i: int, raw: np.ndarray, nz: np.ndarray):
    count = nz.sum(axis=0)
    first = np.argmax(nz, axis=0)
    last = nz.shape[0] - 1 - np.argmax(nz[::-1], axis=0)
    bad = (count > 2) | ((count == 2) & (last != first + 1))
    if not bad.any():
        return None
    s = int(np.flatnonzero(bad)[0])
    ip = plan.inputs[i]
    on = [ip.mfs[j].name for j in np.flatnonzero(nz[:, s])]
    x = ip.scale.to_phys(np.array([raw[s]]), plan.n)
    x = float(np.asarray(x).reshape(-1)[0])
    what = ("more than two MFs" if count[s] > 2 else "two MFs that are not adjacent in "
            "their order")
    return (f"--rules active: input {ip.name!r} has {what} non-zero at raw input {raw[s]} "
            f"(x = {x!r}): {', '.join(on)}; it needs at most two adjacent MFs non-zero at every "
            f"input; use --rules all for this system")


def _grid_violation(plan: GeneralPlan):
    """The first rule-list violation (one line) and the grid inputs."""
    system = plan.system
    grid = sorted({i for rp in plan.rules for i, _, _ in rp.antecedents})
    if not grid:
        return "--rules active: no rule has an antecedent; use --rules all", grid
    names = [plan.inputs[i].name for i in grid]
    seen = {}
    for r, rp in enumerate(plan.rules):
        where = f"--rules active: rules[{r}]"
        tail = "; use --rules all for this system"
        if rp.connective != "and":
            return f"{where} is an OR rule; the active machine needs `and` rules{tail}", grid
        if any(rp.negated):
            i = next(i for i, _, neg in rp.antecedents if neg)
            return (f"{where} negates input {plan.inputs[i].name!r}; the active machine "
                    f"needs rules without negation{tail}"), grid
        if rp.inputs != tuple(grid):
            miss = [plan.inputs[i].name for i in grid if i not in rp.inputs]
            return (f"{where} has no MF of input {miss[0]!r} (don't care); the active machine "
                    f"needs one MF of every input in {', '.join(names)} in every rule"
                    f"{tail}"), grid
        for o, out in enumerate(plan.outputs):
            if system.rules[r].consequents[o] is None:
                return (f"{where} does not drive output {out.name!r}; the active machine "
                        f"needs every rule to drive every output{tail}"), grid
        key = tuple(j for _, j, _ in rp.antecedents)
        if key in seen:
            return (f"{where} repeats the MFs of rules[{seen[key]}]; the active machine needs "
                    f"each MF combination exactly once{tail}"), grid
        seen[key] = r
    counts = [len(plan.inputs[i].mfs) for i in grid]
    for key in itertools.product(*(range(f) for f in counts)):
        if key not in seen:
            cell = ", ".join(f"{plan.inputs[i].name}={plan.inputs[i].mfs[j].name}"
                             for i, j in zip(grid, key))
            return (f"--rules active: no rule for ({cell}); the active machine needs the full "
                    f"grid of every MF combination of {', '.join(names)}; use --rules all for "
                    f"this system"), grid
    return None, grid


def _raw(plan: GeneralPlan) -> np.ndarray:
    return np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64)


def _analyse(plan):
    """(reason or None, ActiveGrid or None): every check, the degrees computed once."""
    plan = _check_plan(plan)
    msg, grid = _grid_violation(plan)
    if msg is not None:
        return msg, None
    raw = _raw(plan)
    pairs = []
    for i in grid:
        nz = _nonzero(plan, i, raw)
        msg = _mf_violation(plan, i, raw, nz)
        if msg is not None:
            return msg, None
        pairs.append(_pairs(plan, i, raw, nz))
    rules = {tuple(j for _, j, _ in rp.antecedents): r for r, rp in enumerate(plan.rules)}
    return None, ActiveGrid(inputs=tuple(grid),
                            counts=tuple(len(plan.inputs[i].mfs) for i in grid),
                            rules=rules, pairs=tuple(pairs))


def active_violation(plan) -> str | None:
    """None when the active-rule precondition holds for ``plan``, else a one-line reason
    naming the rule or the input (its MFs and the raw input where they overlap)."""
    return _analyse(plan)[0]


def active_grid(plan) -> ActiveGrid:
    """The :class:`ActiveGrid` of ``plan``; a ValueError (the one-line reason of
    :func:`active_violation`) when the precondition fails."""
    msg, grid = _analyse(plan)
    if msg is not None:
        raise ValueError(msg)
    return grid


def active_cells(plan) -> int:
    """Number of active cells (rules computed per sample) of ``plan``: 2^k for k grid inputs
    of two MFs or more."""
    return active_grid(plan).cells
