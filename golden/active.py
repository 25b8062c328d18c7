"""Active-rule evaluation of the TS-FIM: only the rules that can fire (at most 4 of F0·F1).

When at every input value at most two membership functions of each input are non-zero (the
*active-rule precondition*, true of the paper's controller and of every triangle partition), at
most 2 × 2 rules have a non-zero strength; the other rules add exactly 0 to both sums of
``docs/numerics.md`` §OFM, which are exact integers. So evaluating those four rules gives the
same numerator A, the same denominator B and therefore, bit for bit, the same VD as
:func:`golden.tsfim.evaluate`.

The precondition is a property of the spec, decided exactly on the integer breakpoints of the
plan (units 2^-T):

- the open support of an MF is ``(-inf, d)`` for μRT(c, d), ``(e, +inf)`` for μLT(e, f) and
  ``(a, b)`` for μT(a, m, b); outside it the degree is exactly 0 (``docs/numerics.md`` §MFM: the
  ramp is the exact rational value rounded half up and saturated, and it is <= 0 there);
- the input domain [-1, 1) is cut at every breakpoint strictly inside it into *segments*
  ``[p_s, p_(s+1))``; an MF whose support meets a segment contains all of it (its ends are
  breakpoints or outside the domain), and an MF that is non-zero at an input value x is active
  in the segment holding x (its open support contains x and a neighbourhood to the right);
- the precondition holds when no segment has more than two active MFs.

:func:`segments` gives, per input, the segment bounds and the (at most two) active MFs of each
segment with the ramp each one is on; :func:`check_active` raises :class:`ActiveRuleError`
naming the input, the MFs and the interval where three overlap. The generator's
``--rules active`` reads the same two functions.

:func:`evaluate` is the fast path: per sample the segment (a binary search on the bounds), the
two degrees of each input (the ramp ``sat(rhu(delta·k, g), 0, 2^N)`` with the constants of the
segment's ramps), the four strengths ``min(mu0, mu1)``, their consequents
``rhu(Aq X0 + Bq X1 + Cq 2^N, z_shift)``, ``A = Σ o·Z``, ``B = Σ o`` and the binary32 tail of
:mod:`golden.float32`. Where the precondition fails it falls back to :func:`golden.tsfim.evaluate`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import tsfim
from .float32 import f2fp, fdiv, fp2f
from .quotient import check_divider, fixed_quotient
from .plan import ControllerPlan, TSFIMPlan

__all__ = ["ActiveRuleError", "Slot", "InputSegments", "segments", "active_violation",
           "check_active", "holds", "evaluate", "random_active_spec"]

#: Samples per internal block.
_BLOCK = 1 << 17


class ActiveRuleError(ValueError):
    """A spec in which three membership functions of an input overlap (``--rules all`` needed)."""


@dataclass(frozen=True)
class Slot:
    """One active MF of a segment: its index in the input's MFs and the ramp it is on there.

    ``ramp`` indexes ``MFPlan.ramps`` (0 for μRT/μLT and the rise of μT, 1 for the fall of μT).
    """

    mf: int
    ramp: int


@dataclass(frozen=True)
class InputSegments:
    """The segments of one input and their active MFs.

    Attributes
    ----------
    input_index : int
        0 (x0) or 1 (x1).
    t : int
        Resolution T of the bounds.
    bounds : tuple of int
        The breakpoints strictly inside (-1, 1), sorted, distinct, units 2^-T. Segment s is
        ``[bounds[s-1], bounds[s])`` with ``bounds[-1] = -1`` and ``bounds[K] = 1``; an input x
        is in segment ``#{p in bounds : x >= p}``.
    slots : tuple of tuple of Slot
        Per segment (``len(bounds) + 1`` of them) its active MFs, in MF order; each segment
        holds 0, 1 or 2 when the precondition holds (more when it does not).
    """

    input_index: int
    t: int
    bounds: tuple
    slots: tuple

    @property
    def count(self) -> int:
        """Number of segments, ``len(bounds) + 1``."""
        return len(self.bounds) + 1

    def interval(self, s: int) -> tuple:
        """Segment ``s`` as reals ``(lo, hi)``."""
        scale = 1 << self.t
        lo = -1.0 if s == 0 else self.bounds[s - 1] / scale
        hi = 1.0 if s == len(self.bounds) else self.bounds[s] / scale
        return lo, hi


def _tsfim_plan(plan) -> TSFIMPlan:
    if isinstance(plan, ControllerPlan):
        return plan.tsfim
    if not isinstance(plan, TSFIMPlan):
        raise TypeError(f"plan must be a TSFIMPlan (or a ControllerPlan), not {plan!r}")
    return plan


def _support(mf):
    """Open support of an MF plan, integers in units 2^-T (None for an infinite end)."""
    p = mf.points
    if mf.kind == "rt":
        return None, p[1]
    if mf.kind == "lt":
        return p[0], None
    return p[0], p[2]


def _segments(mfs, t: int, input_index: int) -> InputSegments:
    one = 1 << t
    bounds = sorted({p for mf in mfs for p in mf.points if -one < p < one})
    edges = [-one] + bounds + [one]
    slots = []
    for s in range(len(edges) - 1):
        lo, hi = edges[s], edges[s + 1]
        seg = []
        for j, mf in enumerate(mfs):
            a, b = _support(mf)
            if (a is None or a < hi) and (b is None or b > lo):
                # a triangle is on its rise left of its centre m, on its fall from m on
                ramp = 1 if mf.kind == "tri" and lo >= mf.points[1] else 0
                seg.append(Slot(j, ramp))
        slots.append(tuple(seg))
    return InputSegments(input_index, t, tuple(bounds), tuple(slots))


@functools.lru_cache(maxsize=64)
def _segments_cached(plan: TSFIMPlan) -> tuple:
    return tuple(_segments(plan.mfs(i), plan.t, i) for i in (0, 1))


def segments(plan) -> tuple:
    """``(InputSegments of x0, InputSegments of x1)`` of a plan (whether or not the
    precondition holds)."""
    return _segments_cached(_tsfim_plan(plan))


def _fmt(v: float) -> str:
    return repr(float(v))


def active_violation(plan):
    """None when the precondition holds, else the one-line message of the first violation."""
    plan = _tsfim_plan(plan)
    for seg in segments(plan):
        for s, slots in enumerate(seg.slots):
            if len(slots) <= 2:
                continue
            i = seg.input_index
            mfs = plan.mfs(i)
            names = ", ".join(f"input{i}[{sl.mf}] ({mfs[sl.mf].name or mfs[sl.mf].kind})"
                              for sl in slots)
            # the interval where they all overlap: the intersection of their supports in [-1, 1)
            scale = 1 << plan.t
            lo, hi = -scale, scale
            for sl in slots:
                a, b = _support(mfs[sl.mf])
                lo = lo if a is None else max(lo, a)
                hi = hi if b is None else min(hi, b)
            return (f"rules=active needs at most two non-zero membership functions per input "
                    f"value, but {names} are all non-zero on ({_fmt(lo / scale)}, "
                    f"{_fmt(hi / scale)}); use --rules all for this spec")
    return None


def holds(plan) -> bool:
    """True when the active-rule precondition holds for ``plan``."""
    return active_violation(plan) is None


def check_active(plan) -> None:
    """Raise :class:`ActiveRuleError` (one line) unless the precondition holds for ``plan``."""
    msg = active_violation(plan)
    if msg is not None:
        raise ActiveRuleError(msg)


@dataclass(frozen=True)
class _Tables:
    shift_x: int          # X on the 2^-F grid: X << shift_x
    bounds: tuple         # per input: bounds on the 2^-F grid (int64 arrays)
    # per input, per slot (0, 1): one value per segment
    sign: tuple           # +1 rise, -1 fall, 0 no MF
    const: tuple          # delta = sign * Xf + const
    k: tuple              # slope constant (0 for no MF: degree 0)
    g: tuple              # shift
    mf: tuple             # MF index (0 for no MF: its strength is 0)
    aq: np.ndarray        # (F0, F1) coefficients
    bq: np.ndarray
    cz: np.ndarray        # (F0, F1) Cq 2^N + rounding half of z
    float_tail: bool      # A fits float64 exactly: binary32 steps on numpy float32
    a_scale: float        # 2^-(M+zf)
    b_scale: float        # 2^-M (M = plan.mu.frac_bits, N plus the guard bits)
    one: int              # 2^M, the degree 1.0


@functools.lru_cache(maxsize=64)
def _tables(plan: TSFIMPlan) -> _Tables:
    n, t, f = plan.n, plan.t, plan.f
    bounds, sign, const, k, g, mfi = [], [], [], [], [], []
    for seg in segments(plan):
        mfs = plan.mfs(seg.input_index)
        bounds.append(np.array([p << (f - t) for p in seg.bounds], dtype=np.int64))
        rows = [[(0, 0, 0, 1, 0)] * 2 for _ in range(seg.count)]
        for s, slots in enumerate(seg.slots):
            for j, sl in enumerate(slots):
                rp = mfs[sl.mf].ramps[sl.ramp]
                if rp.direction == "fall":        # delta = HI 2^(F-T) - X 2^(F-N)
                    rows[s][j] = (-1, rp.hi << (f - t), rp.k, rp.g, sl.mf)
                else:                             # delta = X 2^(F-N) - LO 2^(F-T)
                    rows[s][j] = (1, -(rp.lo << (f - t)), rp.k, rp.g, sl.mf)
        arr = np.array(rows, dtype=np.int64)      # (segments, 2, 5)
        for lst, col in zip((sign, const, k, g, mfi), range(5)):
            lst.append(tuple(np.ascontiguousarray(arr[:, j, col]) for j in (0, 1)))
    f0, f1 = plan.f0, plan.f1
    aq = np.array([r.aq for r in plan.rules], dtype=np.int64).reshape(f0, f1)
    bq = np.array([r.bq for r in plan.rules], dtype=np.int64).reshape(f0, f1)
    zs = plan.z_shift
    cz = np.array([(r.cq << n) + ((1 << (zs - 1)) if zs else 0) for r in plan.rules],
                  dtype=np.int64).reshape(f0, f1)
    return _Tables(f - n, tuple(bounds), tuple(sign), tuple(const), tuple(k), tuple(g),
                   tuple(mfi), aq, bq, cz, float_tail=plan.num.width <= 53,
                   a_scale=2.0 ** -plan.num.frac_bits, b_scale=2.0 ** -plan.den.frac_bits,
                   one=1 << plan.mu.frac_bits)


def _fast_ok(plan: TSFIMPlan) -> bool:
    if not holds(plan):
        return False
    widest = max([plan.num.width] + [r.wm.width for r in plan.rules]
                 + [rp.product.width for i in (0, 1) for mf in plan.mfs(i) for rp in mf.ramps])
    return widest <= 63


def _degrees(tb: _Tables, i: int, x: np.ndarray):
    """Segment of each sample and the degrees and MF indices of its two slots."""
    xf = x << tb.shift_x
    seg = np.searchsorted(tb.bounds[i], xf, side="right")
    one = tb.one
    mus, mfs = [], []
    for j in (0, 1):
        delta = tb.sign[i][j][seg] * xf + tb.const[i][j][seg]
        g = tb.g[i][j][seg]
        v = (delta * tb.k[i][j][seg] + (np.int64(1) << (g - 1))) >> g
        mus.append(np.clip(v, 0, one))
        mfs.append(tb.mf[i][j][seg])
    return mus, mfs


def _block(plan: TSFIMPlan, tb: _Tables, x0, x1, divider="binary32"):
    n, zs = plan.n, plan.z_shift
    (m0a, m0b), (l0a, l0b) = _degrees(tb, 0, x0)
    (m1a, m1b), (k1a, k1b) = _degrees(tb, 1, x1)
    num = np.zeros(x0.shape, dtype=np.int64)
    den = np.zeros(x0.shape, dtype=np.int64)
    for mu0, l in ((m0a, l0a), (m0b, l0b)):
        for mu1, k in ((m1a, k1a), (m1b, k1b)):
            o = np.minimum(mu0, mu1)                        # O = min(mu0_l, mu1_k)
            z = (tb.aq[l, k] * x0 + tb.bq[l, k] * x1 + tb.cz[l, k]) >> zs
            num += o * z                                    # A = sum O Z (exact)
            den += o                                        # B = sum O (exact)
    if divider == "fixed":
        return fixed_quotient(num, den, n=n, zf=plan.zf)
    if not tb.float_tail:
        q = fdiv(fp2f(num, plan.num.frac_bits), fp2f(den, plan.den.frac_bits))
        return np.where(den == 0, 0, f2fp(q, n, plan.vd)).astype(np.int64)
    # the same binary32 steps on IEEE hardware arithmetic: A and B are exact in float64
    # (|A| < 2^53) and the scalings by powers of two are exact, so the casts to float32 are the
    # RNE roundings fl32(A 2^-(M+zf)) and fl32(B 2^-M); numpy's float32 division is the IEEE
    # binary32 division (RNE). F2FP: q 2^N is exact in float64, q 2^N + 1/2 rounds only where
    # |q 2^N| < 1/2 (floor 0 either way) or where the result saturates.
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (num.astype(np.float64) * tb.a_scale).astype(np.float32)
        b = (den.astype(np.float64) * tb.b_scale).astype(np.float32)
        q = np.divide(a, b, dtype=np.float32)
        v = np.floor(q.astype(np.float64) * float(1 << n) + 0.5)
        v = np.clip(np.nan_to_num(v, nan=0.0), plan.vd.min_int, plan.vd.max_int)
    return np.where(den == 0, 0, v.astype(np.int64))


def evaluate(plan, x0, x1, *, divider: str = "binary32") -> np.ndarray:
    """VD of the TS-FIM for raw ``[sV.N]`` inputs, computing only the active rules.

    Returns exactly :func:`golden.tsfim.evaluate` ``(plan, x0, x1, divider=divider)``; where the
    active-rule precondition does not hold (or an intermediate would not fit int64) it is that
    function.

    Parameters
    ----------
    plan : TSFIMPlan or ControllerPlan
    x0, x1 : array_like of int
        Raw inputs in ``[-2^N, 2^N - 1]``, same shape (or broadcastable).
    divider : str
        ``"binary32"`` (the paper's, default) or ``"fixed"`` (:mod:`golden.quotient`).

    Returns
    -------
    numpy.ndarray of int64
        Raw ``[sV.N]`` outputs, shape of the inputs.
    """
    plan = _tsfim_plan(plan)
    check_divider(divider)
    if not _fast_ok(plan):
        return tsfim.evaluate(plan, x0, x1, divider=divider)
    x0, x1, shape = tsfim.flat_inputs(plan, x0, x1)
    tb = _tables(plan)
    parts = [_block(plan, tb, x0[i:i + _BLOCK], x1[i:i + _BLOCK], divider)
             for i in range(0, max(x0.shape[0], 1), _BLOCK)]
    return np.concatenate(parts).reshape(shape)


def random_active_spec(seed: int, *, n: int | None = None, t: int | None = None,
                       f_range=(2, 9), gaps: bool = True):
    """A random valid spec that satisfies the active-rule precondition, reproducible from ``seed``.

    Each input is a partition on the 2^-T grid: sorted centres c_0 < ... < c_(F-1) (sometimes
    reaching beyond [-1, 1]), μRT falling to 0 by c_1, triangles inside (c_(j-1), c_(j+1)),
    μLT rising from c_(F-2) on; so at most two MFs meet anywhere. With ``gaps`` some feet stop
    short of the neighbouring centre (the spec then warns of gaps). Coefficients: either a few
    shared (A, B) pairs (shift-add consequents) or independent values, C independent.
    """
    from .spec import N_RANGE, T_RANGE, ControllerSpec, MembershipFunction

    rng = np.random.default_rng(seed)
    n = int(rng.integers(N_RANGE[0], N_RANGE[1] + 1)) if n is None else n
    t = int(rng.integers(T_RANGE[0], T_RANGE[1] + 1)) if t is None else t
    scale = 1 << t
    reach = 1 + int(rng.integers(0, 2)) * max(1, scale // 4)    # sometimes beyond [-1, 1]
    grid = np.arange(-scale - reach + 1, scale + reach)
    fmax = min(f_range[1], len(grid))

    def partition():
        f = int(rng.integers(f_range[0], fmax + 1))
        c = np.sort(rng.choice(grid, size=f, replace=False)).tolist()

        def inner(lo, hi, edge):
            # a foot in [lo, hi] on the grid: the neighbouring centre, or short of it
            if gaps and rng.random() < 0.25 and hi - lo > 1:
                return int(rng.integers(lo + 1, hi)) if edge == "lo" else int(
                    rng.integers(lo + 1, hi))
            return lo if edge == "lo" else hi

        mfs = [MembershipFunction("rt", (c[0] / scale, inner(c[0], c[1], "hi") / scale), "M0")]
        for j in range(1, f - 1):
            a = inner(c[j - 1], c[j], "lo")
            b = inner(c[j], c[j + 1], "hi")
            mfs.append(MembershipFunction("tri", (a / scale, c[j] / scale, b / scale), f"M{j}"))
        mfs.append(MembershipFunction("lt", (inner(c[-2], c[-1], "lo") / scale, c[-1] / scale),
                                      f"M{f - 1}"))
        return tuple(mfs)

    mfs0, mfs1 = partition(), partition()
    shape = (len(mfs0), len(mfs1))
    if rng.random() < 0.5:
        pairs = rng.uniform(-0.999, 0.999, size=(int(rng.integers(1, 4)), 2))
        pick = rng.integers(0, len(pairs), size=shape)
        a, b = pairs[pick, 0], pairs[pick, 1]
        if rng.random() < 0.5:            # short binary fractions: exact consequents
            a, b = np.round(a * 16) / 16, np.round(b * 16) / 16
    else:
        a, b = (rng.uniform(-0.999, 0.999, size=shape) for _ in range(2))
    c = rng.uniform(-0.999, 0.999, size=shape)
    import warnings
    from .spec import SpecWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return ControllerSpec(n=n, t=t, mfs0=mfs0, mfs1=mfs1, a=a, b=b, c=c)
