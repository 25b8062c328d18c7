"""The golden TS-FIM memoised on (X0, X1): the one cache of the per-sample controllers.

:class:`MemoTSFIM` keeps the output of a two-input system, ``VD =
golden.general.model.evaluate_pair(plan, X0, X1)``, in blocks of consecutive X1 values, each
block computed by one call of the golden model, so every VD it returns is a value of
:func:`golden.general.model.evaluate`. Its table is numpy arrays (an open-addressing
hash of the block keys and a pool of blocks), read by the compiled :func:`lookup` both from
Python (:meth:`MemoTSFIM.__call__`) and from the compiled closed loop of
:mod:`golden.closed_loop`, which asks Python to :meth:`~MemoTSFIM.fill` a block it misses.
"""

from __future__ import annotations

import operator

import numpy as np
from numba import njit

from .general.model import evaluate_pair
from .general.plan import GeneralPlan
from .plan import GeneralControllerPlan
from .quotient import check_divider
from .validate import check_int

__all__ = ["MISS", "lookup", "MemoTSFIM"]

#: What :func:`lookup` returns for a block not filled yet (no VD is this small).
MISS = -(1 << 62)


@njit
def _find(keys, key):
    """Index of ``key`` in the hash ``keys`` (linear probing), or of the free slot for it."""
    mask = keys.shape[0] - 1
    h = (key ^ (key >> 29)) & 0x7FFFFFFF
    h = ((h ^ (h >> 16)) * 0x45D9F3B) & 0x7FFFFFFF
    h = ((h ^ (h >> 16)) * 0x45D9F3B) & 0x7FFFFFFF
    h = (h ^ (h >> 16)) & mask
    while keys[h] != key and keys[h] >= 0:
        h = (h + 1) & mask
    return h


@njit
def lookup(keys, slots, pool, offset, stride, shift, x0, x1):
    """VD of (X0, X1) from the arrays of a :class:`MemoTSFIM` (:attr:`~MemoTSFIM.arrays`), or
    :data:`MISS` when its block is not filled.

    The block key is ``(X0 + 2^N)·stride + ((X1 + 2^N) >> shift)``; ``keys`` hashes it to the
    index of the block in ``pool`` (``slots``), and the VD sits at ``(X1 + 2^N) mod 2^shift``
    in that block.
    """
    i = x1 + offset
    h = _find(keys, (x0 + offset) * stride + (i >> shift))
    if keys[h] < 0:
        return MISS
    return pool[slots[h], i & ((1 << shift) - 1)]


