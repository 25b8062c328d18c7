"""The active-rule precondition of the paper's machine (``hdl_gen.active``, ``--rules active``).

When at every input value at most two membership functions of each input are non-zero (the
*active-rule precondition*, true of the paper's controller and of every triangle partition), at
most 2 × 2 rules have a non-zero strength; the other rules add exactly 0 to both sums of
``docs/numerics.md`` §OFM, which are exact integers, so computing those four rules gives the
same VD as computing them all. The golden model of either machine is the one model,
:func:`golden.general.model.evaluate` (a v1 spec through
:func:`golden.general.convert.controller_plan`); this module holds only the precondition and
the segment tables that the v1 active machine (``hdl_gen.active``) is built from, and goes with
that machine.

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
naming the input, the MFs and the interval where three overlap. :func:`random_active_spec`
draws specs that satisfy it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .plan import ControllerPlan, TSFIMPlan

__all__ = ["ActiveRuleError", "Slot", "InputSegments", "segments", "active_violation",
           "check_active", "holds", "random_active_spec"]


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
