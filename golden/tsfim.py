"""Bit-exact model of the TS-FIM (paper §4.2), integer numpy, vectorised over samples.

Implements ``docs/numerics.md`` §TS-FIM stage by stage on the raw integers of the width plan
(:class:`golden.plan.TSFIMPlan`):

- MFM: every ramp ``sat(rhu(delta * k, g), 0, 2^M)`` (M = ``plan.mu.frac_bits``, N plus the
  plan's guard bits); triangles pick the rise below the centre;
- OM: ``O_g = min(mu0_l, mu1_k)``, ``g = l * F1 + k``;
- OFM: ``Z_g = rhu(Aq X0 + Bq X1 + Cq 2^N, z_shift)``, ``a_g = O_g Z_g``, ``A = sum a_g``,
  ``B = sum O_g`` (exact), then FP2F, the binary32 division (RNE) and F2FP
  (round half up, saturate to ``[sV.N]``); ``VD = 0`` where ``B = 0``.

:func:`evaluate` returns VD; :func:`trace` returns every intermediate signal for testbenches;
:class:`SampleEvaluator` computes one sample at a time in Python integers (closed loops).
"""

from __future__ import annotations

import functools
import operator

import numpy as np

from .quotient import check_divider, fixed_quotient_int, quotient
from .plan import ControllerPlan, MFPlan, RampPlan, TSFIMPlan
from .quantise import check_raw, rhu, sat

__all__ = ["TRACE_KEYS", "ramp", "membership", "memberships", "evaluate", "trace",
           "SampleEvaluator", "flat_inputs"]

#: Keys of the dictionary returned by :func:`trace`, in datapath order.
TRACE_KEYS = ("x0", "x1", "mu0", "mu1", "o", "z", "wm", "num", "den",
              "a_f32", "b_f32", "q_f32", "vd")

#: Samples per internal block (keeps the (samples, rules) arrays small).
_BLOCK_ELEMENTS = 1 << 21


def _tsfim_plan(plan) -> TSFIMPlan:
    if isinstance(plan, ControllerPlan):
        return plan.tsfim
    if not isinstance(plan, TSFIMPlan):
        raise TypeError(f"plan must be a TSFIMPlan (or a ControllerPlan), not {plan!r}")
    # (ramp products wider than int64 are computed on Python integers, see ramp())
    widest = max([plan.num.width] + [r.wm.width for r in plan.rules])
    if widest > 63:
        raise ValueError(f"plan needs {widest}-bit intermediates; the int64 model holds 63")
    return plan


def ramp(rp: RampPlan, x: np.ndarray, *, n: int, t: int, f: int) -> np.ndarray:
    """One linear side of a membership function: ``sat(rhu(delta * k, g), 0, 2^M)``, M the
    fractional bits of the plan's ``mu`` (N plus its guard bits)."""
    xf = x << (f - n)                                   # X on the 2^-F grid
    if rp.direction == "fall":
        delta = (rp.hi << (f - t)) - xf                 # d - x
    else:
        delta = xf - (rp.lo << (f - t))                 # x - e
    if rp.product.width > 63:
        # very wide ramps (breakpoints far outside [-1, 1]) need products beyond int64
        prod = delta.astype(object) * rp.k
        return sat(rhu(prod, rp.g), 0, 1 << rp.mu.frac_bits).astype(np.int64)
    return sat(rhu(delta * rp.k, rp.g), 0, 1 << rp.mu.frac_bits)


def membership(mf: MFPlan, x: np.ndarray, *, n: int, t: int, f: int) -> np.ndarray:
    """Membership degree ``[u(M+1).M]`` (the plan's ``mu``) of one MF (μRT, μLT or μT) for raw
    inputs ``x``."""
    kw = dict(n=n, t=t, f=f)
    if mf.kind in ("rt", "lt"):
        return ramp(mf.ramps[0], x, **kw)
    rise = ramp(mf.ramps[0], x, **kw)
    fall = ramp(mf.ramps[1], x, **kw)
    # μT = μLT(a, m) where x < m, else μRT(m, b)
    return np.where((x << (f - n)) < (mf.split << (f - t)), rise, fall)


