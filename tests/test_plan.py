"""The width plan of v1 controllers (the general plan of their general form,
golden.general.convert.controller_plan and controller_system_plan) against brute force.

For each spec, every input value X in [-2^N, 2^N - 1] (N <= 12) goes through the integer datapath
of docs/numerics.md, written out here in numpy int64, and every intermediate must lie inside the
format the plan gives it. The ramp constants are recomputed from the doc's formulas, the claims of
the doc are checked point by point (saturation beyond the breakpoints, every ramp value is the exact
rational value rounded half up once), and for the paper's controller every ramp and every
consequent must be exact.
"""

import math
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from golden.formats import Q
from golden.general.convert import controller_plan, controller_system_plan
from golden.general.random_system import random_grid_system
from golden.plan import COEF_GUARD_BITS, MU_GUARD_BITS, Z_GUARD_BITS
from golden.spec import SpecWarning, as_v1, load_spec, paper_controller, paper_v1

SPECS = Path(__file__).resolve().parent.parent / "specs"

PAPER_NT = [(4, 2), (4, 12), (8, 4), (8, 10), (10, 6), (12, 4), (12, 12)]
RANDOM_CASES = [(seed, n, t) for seed, (n, t) in enumerate(
    [(4, 2), (5, 7), (6, 3), (7, 12), (8, 4), (8, 8), (9, 5), (10, 2), (11, 9), (12, 6),
     (12, 12), (6, 10)])]
FULL_2D_MAX_N = 8       # above this the 2-D checks use a subsample of each axis


def cases():
    out = [pytest.param(paper_v1(n=n, t=t), id=f"paper-n{n}-t{t}") for n, t in PAPER_NT]
    out += [pytest.param(as_v1(random_grid_system(1000 + s, n=n, t=t)),
                         id=f"random{s}-n{n}-t{t}")
            for s, n, t in RANDOM_CASES]
    ex = load_spec(SPECS / "example_5x3.toml")
    out += [pytest.param(ex, id="example-n12-t4"),
            pytest.param(ex.replace(n=5, t=9), id="example-n5-t9")]
    return out


# -- the datapath of docs/numerics.md, in integers ------------------------------------------

def rhu(v, s):
    """Round half up by s bits: floor((v + 2^(s-1)) / 2^s), v for s = 0."""
    return (v + (1 << (s - 1))) >> s if s > 0 else v


def all_inputs(n):
    return np.arange(-(1 << n), 1 << n, dtype=np.int64)


def ramp_stages(ramp, X, *, n, t, f):
    """(delta, delta*k, rhu(delta*k, g), mu) of one ramp at every X."""
    if ramp.direction == "fall":
        delta = ramp.hi * (1 << (f - t)) - X * (1 << (f - n))
    else:
        delta = X * (1 << (f - n)) - ramp.lo * (1 << (f - t))
    prod = delta * ramp.k
    pre = rhu(prod, ramp.g)
    return delta, prod, pre, np.clip(pre, 0, 1 << ramp.mu.frac_bits)


def mf_values(mf, X, *, n, t, f):
    """The degree of a piecewise MF: the min of its sides (docs/numerics.md §2)."""
    return np.minimum.reduce([ramp_stages(r, X, n=n, t=t, f=f)[3] for r in mf.sides])


