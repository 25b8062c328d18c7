"""The width plan against brute force.

For each spec, every input value X in [-2^N, 2^N - 1] (N <= 12) goes through the integer datapath
of docs/numerics.md, written out here in numpy int64, and every intermediate must lie inside the
format the plan gives it. The ramp constants are recomputed from the doc's formulas, the claims of
the doc are checked point by point (saturation beyond the breakpoints, every ramp value is the exact
rational value rounded half up once), and for the paper's controller every ramp and every
consequent must be exact.
"""

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from golden.formats import Q
from golden.plan import COEF_GUARD_BITS, MU_GUARD_BITS, Z_GUARD_BITS, make_plan
from golden.spec import load_spec, paper_controller, random_spec

SPECS = Path(__file__).resolve().parent.parent / "specs"

PAPER_NT = [(4, 2), (4, 12), (8, 4), (8, 10), (10, 6), (12, 4), (12, 12)]
RANDOM_CASES = [(seed, n, t) for seed, (n, t) in enumerate(
    [(4, 2), (5, 7), (6, 3), (7, 12), (8, 4), (8, 8), (9, 5), (10, 2), (11, 9), (12, 6),
     (12, 12), (6, 10)])]
FULL_2D_MAX_N = 8       # above this the 2-D checks use a subsample of each axis