class MemoTSFIM:
    """The golden TS-FIM, ``VD = golden.general.model.evaluate_pair(plan, X0, X1)``, memoised on
    (X0, X1).

    The table is filled lazily in blocks: the first look-up of (X0, X1) evaluates, in one call
    of the golden model, the ``block`` consecutive X1 values of the aligned block that holds
    X1, at that X0. Paper §4.2, ``docs/numerics.md`` §TS-FIM. Latency: none (a model). Cost:
    one vectorised evaluation per block first touched; a hit is three array reads
    (:func:`lookup`).

    Parameters
    ----------
    plan : GeneralPlan or GeneralControllerPlan
        The plan of a system with two inputs and one output (a v1 controller's:
        :func:`golden.general.convert.controller_plan`), or a Fuzzy-PI plan around one.
    block : int, optional
        X1 values per block, a power of two from 1 to 2^(N+1); default 2^(N-6), at least 16
        (a block costs about one call overhead of ``evaluate`` plus its samples; this size
        balances the two for the loop of docs/spec.md §6).
    divider : str, optional
        The quotient, ``"binary32"`` (the paper's, default) or ``"fixed"``.
    """

    def __init__(self, *, plan, block: int | None = None, divider: str = "binary32"):
        if isinstance(plan, GeneralControllerPlan):
            plan = plan.tsfim
        if not isinstance(plan, GeneralPlan) or plan.k != 2 or len(plan.outputs) != 1:
            raise TypeError(f"plan must be the GeneralPlan of a system with two inputs and one "
                            f"output (or a GeneralControllerPlan), not {plan!r}")
        self._divider = check_divider(divider)
        n = plan.n
        if block is None:
            block = min(max(16, 1 << max(n - 6, 0)), 1 << (n + 1))
        block = check_int("block", block, 1, 1 << (n + 1))
        if block & (block - 1):
            raise ValueError(f"block must be a power of two in [1, {1 << (n + 1)}], "
                             f"not {block}")
        self._plan = plan
        self._block = block
        self._shift = block.bit_length() - 1
        self._offset = 1 << n                           # X + 2^N >= 0
        self._stride = (1 << (n + 1)) >> self._shift    # blocks per X0 row
        self._lo, self._hi = plan.x.min_int, plan.x.max_int
        self._keys = np.full(64, -1, dtype=np.int64)
        self._slots = np.zeros(64, dtype=np.int64)
        self._pool = np.zeros((16, block), dtype=np.int64)
        self._n_blocks = 0

    @property
    def plan(self) -> GeneralPlan:
        """The system's plan."""
        return self._plan

    @property
    def divider(self) -> str:
        """The quotient of the model."""
        return self._divider

    @property
    def block(self) -> int:
        """X1 values per block."""
        return self._block

    @property
    def blocks(self) -> int:
        """Blocks evaluated so far."""
        return self._n_blocks

    @property
    def evaluated(self) -> int:
        """Samples evaluated by the golden model so far."""
        return self._n_blocks * self._block

    @property
    def arrays(self) -> tuple:
        """``(keys, slots, pool, offset, stride, shift)``: the arguments of :func:`lookup`
        before X0, X1.

        The arrays are replaced (grown) by :meth:`fill`; read them again after a fill.
        """
        return (self._keys, self._slots, self._pool, self._offset, self._stride,
                self._shift)

    def _check(self, x0, x1):
        lo, hi = self._lo, self._hi
        if not (lo <= x0 <= hi and lo <= x1 <= hi):
            raise ValueError(f"x0, x1 must be in [{lo}, {hi}], not {x0}, {x1}")

    def fill(self, x0: int, x1: int) -> None:
        """Evaluate (with the golden model) and store the block of (X0, X1)."""
        x0, x1 = operator.index(x0), operator.index(x1)
        self._check(x0, x1)
        b = (x1 + self._offset) >> self._shift
        key = (x0 + self._offset) * self._stride + b
        h = _find(self._keys, key)
        if self._keys[h] == key:
            return
        if 2 * (self._n_blocks + 1) > self._keys.shape[0]:     # keep the hash half empty
            keys, slots = self._keys, self._slots
            self._keys = np.full(2 * keys.shape[0], -1, dtype=np.int64)
            self._slots = np.zeros(2 * keys.shape[0], dtype=np.int64)
            for old in np.flatnonzero(keys >= 0).tolist():
                g = _find(self._keys, keys[old])
                self._keys[g], self._slots[g] = keys[old], slots[old]
            h = _find(self._keys, key)
        if self._n_blocks == self._pool.shape[0]:
            self._pool = np.concatenate([self._pool, np.zeros_like(self._pool)])
        start = (b << self._shift) - self._offset
        x1s = np.arange(start, start + self._block, dtype=np.int64)
        self._pool[self._n_blocks] = evaluate_pair(
            self._plan, np.full(self._block, x0, dtype=np.int64), x1s, divider=self._divider)
        self._keys[h], self._slots[h] = key, self._n_blocks
        self._n_blocks += 1

    def __call__(self, x0: int, x1: int) -> int:
        """VD (raw [sV.N]) for raw [sV.N] integers X0, X1."""
        x0, x1 = operator.index(x0), operator.index(x1)
        self._check(x0, x1)
        vd = lookup(*self.arrays, x0, x1)
        if vd == MISS:
            self.fill(x0, x1)
            vd = lookup(*self.arrays, x0, x1)
        return int(vd)
