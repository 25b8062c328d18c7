"""The compiled inner loops of the closed loops of :mod:`golden.closed_loop` (numba).

One loop over the samples of one arm, for the fixed-point controllers (:func:`run_fixed`) and
for the float64 one (:func:`run_float`). They call the controller arithmetic written once in
:mod:`golden.fuzzypi` (:func:`~golden.fuzzypi.gain_sat`, :func:`~golden.fuzzypi.im_sample`,
compiled here from the same Python functions), the plant step :func:`golden.plant.step_arm` and
the TS-FIM memo :func:`golden.tsfim_memo.lookup`. numba without fastmath: the float64 operations
are done as written, in the order written.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fuzzypi import gain_sat, im_sample
from .plant import step_arm
from .tsfim_memo import MISS, lookup

__all__ = ["DONE", "MISSED", "DIVERGED", "to_raw", "run_fixed", "pairwise_sum", "run_float",
           "mf_rows", "grid_tables"]

#: Degrees per radian, as in :func:`golden.plant.sensor_degrees`.
_DEG_PER_RAD = 180.0 / math.pi

#: What :func:`run_fixed` returns: every sample done, a TS-FIM block missing, the plant diverged.
DONE, MISSED, DIVERGED = 0, 1, 2


@njit
def to_raw(deg, lo, hi, scale):
    """θ in degrees to raw [sM.N]: ``sat(rhu(deg·scale))`` for a number that is not NaN."""
    s = deg * scale
    if s >= hi + 1.0:
        return hi
    if s < lo - 1.0:
        return lo
    low = math.floor(s)
    k = low + (s - low >= 0.5)
    return lo if k < lo else hi if k > hi else k


_gain_sat = njit(gain_sat)
_im_sample = njit(im_sample)


@njit
def run_fixed(n0, samples, per, ysp, ylo, yhi, scale, kp, ki, nbits, vmin, vmax, lsb,
              keys, slots, pool, offset, stride, shift, regs, k, x, degs, raws):
    """Advance one arm of the fixed-point loop by up to ``samples`` samples from sample n0.

    ``regs[j] = (E_prev, R_prev)`` of joint j and the plant state ``x`` are updated in place;
    sample n0 + i is recorded in ``degs[i]`` (θ in degrees) and ``raws[i]`` (raw r) when those
    have rows. Returns ``(done, status, x0, x1)``: the samples done, and for ``MISSED`` the
    (X0, X1) whose memo block must be filled before sample n0 + done is computed again.
    """
    record = degs.shape[0] > 0
    e = np.empty(3, dtype=np.int64)
    vd = np.empty(3, dtype=np.int64)
    r = np.empty(3, dtype=np.int64)
    for i in range(samples):
        seg = (n0 + i) // per
        # y = sat(rhu(θ·180/π·2^N)); E = YSP - Y; X0, X1 from the IPM; VD from the memo
        for j in range(3):
            deg = x[j] * _DEG_PER_RAD
            if deg != deg:
                return i, DIVERGED, 0, 0
            e[j] = ysp[seg, j] - to_raw(deg, ylo, yhi, scale)
            x0 = _gain_sat(kp, e[j] - regs[j, 0], nbits)
            x1 = _gain_sat(ki, e[j], nbits)
            vd[j] = lookup(keys, slots, pool, offset, stride, shift, x0, x1)
            if vd[j] == MISS:
                return i, MISSED, x0, x1
        # R = sat(VD + R_prev, vmin, vmax); the registers advance
        for j in range(3):
            r[j] = _im_sample(vd[j], regs[j, 1], vmin[j], vmax[j])[1]
            regs[j, 0] = e[j]
            regs[j, 1] = r[j]
            if record:
                degs[i, j] = x[j] * _DEG_PER_RAD
                raws[i, j] = r[j]
        # θ(n+1): the plant step with r(n)·2^-N N·m held over it
        step_arm(k, x, r[0] * lsb, r[1] * lsb, r[2] * lsb)
    return samples, DONE, 0, 0


@njit
def _degree(mf, x):
    # mf = (a, m, b, rise, fall): rise (a, m) below the split m, fall (m, b) from m
    if x < mf[1]:
        return min(max((x - mf[0]) / (mf[1] - mf[0]), 0.0), 1.0) if mf[3] > 0.0 else 1.0
    return min(max((mf[2] - x) / (mf[2] - mf[1]), 0.0), 1.0) if mf[4] > 0.0 else 1.0


@njit
def pairwise_sum(a, lo, n):
    """``a[lo:lo + n]`` summed in numpy's order (``np.add.reduce`` of float64: eight partial
    sums for up to 128 terms, halves beyond), so that the float64 loop adds its rule terms
    as :class:`golden.general.reference.FloatFuzzyPI` does, to the bit."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
        r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
        i = lo + 8
        end = lo + n - n % 8
        while i < end:
            r0 += a[i]
            r1 += a[i + 1]
            r2 += a[i + 2]
            r3 += a[i + 3]
            r4 += a[i + 4]
            r5 += a[i + 5]
            r6 += a[i + 6]
            r7 += a[i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < lo + n:
            res += a[i]
            i += 1
        return res
    half = n // 2
    half -= half % 8
    return pairwise_sum(a, lo, half) + pairwise_sum(a, lo + half, n - half)


@njit
def run_float(n0, samples, per, sp, kp, ki, vmin, vmax, mfs0, mfs1, a, b, c, regs, k, x,
              degs, torques):
    """Advance the float64 loop by ``samples`` samples from sample n0 (see :func:`run_fixed`).

    Per joint j, docs/spec.md §2 in float64 with the operations of
    :class:`golden.general.reference.FloatFuzzyPI`: e = sp - y, ed = e - e_prev,
    x0 = clip(Kp ed, -1, 1), x1 = clip(Ki e, -1, 1), vd = Σ o z / Σ o over every rule (0 where
    Σ o = 0, the sums by :func:`pairwise_sum`), r = clip(vd + r_prev, vmin, vmax);
    ``regs[j] = (e_prev, r_prev)``.
    """
    f0, f1 = mfs0.shape[0], mfs1.shape[0]
    mu1 = np.empty(f1)
    oz = np.empty(f0 * f1)
    o = np.empty(f0 * f1)
    r = np.empty(3)
    for i in range(samples):
        seg = (n0 + i) // per
        for j in range(3):
            y = x[j] * _DEG_PER_RAD
            e = sp[seg, j] - y
            x0 = min(max(kp[j] * (e - regs[j, 0]), -1.0), 1.0)
            x1 = min(max(ki[j] * e, -1.0), 1.0)
            for q in range(f1):
                mu1[q] = _degree(mfs1[q], x1)
            for p in range(f0):
                m0 = _degree(mfs0[p], x0)
                for q in range(f1):
                    g = p * f1 + q
                    o[g] = min(m0, mu1[q])
                    oz[g] = o[g] * (a[p, q] * x0 + b[p, q] * x1 + c[p, q])
            den = pairwise_sum(o, 0, f0 * f1)
            vd = pairwise_sum(oz, 0, f0 * f1) / den if den > 0.0 else 0.0
            r[j] = min(max(vd + regs[j, 1], vmin[j]), vmax[j])
            regs[j, 0] = e
            regs[j, 1] = r[j]
            degs[i, j] = y
            torques[i, j] = r[j]
        step_arm(k, x, r[0], r[1], r[2])
    return samples


def mf_rows(mfs) -> np.ndarray:
    """``(a, m, b, rise, fall)`` of each MF (:class:`golden.general.MF` of kind rt, lt or tri)
    for :func:`_degree` (a trapezoid lacks one side)."""
    rows = {"rt": lambda p: (p[0] - 1.0, p[0], p[1], 0.0, 1.0),
            "lt": lambda p: (p[0], p[1], p[1] + 1.0, 1.0, 0.0),
            "tri": lambda p: (p[0], p[1], p[2], 1.0, 1.0)}
    return np.array([rows[mf.kind](mf.params) for mf in mfs], dtype=np.float64)


def grid_tables(system) -> tuple:
    """``(mfs0, mfs1, a, b, c)`` of :func:`run_float` for a two-input system whose rules are the
    full F0 x F1 grid in row-major order (rule l F1 + k: MF l of x0 and MF k of x1, min,
    weight 1, one output driven by every rule), its MFs of kinds rt, lt, tri; ValueError
    otherwise."""
    if system.k != 2 or len(system.outputs) != 1 or system.tnorm != "min" \
            or system.defuzz != "wtaver":
        raise ValueError("the float64 loop needs a two-input, one-output min/wtaver system")
    f0, f1 = (len(i.mfs) for i in system.inputs)
    if len(system.rules) != f0 * f1 or any(m.kind not in ("rt", "lt", "tri")
                                           for i in system.inputs for m in i.mfs):
        raise ValueError("the float64 loop needs the full grid of rules over rt, lt, tri MFs")
    coef = np.empty((3, f0, f1))
    for g, r in enumerate(system.rules):
        l, k = divmod(g, f1)
        if r.antecedents != (l, k) or any(r.negated) or r.connective != "and" \
                or r.weight != 1.0 or r.consequents[0] is None:
            raise ValueError(f"the float64 loop needs rule {g + 1} to be (MF {l}, MF {k})")
        coef[:, l, k] = r.consequents[0]
    return (mf_rows(system.inputs[0].mfs), mf_rows(system.inputs[1].mfs),
            coef[0].copy(), coef[1].copy(), coef[2].copy())