def plan_of(spec):
    """The golden model's plan of a v1 spec (the general plan of its general form)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return controller_plan(spec.system)


def mfs(plan, i):
    return plan.inputs[i].mfs


def grid_rules(plan):
    """(l, k, RulePlan, TermPlan) of each rule: the v1 grid in row-major order."""
    out = plan.outputs[0]
    assert out.rules == tuple(range(len(plan.rules)))
    rows = []
    for rp, term in zip(plan.rules, out.terms):
        (i0, l, neg0), (i1, k, neg1) = rp.antecedents
        assert (i0, i1, neg0, neg1, rp.op, rp.weight) == (0, 1, False, False, "min", 1.0)
        rows.append((l, k, rp, term))
    return rows


def assert_holds(fmt: Q, values, what):
    values = np.asarray(values)
    lo, hi = int(values.min()), int(values.max())
    assert fmt.holds(lo) and fmt.holds(hi), f"{what}: [{lo}, {hi}] not inside {fmt}"


def axis(n, rng):
    """All inputs up to FULL_2D_MAX_N, else a subsample that keeps both ends."""
    X = all_inputs(n)
    if n <= FULL_2D_MAX_N:
        return X
    pick = np.concatenate([X[:: 1 << (n - 7)], X[:3], X[-3:], rng.choice(X, 64)])
    return np.unique(pick)


# -- constants ----------------------------------------------------------------------------------

@pytest.mark.parametrize("spec", cases())
def test_plan_constants_follow_the_doc(spec):
    ts = plan_of(spec)
    n, t = spec.n, spec.t
    assert (ts.n, ts.t, ts.f, ts.k) == (n, t, max(n, t), 2)
    assert tuple(len(mfs(ts, i)) for i in (0, 1)) == (len(spec.mfs0), len(spec.mfs1))
    assert ts.x == Q(1, n, True) and ts.vd == Q(1, n, True)
    # M and cf: N plus guard bits (the rule is checked by brute force in test_guard_bits.py)
    m, cf = ts.mu.frac_bits, ts.coef.frac_bits
    assert (m, cf) == (ts.m, ts.cf)
    assert n <= m <= n + MU_GUARD_BITS and n <= cf <= n + COEF_GUARD_BITS
    # min, no weights: the strengths are the degrees (So = M)
    assert ts.mu == Q(1, m, False) and ts.mu.max_int >= 1 << m and ts.o == ts.mu
    assert ts.so == m
    assert ts.coef.frac_bits == cf and ts.coef.signed
    assert ts.mf_const.width == 2 * t + 1 and ts.mf_const.frac_bits == t
    f = ts.f
    for i in (0, 1):
        assert len(mfs(ts, i)) == len((spec.mfs0, spec.mfs1)[i])
        for mf, mfp in zip((spec.mfs0, spec.mfs1)[i], mfs(ts, i)):
            pts = tuple(int(Fraction(p) * (1 << t)) for p in mf.points)
            assert mfp.points == pts and mfp.kind == mf.kind
            if mf.kind == "rt":
                expect = [("fall", pts[0], pts[1])]
            elif mf.kind == "lt":
                expect = [("rise", pts[0], pts[1])]
            else:
                expect = [("rise", pts[0], pts[1]), ("fall", pts[1], pts[2])]
            assert [(r.direction, r.lo, r.hi) for r in mfp.sides] == expect
            for r in mfp.sides:
                w = r.hi - r.lo
                g = f - t + 2 * w.bit_length() + 1
                assert (r.g, r.k) == (g, -((-1 << (m + t - f + g)) // w))     # k = ceil(...)
                assert r.delta.frac_bits == f and r.product.frac_bits == m + g
                assert r.mu == ts.mu
    a, b, c = tuple(np.array(getattr(spec, k)) for k in "abc")
    out = ts.outputs[0]
    rows = grid_rules(ts)
    assert [(l, k) for l, k, _, _ in rows] == [(l, k) for l in range(len(spec.mfs0))
                                               for k in range(len(spec.mfs1))]
    for l, k, _, term in rows:
        got_all = (*term.aq, term.cq)
        for got, real in zip(got_all, (a[l, k], b[l, k], c[l, k])):
            exact = Fraction(float(real)) * (1 << cf) + Fraction(1, 2)
            want = max(-(1 << cf), min((1 << cf) - 1, exact.numerator // exact.denominator))
            assert got == want and ts.coef.holds(got)
        assert term.z.frac_bits == out.zf and term.wm.frac_bits == m + out.zf
    assert out.z_shift == n + cf - out.zf and out.zf <= n + Z_GUARD_BITS
    assert out.num.frac_bits == m + out.zf and out.den.frac_bits == m and not out.den.signed


# -- MFM: every ramp at every input -------------------------------------------------------------

@pytest.mark.parametrize("spec", cases())
def test_ramps_brute_force(spec):
    ts = plan_of(spec)
    n, t, f = spec.n, spec.t, ts.f
    X = all_inputs(n)
    xf = X * (1 << (f - n))                      # x on the 2^-F grid
    m = ts.mu.frac_bits
    one = 1 << m
    for i in (0, 1):
        for mfp in mfs(ts, i):
            for r in mfp.sides:
                assert r.product.width <= 62, "int64 brute force would overflow"
                delta, prod, pre, mu = ramp_stages(r, X, n=n, t=t, f=f)
                what = f"input{i} {mfp.name} {r.direction} [{r.lo}, {r.hi}]"
                assert_holds(r.delta, delta, f"{what} delta")
                assert_holds(r.product, prod, f"{what} delta*k")
                assert_holds(ts.mu, mu, f"{what} mu")
                lo, hi = r.lo * (1 << (f - t)), r.hi * (1 << (f - t))
                below, above = xf <= lo, xf >= hi
                if r.direction == "fall":            # 1 for x <= c, 0 for x >= d
                    assert (pre[below] >= one).all() and (mu[below] == one).all(), what
                    assert (pre[above] <= 0).all() and (mu[above] == 0).all(), what
                    assert (np.diff(mu) <= 0).all(), f"{what} not monotonic"
                else:                                # 0 for x <= e, 1 for x >= f
                    assert (pre[below] <= 0).all() and (mu[below] == 0).all(), what
                    assert (pre[above] >= one).all() and (mu[above] == one).all(), what
                    assert (np.diff(mu) >= 0).all(), f"{what} not monotonic"
                # the doc's claim: mu is the exact rational E / D = delta 2^(M+T) / ((HI-LO) 2^F)
                # (the degree times 2^M) rounded half up, floor((2E + D) / 2D), then saturated
                d = (r.hi - r.lo) << f
                e = delta * (1 << (m + t))
                want = np.clip((2 * e + d) // (2 * d), 0, one)
                bad = np.flatnonzero(mu != want)
                assert bad.size == 0, (f"{what}: not the exactly rounded ramp at X = "
                                       f"{X[bad[:5]].tolist()}: {mu[bad[:5]].tolist()} != "
                                       f"{want[bad[:5]].tolist()}")


@pytest.mark.parametrize("n, t", PAPER_NT)
def test_paper_ramps_are_exact(n, t):
    ts = plan_of(paper_v1(n=n, t=t))
    X = all_inputs(n)
    for i in (0, 1):
        for mfp in mfs(ts, i):
            for r in mfp.sides:
                assert r.exact
                delta, _, _, mu = ramp_stages(r, X, n=n, t=t, f=ts.f)
                d = (r.hi - r.lo) << ts.f
                exact = np.clip(delta * (1 << (n + t)), 0, (1 << n) * d)
                assert np.array_equal(mu * d, exact), f"{mfp.name} {r.direction} not exact"


@pytest.mark.parametrize("n, t", PAPER_NT)
def test_paper_mfs_by_hand(n, t):
    """Paper MFs at every input: triangles 1 - 4|x - c|, LN / LP 1 beyond their centres."""
    ts = plan_of(paper_v1(n=n, t=t))
    X = all_inputs(n)
    one = 1 << n
    for j, mfp in enumerate(mfs(ts, 0)):
        centre = (j - 3) * (one >> 2)
        want = np.clip(one - 4 * np.abs(X - centre), 0, one)
        if j == 0:
            want = np.where(X <= centre, one, want)
        if j == 6:
            want = np.where(X >= centre, one, want)
        assert np.array_equal(mf_values(mfp, X, n=n, t=t, f=ts.f), want), mfp.name


# -- OM / OFM: rule strengths, consequents, sums ------------------------------------------------

@pytest.mark.parametrize("spec", cases())
def test_ofm_brute_force(spec):
    ts = plan_of(spec)
    out = ts.outputs[0]
    n, t, f = spec.n, spec.t, ts.f
    rng = np.random.default_rng(spec.n * 100 + spec.t)
    X0, X1 = np.meshgrid(axis(n, rng), axis(n, rng), indexing="ij")
    X0, X1 = X0.ravel(), X1.ravel()
    mu0 = [mf_values(m, X0, n=n, t=t, f=f) for m in mfs(ts, 0)]
    mu1 = [mf_values(m, X1, n=n, t=t, f=f) for m in mfs(ts, 1)]
    num = np.zeros_like(X0)
    den = np.zeros_like(X0)
    for l, k, _, term in grid_rules(ts):
        g = l * len(spec.mfs1) + k
        assert term.wm.width <= 62 and out.num.width <= 62
        o = np.minimum(mu0[l], mu1[k])
        assert_holds(ts.o, o, f"o[{g}]")
        aq, bq = term.aq
        zfull = aq * X0 + bq * X1 + (term.cq << n)
        assert_holds(term.zfull, zfull, f"zfull[{g}]")
        z = rhu(zfull, out.z_shift)
        assert_holds(term.z, z, f"z[{g}]")
        # z is monotonic in X0 and X1 and the axes keep both ends: the plan's range is tight
        assert z.min() == term.z_min and z.max() == term.z_max, f"z[{g}] range"
        wm = o * z
        assert_holds(term.wm, wm, f"a[{g}]")
        assert term.wm_min <= wm.min() and wm.max() <= term.wm_max, f"a[{g}] range"
        num += wm
        den += o
    assert_holds(out.num, num, "A (numerator)")
    assert_holds(out.den, den, "B (denominator)")
    # random specs and the paper's have no gaps, and neighbouring feet reach the neighbouring
    # centres, so some degree of each input is >= 1/2 everywhere: B > 0
    assert den.min() > 0


@pytest.mark.parametrize("n, t", PAPER_NT)
def test_paper_consequents_are_exact(n, t):
    ts = plan_of(paper_v1(n=n, t=t))
    out = ts.outputs[0]
    assert ts.cf == n and out.zf == n + 4 and out.z_shift == n - 4
    for l, k, _, term in grid_rules(ts):
        assert term.aq == (1 << (n - 4), 1 << (n - 4))
        assert term.cq * 8 == ((l - 3) + (k - 3)) * (1 << n)
    X = all_inputs(n)
    for _, _, _, term in grid_rules(ts):
        zfull = term.aq[0] * X[::13, None] + term.aq[1] * X[None, ::7] + (term.cq << n)
        assert (zfull % (1 << out.z_shift) == 0).all()


def test_plan_rejects_a_non_spec():
    with pytest.raises(TypeError, match="spec must be a FuzzySystem, not"):
        controller_plan({"n": 8})
    with pytest.raises(TypeError, match="spec must be a FuzzySystem, not"):
        controller_system_plan({"n": 8})


# -- IPM and IM widths (docs/spec.md §2, docs/numerics.md §IPM, §IM) -------------------------------------

@pytest.mark.parametrize("ymax, extra", [(180.0, 9), (1.0, 1), (0.5, 1), (2.0, 2), (3.0, 3),
                                         (1000.0, 11), (2.0 ** 20, 21)])
@pytest.mark.parametrize("n", [4, 12, 20])
def test_ipm_widths(n, ymax, extra):
    """M = N + ceil(log2(ceil(ymax))) + 1 (the offsets worked out by hand); e and ed hold every
    difference of two [sM.N] values; the gains are Kp, Ki rounded half up to N bits."""
    spec = paper_controller(n=n, ymax=ymax, kp=2000.0, ki=0.1)
    ipm = controller_system_plan(spec).ipm
    assert ipm.m == n + extra and ipm.y == Q(extra, n, True)
    lo, hi = ipm.y.min_int, ipm.y.max_int
    e_lo, e_hi = lo - hi, hi - lo
    assert ipm.e.frac_bits == n and ipm.e.holds(e_lo) and ipm.e.holds(e_hi)
    assert ipm.ed.frac_bits == n and ipm.ed.holds(e_lo - e_hi) and ipm.ed.holds(e_hi - e_lo)
    assert ipm.kp_q == 2000 << n
    assert ipm.ki_q == math.floor(Fraction(0.1) * (1 << n) + Fraction(1, 2))
    assert ipm.kp.holds(ipm.kp_q) and ipm.ki.holds(ipm.ki_q) and ipm.x == Q(1, n, True)
    # the v1 inputs have scale 1: X0 = sat(rhu(kp_q ED, N)), X1 = sat(rhu(ki_q E, N))
    assert (ipm.x0_gain.k, ipm.x0_gain.shift) == (ipm.kp_q, n)
    assert (ipm.x1_gain.k, ipm.x1_gain.shift) == (ipm.ki_q, n)


@pytest.mark.parametrize("vmin, vmax, extra", [(-0.2, 0.2, 1), (-0.35, 0.35, 1), (-1.0, 1.0, 2),
                                               (-1.5, 1.5, 3), (0.0, 0.5, 1), (-100.0, 50.0, 9)])
@pytest.mark.parametrize("n", [4, 8, 16])
def test_im_widths(n, vmin, vmax, extra):
    """G = N + ceil(log2(ceil(vmax - vmin))) + 1, at least N + 1, widened if the quantised
    limits need it; v = vd + r(n-1) fits."""
    im = controller_system_plan(paper_controller(n=n, vmin=vmin, vmax=vmax)).im
    q = lambda v: math.floor(Fraction(v) * (1 << n) + Fraction(1, 2))
    assert (im.vmin_q, im.vmax_q) == (q(vmin), q(vmax))
    assert im.r.frac_bits == n and im.r.holds(im.vmin_q) and im.r.holds(im.vmax_q)
    assert im.g_bits == im.r.width >= n + extra
    assert (im.u_shift, im.u_offset) == (0, 0) and im.u == im.vd      # the v1 output: U = VD
    if im.r.width > n + extra:                # widened: the paper's G did not hold the limits
        assert not Q(extra, n, True).holds(im.vmin_q) or not Q(extra, n, True).holds(im.vmax_q)
    vd = Q(1, n, True)
    for a in (vd.min_int, vd.max_int):
        for b in (im.vmin_q, im.vmax_q):
            assert im.v.holds(a + b)