def memberships(plan, x, *, input_index: int) -> np.ndarray:
    """MFG-i: degrees of every MF of input ``input_index`` (0 or 1), shape (samples, F_i)."""
    plan = _tsfim_plan(plan)
    i = input_index
    if i not in (0, 1):
        raise ValueError(f"input_index must be 0 or 1, not {i!r}")
    x = check_raw(f"x{i}", x, plan.x).reshape(-1)
    mfs = plan.mfs(i)
    return np.stack([membership(mf, x, n=plan.n, t=plan.t, f=plan.f) for mf in mfs], axis=1)


def _coefficients(plan: TSFIMPlan):
    aq = np.array([r.aq for r in plan.rules], dtype=np.int64)
    bq = np.array([r.bq for r in plan.rules], dtype=np.int64)
    cq = np.array([r.cq for r in plan.rules], dtype=np.int64)
    return aq, bq, cq


def _block(plan: TSFIMPlan, x0: np.ndarray, x1: np.ndarray, keep: bool,
           divider: str = "binary32") -> dict:
    n = plan.n
    s = x0.shape[0]
    mu0 = np.stack([membership(mf, x0, n=n, t=plan.t, f=plan.f) for mf in plan.mfs0], axis=1)
    mu1 = np.stack([membership(mf, x1, n=n, t=plan.t, f=plan.f) for mf in plan.mfs1], axis=1)
    # OM: O_g = min(mu0_l, mu1_k), g = l*F1 + k
    o = np.minimum(mu0[:, :, None], mu1[:, None, :]).reshape(s, plan.f0 * plan.f1)
    # OFM consequents: Z_g = rhu(Aq X0 + Bq X1 + Cq 2^N, z_shift); the products are formed once
    # per distinct (Aq, Bq) pair, the half LSB of the rounding is folded into the constant
    aq, bq, cq = _coefficients(plan)
    pairs, which = np.unique(np.stack([aq, bq], axis=1), axis=0, return_inverse=True)
    lin = x0[:, None] * pairs[:, 0] + x1[:, None] * pairs[:, 1]
    zs = plan.z_shift
    const = (cq << n) + ((1 << (zs - 1)) if zs else 0)
    z = (lin[:, which.reshape(-1)] + const) >> zs
    # WM-g: a_g = O_g Z_g; NM: A = sum a_g; DM: B = sum O_g (all exact)
    wm = o * z
    num = wm.sum(axis=1)
    den = o.sum(axis=1)
    # the quotient (golden.quotient): binary32 = FP2F, binary32 division (RNE), F2FP (rhu + sat
    # to [sV.N]); fixed = sat(rhu(A 2^N / (B 2^zf))); VD = 0 where B = 0
    qt = quotient(num, den, n=n, zf=plan.zf, vd_q=plan.vd, divider=divider,
                  den_frac=plan.den.frac_bits)
    a_f32, b_f32, q_f32, vd = qt["a_f32"], qt["b_f32"], qt["q_f32"], qt["vd"]
    out = {"vd": vd}
    if keep:
        out.update(x0=x0, x1=x1, mu0=mu0, mu1=mu1, o=o, z=z, wm=wm, num=num, den=den,
                   a_f32=a_f32, b_f32=b_f32, q_f32=q_f32)
    return out


def flat_inputs(plan: TSFIMPlan, x0, x1) -> tuple:
    """``(x0, x1, shape)``: the raw ``[sV.N]`` inputs checked against ``plan.x``, broadcast to
    one shape and flattened to contiguous int64 arrays, and that shape."""
    x0 = check_raw("x0", x0, plan.x)
    x1 = check_raw("x1", x1, plan.x)
    if x0.shape != x1.shape:
        try:
            x0, x1 = np.broadcast_arrays(x0, x1)
        except ValueError:
            raise ValueError(f"x0 and x1 must have the same shape, not {x0.shape} and "
                             f"{x1.shape}") from None
    shape = x0.shape
    return (np.ascontiguousarray(x0, dtype=np.int64).reshape(-1),
            np.ascontiguousarray(x1, dtype=np.int64).reshape(-1), shape)