def cases():
    out = [pytest.param(paper_controller(n=n, t=t), id=f"paper-n{n}-t{t}") for n, t in PAPER_NT]
    out += [pytest.param(random_spec(1000 + s, n=n, t=t), id=f"random{s}-n{n}-t{t}")
            for s, n, t in RANDOM_CASES]
    ex = load_spec(SPECS / "example_5x3.toml")
    out += [pytest.param(ex, id="example-n12-t4"),
            pytest.param(ex.with_resolution(n=5, t=9), id="example-n5-t9")]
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
    ramps = [ramp_stages(r, X, n=n, t=t, f=f)[3] for r in mf.ramps]
    if mf.kind == "tri":
        return np.where(X * (1 << (f - n)) < mf.split * (1 << (f - t)), ramps[0], ramps[1])
    return ramps[0]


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
    ts = make_plan(spec).tsfim
    n, t = spec.n, spec.t
    assert (ts.n, ts.t, ts.f, ts.f0, ts.f1) == (n, t, max(n, t), spec.f0, spec.f1)
    assert ts.x == Q(1, n, True) and ts.vd == Q(1, n, True)
    # M and cf: N plus guard bits (the rule is checked by brute force in test_guard_bits.py)
    m, cf = ts.mu.frac_bits, ts.coef.frac_bits
    assert n <= m <= n + MU_GUARD_BITS and n <= cf <= n + COEF_GUARD_BITS
    assert ts.mu == Q(1, m, False) and ts.mu.max_int >= 1 << m and ts.o == ts.mu
    assert ts.coef == Q(1, cf, True)
    assert ts.mf_const.width == 2 * t + 1 and ts.mf_const.frac_bits == t
    f = ts.f
    for i in (0, 1):
        for mf, mfp in zip(spec.mfs(i), ts.mfs(i)):
            pts = tuple(int(Fraction(p) * (1 << t)) for p in mf.points)
            assert mfp.points == pts and mfp.kind == mf.kind
            if mf.kind == "rt":
                expect = [("fall", pts[0], pts[1])]
            elif mf.kind == "lt":
                expect = [("rise", pts[0], pts[1])]
            else:
                expect = [("rise", pts[0], pts[1]), ("fall", pts[1], pts[2])]
            assert [(r.direction, r.lo, r.hi) for r in mfp.ramps] == expect
            if mf.kind == "tri":
                assert mfp.split == pts[1]
            for r in mfp.ramps:
                w = r.hi - r.lo
                g = f - t + 2 * w.bit_length() + 1
                assert (r.g, r.k) == (g, -((-1 << (m + t - f + g)) // w))     # k = ceil(...)
                assert r.delta.frac_bits == f and r.product.frac_bits == m + g
                assert r.mu == ts.mu
    a, b, c = spec.coefficients()
    for rule in ts.rules:
        l, k = rule.l, rule.k
        assert rule.g == l * spec.f1 + k
        for got, real in ((rule.aq, a[l, k]), (rule.bq, b[l, k]), (rule.cq, c[l, k])):
            exact = Fraction(float(real)) * (1 << cf) + Fraction(1, 2)
            want = max(-(1 << cf), min((1 << cf) - 1, exact.numerator // exact.denominator))
            assert got == want
        assert rule.z.frac_bits == ts.zf and rule.wm.frac_bits == m + ts.zf
    assert ts.z_shift == n + cf - ts.zf and ts.zf <= n + Z_GUARD_BITS
    assert ts.num.frac_bits == m + ts.zf and ts.den.frac_bits == m and not ts.den.signed


# -- MFM: every ramp at every input -------------------------------------------------------------

@pytest.mark.parametrize("spec", cases())
def test_ramps_brute_force(spec):
    ts = make_plan(spec).tsfim
    n, t, f = spec.n, spec.t, ts.f
    X = all_inputs(n)
    xf = X * (1 << (f - n))                      # x on the 2^-F grid
    m = ts.mu.frac_bits
    one = 1 << m
    for i in (0, 1):
        for mfp in ts.mfs(i):
            for r in mfp.ramps:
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
    ts = make_plan(paper_controller(n=n, t=t)).tsfim
    X = all_inputs(n)
    for i in (0, 1):
        for mfp in ts.mfs(i):
            for r in mfp.ramps:
                assert r.exact
                delta, _, _, mu = ramp_stages(r, X, n=n, t=t, f=ts.f)
                d = (r.hi - r.lo) << ts.f
                exact = np.clip(delta * (1 << (n + t)), 0, (1 << n) * d)
                assert np.array_equal(mu * d, exact), f"{mfp.name} {r.direction} not exact"


@pytest.mark.parametrize("n, t", PAPER_NT)
def test_paper_mfs_by_hand(n, t):
    """Paper MFs at every input: triangles 1 - 4|x - c|, LN / LP 1 beyond their centres."""
    ts = make_plan(paper_controller(n=n, t=t)).tsfim
    X = all_inputs(n)
    one = 1 << n
    for j, mfp in enumerate(ts.mfs0):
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
    plan = make_plan(spec)
    ts = plan.tsfim
    n, t, f = spec.n, spec.t, ts.f
    rng = np.random.default_rng(spec.n * 100 + spec.t)
    X0, X1 = np.meshgrid(axis(n, rng), axis(n, rng), indexing="ij")
    X0, X1 = X0.ravel(), X1.ravel()
    mu0 = [mf_values(m, X0, n=n, t=t, f=f) for m in ts.mfs0]
    mu1 = [mf_values(m, X1, n=n, t=t, f=f) for m in ts.mfs1]
    num = np.zeros_like(X0)
    den = np.zeros_like(X0)
    for rule in ts.rules:
        assert rule.wm.width <= 62 and ts.num.width <= 62
        o = np.minimum(mu0[rule.l], mu1[rule.k])
        assert_holds(ts.o, o, f"o[{rule.g}]")
        zfull = rule.aq * X0 + rule.bq * X1 + (rule.cq << n)
        z = rhu(zfull, ts.z_shift)
        assert_holds(rule.z, z, f"z[{rule.g}]")
        # z is monotonic in X0 and X1 and the axes keep both ends: the plan's range is tight
        assert z.min() == rule.z_min and z.max() == rule.z_max, f"z[{rule.g}] range"
        wm = o * z
        assert_holds(rule.wm, wm, f"a[{rule.g}]")
        num += wm
        den += o
    assert_holds(ts.num, num, "A (numerator)")
    assert_holds(ts.den, den, "B (denominator)")
    # random specs and the paper's have no gaps, and neighbouring feet reach the neighbouring
    # centres, so some degree of each input is >= 1/2 everywhere: B > 0
    assert den.min() > 0


@pytest.mark.parametrize("n, t", PAPER_NT)
def test_paper_consequents_are_exact(n, t):
    ts = make_plan(paper_controller(n=n, t=t)).tsfim
    assert ts.zf == n + 4 and ts.z_shift == n - 4
    for rule in ts.rules:
        assert (rule.aq, rule.bq) == (1 << (n - 4), 1 << (n - 4))
        assert rule.cq * 8 == ((rule.l - 3) + (rule.k - 3)) * (1 << n)
    X = all_inputs(n)
    for rule in ts.rules:
        zfull = rule.aq * X[::13, None] + rule.bq * X[None, ::7] + (rule.cq << n)
        assert (zfull % (1 << ts.z_shift) == 0).all()


def test_plan_rejects_a_non_spec():
    with pytest.raises(TypeError, match="spec"):
        make_plan({"n": 8})


# -- IPM and IM widths (docs/spec.md §2, docs/numerics.md §IPM, §IM) -------------------------------------

@pytest.mark.parametrize("ymax, extra", [(180.0, 9), (1.0, 1), (0.5, 1), (2.0, 2), (3.0, 3),
                                         (1000.0, 11), (2.0 ** 20, 21)])
@pytest.mark.parametrize("n", [4, 12, 20])
def test_ipm_widths(n, ymax, extra):
    """M = N + ceil(log2(ceil(ymax))) + 1 (the offsets worked out by hand); e and ed hold every
    difference of two [sM.N] values; the gains are Kp, Ki rounded half up to N bits."""
    spec = paper_controller(n=n, ymax=ymax, kp=2000.0, ki=0.1)
    ipm = make_plan(spec).ipm
    assert ipm.m == n + extra and ipm.y == Q(extra, n, True)
    lo, hi = ipm.y.min_int, ipm.y.max_int
    e_lo, e_hi = lo - hi, hi - lo
    assert ipm.e.frac_bits == n and ipm.e.holds(e_lo) and ipm.e.holds(e_hi)
    assert ipm.ed.frac_bits == n and ipm.ed.holds(e_lo - e_hi) and ipm.ed.holds(e_hi - e_lo)
    assert ipm.kp_q == 2000 << n
    assert ipm.ki_q == math.floor(Fraction(0.1) * (1 << n) + Fraction(1, 2))
    assert ipm.kp.holds(ipm.kp_q) and ipm.ki.holds(ipm.ki_q) and ipm.x == Q(1, n, True)


@pytest.mark.parametrize("vmin, vmax, extra", [(-0.2, 0.2, 1), (-0.35, 0.35, 1), (-1.0, 1.0, 2),
                                               (-1.5, 1.5, 3), (0.0, 0.5, 1), (-100.0, 50.0, 9)])
@pytest.mark.parametrize("n", [4, 8, 16])
def test_im_widths(n, vmin, vmax, extra):
    """G = N + ceil(log2(ceil(vmax - vmin))) + 1, at least N + 1, widened if the quantised
    limits need it; v = vd + r(n-1) fits."""
    im = make_plan(paper_controller(n=n, vmin=vmin, vmax=vmax)).im
    q = lambda v: math.floor(Fraction(v) * (1 << n) + Fraction(1, 2))
    assert (im.vmin_q, im.vmax_q) == (q(vmin), q(vmax))
    assert im.r.frac_bits == n and im.r.holds(im.vmin_q) and im.r.holds(im.vmax_q)
    assert im.g_bits == im.r.width >= n + extra
    if im.r.width > n + extra:                # widened: the paper's G did not hold the limits
        assert not Q(extra, n, True).holds(im.vmin_q) or not Q(extra, n, True).holds(im.vmax_q)
    vd = Q(1, n, True)
    for a in (vd.min_int, vd.max_int):
        for b in (im.vmin_q, im.vmax_q):
            assert im.v.holds(a + b)