def _run(plan, x0, x1, keep, divider="binary32"):
    plan = _tsfim_plan(plan)
    check_divider(divider)
    x0, x1, shape = flat_inputs(plan, x0, x1)
    step = max(256, _BLOCK_ELEMENTS // (plan.f0 * plan.f1))
    parts = [_block(plan, x0[i:i + step], x1[i:i + step], keep, divider)
             for i in range(0, max(x0.shape[0], 1), step)]
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return out, shape


def evaluate(plan, x0, x1, *, divider: str = "binary32") -> np.ndarray:
    """VD of the TS-FIM for raw ``[sV.N]`` inputs.

    Parameters
    ----------
    plan : TSFIMPlan or ControllerPlan
        The width plan (``golden.plan.make_plan(spec).tsfim``).
    x0, x1 : array_like of int
        Raw inputs, integers in ``[-2^N, 2^N - 1]``, same shape (or broadcastable).
    divider : str
        ``"binary32"`` (the paper's, default) or ``"fixed"`` (see :mod:`golden.quotient`).

    Returns
    -------
    numpy.ndarray of int64
        Raw ``[sV.N]`` outputs, shape of the inputs.
    """
    out, shape = _run(plan, x0, x1, keep=False, divider=divider)
    return out["vd"].reshape(shape)


def trace(plan, x0, x1, *, divider: str = "binary32") -> dict:
    """Every stage of the TS-FIM for raw ``[sV.N]`` inputs (flattened to S samples).

    Returns
    -------
    dict of numpy.ndarray
        ``x0``, ``x1`` (S,); ``mu0`` (S, F0) and ``mu1`` (S, F1) membership degrees;
        ``o``, ``z``, ``wm`` (S, R) rule strengths, consequents and weighted consequents
        (rule g = l F1 + k); ``num`` (S,) numerator A, ``den`` (S,) denominator B (int64);
        ``a_f32``, ``b_f32``, ``q_f32`` (S,) uint32 binary32 patterns of A, B and A/B;
        ``vd`` (S,) output. Where B = 0, ``q_f32`` is the quiet NaN of 0/0 and ``vd`` is 0.
        With ``divider="fixed"`` the three binary32 patterns are 0 (that divider has none).
    """
    out, _ = _run(plan, x0, x1, keep=True, divider=divider)
    return {k: out[k] for k in TRACE_KEYS}


def _fl32_scaled(value: int, frac_bits: int):
    """``fl32(value 2^-frac_bits)`` as ``(m, e)``, value = m 2^e, |m| < 2^24 (RNE); (0, 0) for 0."""
    if value == 0:
        return 0, 0
    mag = abs(value)
    over = mag.bit_length() - 24
    if over > 0:
        kept, rem = mag >> over, mag & ((1 << over) - 1)
        half = 1 << (over - 1)
        if rem > half or (rem == half and kept & 1):
            kept += 1
        mag, shift = kept, over
    else:
        shift = 0
    return (-mag if value < 0 else mag), shift - frac_bits


class SampleEvaluator:
    """The TS-FIM of ``docs/numerics.md`` for one sample at a time, in Python integers.

    A second, scalar implementation of the same contract as :func:`evaluate` (which is
    vectorised over samples): it skips rules whose strength is 0 and does the binary32
    steps on (significand, exponent) pairs, so a closed-loop simulation can call it once per
    sample cheaply. The tests check that both give the same VD.

    Two optional accelerations return the same values: ``table_rows`` precomputes, with
    :func:`evaluate`, the outputs for every X1 at the given X0 values (in a Fuzzy-PI loop with a
    large Kp, X0 is nearly always saturated or 0), and ``memo`` keeps the last results in an
    LRU cache.

    Parameters
    ----------
    plan : TSFIMPlan or ControllerPlan
        The width plan.
    table_rows : sequence of int, optional
        Raw X0 values whose whole row (all 2^(N+1) values of X1) is tabulated.
    memo : int, optional
        Size of the LRU cache of other (X0, X1) pairs; 0 (default) disables it.
    divider : str, optional
        ``"binary32"`` (default) or ``"fixed"`` (:mod:`golden.quotient`).
    """

    def __init__(self, *, plan, table_rows=(), memo: int = 0, divider: str = "binary32"):
        plan = _tsfim_plan(plan)
        self._plan = plan
        self._divider = check_divider(divider)
        if isinstance(memo, bool) or not isinstance(memo, (int, np.integer)) or memo < 0:
            raise ValueError(f"memo must be a non-negative integer, not {memo!r}")
        x_all = np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64)
        self._rows = {}
        for x0 in table_rows:
            x0 = operator.index(x0)
            if not plan.x.holds(x0):
                raise ValueError(f"table_rows must hold raw X0 values in [{plan.x.min_int}, "
                                 f"{plan.x.max_int}], not {x0}")
            self._rows[x0] = evaluate(plan, np.full_like(x_all, x0), x_all, divider=divider)
        self._compute = (functools.lru_cache(maxsize=int(memo))(self._evaluate) if memo
                         else self._evaluate)
        n, t, f = plan.n, plan.t, plan.f
        self._shift_x = f - n

        def ramps(mf):
            out = []
            for rp in mf.ramps:
                out.append((rp.direction == "fall", rp.lo << (f - t), rp.hi << (f - t),
                            rp.k, rp.g))
            return tuple(out)

        self._mfs = tuple(tuple((mf.kind == "tri", mf.split << (f - t) if mf.kind == "tri"
                                 else 0, ramps(mf)) for mf in plan.mfs(i)) for i in (0, 1))
        self._rules = tuple((r.aq, r.bq, r.cq << n) for r in plan.rules)
        self._f1 = plan.f1
        self._one = 1 << plan.mu.frac_bits

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    def _mu(self, i, x):
        xf = x << self._shift_x
        one = self._one
        out = []
        for tri, split, rps in self._mfs[i]:
            fall, lo, hi, k, g = rps[1] if tri and xf >= split else rps[0]
            delta = hi - xf if fall else xf - lo
            v = (delta * k + (1 << (g - 1))) >> g
            out.append(0 if v < 0 else one if v > one else v)
        return out

    def __call__(self, x0: int, x1: int) -> int:
        """VD (raw ``[sV.N]``) for raw ``[sV.N]`` integers ``x0``, ``x1``."""
        plan = self._plan
        lo, hi = plan.x.min_int, plan.x.max_int
        x0, x1 = operator.index(x0), operator.index(x1)     # Python ints: no overflow
        if not (lo <= x0 <= hi and lo <= x1 <= hi):
            raise ValueError(f"x0, x1 must be in [{lo}, {hi}], not {x0}, {x1}")
        row = self._rows.get(x0)
        if row is not None:
            return int(row[x1 - lo])
        return self._compute(x0, x1)

    def _evaluate(self, x0: int, x1: int) -> int:
        plan = self._plan
        lo, hi = plan.x.min_int, plan.x.max_int
        mu0 = self._mu(0, x0)
        mu1 = self._mu(1, x1)
        f1, zs = self._f1, plan.z_shift
        half_z = (1 << (zs - 1)) if zs else 0
        num = den = 0
        for l, m0 in enumerate(mu0):
            if not m0:
                continue
            for k, m1 in enumerate(mu1):
                o = m0 if m0 < m1 else m1
                if not o:
                    continue
                aq, bq, c = self._rules[l * f1 + k]
                z = (aq * x0 + bq * x1 + c + half_z) >> zs
                num += o * z
                den += o
        if den == 0:
            return 0
        n = plan.n
        if self._divider == "fixed":
            return fixed_quotient_int(num, den, n=n, zf=plan.zf)
        ma, ea = _fl32_scaled(num, plan.num.frac_bits)
        mb, eb = _fl32_scaled(den, plan.den.frac_bits)
        if ma == 0:
            return 0
        # q = fl32(ma/mb 2^(ea-eb)): 24-bit quotient by integer division, RNE with sticky
        mag = abs(ma)
        sh = 26 + mb.bit_length() - mag.bit_length()
        quo, rem = divmod(mag << sh, mb)
        over = quo.bit_length() - 24
        kept, low = quo >> over, quo & ((1 << over) - 1)
        half = 1 << (over - 1)
        if low > half or (low == half and (rem or kept & 1)):
            kept += 1
        e = ea - eb - sh + over + n          # q 2^N = kept 2^e
        # F2FP: floor(q 2^N + 1/2) towards +inf, then saturate
        v = -kept if ma < 0 else kept
        if e >= 0:
            r = v << min(e, 40)
        else:
            r = (v + (1 << (-e - 1))) >> -e
        return lo if r < lo else hi if r > hi else r
