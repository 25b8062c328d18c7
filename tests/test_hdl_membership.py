# amaranth: UnusedElaboratable=no
"""amaranth.sim tests of the membership functions and the MFG (hdl_gen.membership)."""

import numpy as np
import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from golden import make_plan, paper_controller, random_spec
from golden.tsfim import membership
from hdl_gen.membership import (MFG, LeftTrapezoid, MembershipFunctionGroup, RightTrapezoid,
                                Triangle, membership_function)



def _simulate_group(group, xs):
    """mu[j] of the group for every input in xs: array (len(xs), F)."""
    out = []

    async def bench(ctx):
        for x in xs:
            ctx.set(group.x, int(x))
            out.append([ctx.get(mu) for mu in group.mu])

    sim = Simulator(group)
    sim.add_testbench(bench)
    sim.run()
    return np.array(out, dtype=np.int64)


def _breakpoint_inputs(plan, mfs):
    """Every breakpoint on the [sV.N] grid (floor and ceil when T > N) and +-1 LSB around it."""
    n, t = plan.n, plan.t
    xs = set()
    for mf in mfs:
        for p in mf.points:
            lo = (p << n) >> t if n < t else p << (n - t)
            hi = -((-p << n) >> t) if n < t else lo
            for c in (lo, hi):
                xs.update(c + d for d in (-1, 0, 1))
    lim = (plan.x.min_int, plan.x.max_int)
    xs.update(lim)
    return sorted(x for x in xs if lim[0] <= x <= lim[1])


SPECS = [paper_controller(n=8, t=4), paper_controller(n=16, t=10), paper_controller(n=4, t=12),
         random_spec(11, n=10, t=7), random_spec(12, n=5, t=9), random_spec(13, n=20, t=3)]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"n{s.n}_t{s.t}_f{s.f0}x{s.f1}")
@pytest.mark.parametrize("inp", [0, 1])
def test_group_at_breakpoints_matches_golden(spec, inp):
    plan = make_plan(spec).tsfim
    mfs = plan.mfs(inp)
    group = MembershipFunctionGroup(mfs=mfs, n=plan.n, t=plan.t)
    xs = _breakpoint_inputs(plan, mfs)
    rng = np.random.default_rng(spec.n * 100 + spec.t)
    xs += list(rng.integers(plan.x.min_int, plan.x.max_int + 1, 64))
    xs = np.array(xs, dtype=np.int64)
    got = _simulate_group(group, xs)
    want = np.stack([membership(mf, xs, n=plan.n, t=plan.t, f=plan.f) for mf in mfs], axis=1)
    assert got.shape == want.shape
    bad = np.argwhere(got != want)
    assert bad.size == 0, f"first mismatch x={xs[bad[0][0]]} mf={bad[0][1]}: " \
                          f"{got[tuple(bad[0])]} != {want[tuple(bad[0])]}"


def test_paper_controller_exhaustive_against_exact_values():
    # The paper's ramps are exact (slope 4, k a power of two): mu * 2^N equals the exact
    # membership of the float spec on every input, an oracle independent of the plan.
    spec = paper_controller(n=8, t=4)
    plan = make_plan(spec).tsfim
    group = MFG(mfs=plan.mfs0, n=8, t=4)
    xs = np.arange(-256, 256)
    got = _simulate_group(group, xs)
    exact = np.stack([mf.evaluate(xs / 256.0) * 256 for mf in spec.mfs0], axis=1)
    assert np.array_equal(got, exact.astype(np.int64))
    # hand-computed values from docs/numerics.md: ZZ(0) = 1, ZZ(0.125) = 0.5, SN(-0.25) = 1
    zz = [mf.name for mf in spec.mfs0].index("ZZ")
    assert got[256 + 0, zz] == 256 and got[256 + 32, zz] == 128 and got[256 + 64, zz] == 0
    assert got[256 - 64, zz - 1] == 256 and got[0, 0] == 256 and got[-1, -1] == 256


def test_triangle_split_side():
    # mu_T takes the rise strictly below m and the fall from m on: with an asymmetric
    # triangle the two sides give different values one LSB each side of m.
    spec = random_spec(5, n=8, t=4)
    plan = make_plan(spec).tsfim
    tri = next(mf for mf in plan.mfs0 if mf.kind == "tri")
    unit = Triangle(mf=tri, n=8, t=4)
    m = tri.split << 4
    got = {}

    async def bench(ctx):
        for x in (m - 1, m, m + 1):
            ctx.set(unit.x, x)
            got[x] = ctx.get(unit.mu)

    sim = Simulator(unit)
    sim.add_testbench(bench)
    sim.run()
    assert got[m] == 1 << tri.mu.frac_bits          # 1.0 at the centre
    assert got[m - 1] == membership(tri, np.array([m - 1]), n=8, t=4, f=8)[0]
    assert got[m + 1] == membership(tri, np.array([m + 1]), n=8, t=4, f=8)[0]


def test_kinds_and_properties():
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    kinds = [type(membership_function(mf, n=8, t=4)) for mf in plan.mfs0]
    assert kinds[0] is RightTrapezoid and kinds[-1] is LeftTrapezoid
    assert all(k is Triangle for k in kinds[1:-1])
    unit = RightTrapezoid(mf=plan.mfs0[0], n=8, t=4)
    assert unit.latency == 0 and unit.n == 8 and unit.t == 4 and unit.mf is plan.mfs0[0]
    assert unit.adders == 0          # power-of-two slope: wiring
    with pytest.raises(AttributeError):
        unit.n = 9
    group = MFG(mfs=plan.mfs0, n=8, t=4)
    assert group.latency == 0 and group.count == 7 and len(group.mu) == 7


def test_slopes_are_not_multipliers():
    # the paper's k is a power of two, a random spec's k is not: neither may produce a `*`
    for spec in (paper_controller(n=16, t=10), random_spec(21, n=12, t=6)):
        plan = make_plan(spec).tsfim
        group = MFG(mfs=plan.mfs0, n=plan.n, t=plan.t)
        text = verilog.convert(group, name="mfg", emit_src=False)
        assert " * " not in text


def test_general_slope_costs_adders():
    plan = make_plan(random_spec(21, n=12, t=6)).tsfim
    assert any(membership_function(mf, n=12, t=6).adders > 0 for mf in plan.mfs0)


def test_bad_parameters():
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    with pytest.raises(TypeError, match="mf must be"):
        RightTrapezoid(mf="rt", n=8, t=4)
    with pytest.raises(ValueError, match="kind 'rt'"):
        RightTrapezoid(mf=plan.mfs0[1], n=8, t=4)
    with pytest.raises(ValueError, match=r"n must be in \[4, 20\]"):
        Triangle(mf=plan.mfs0[1], n=3, t=4)
    with pytest.raises(TypeError, match="t must be an integer"):
        Triangle(mf=plan.mfs0[1], n=8, t=4.0)
    with pytest.raises(ValueError, match="another resolution"):
        Triangle(mf=plan.mfs0[1], n=10, t=4)
    with pytest.raises(ValueError, match="at least 2"):
        MFG(mfs=plan.mfs0[:1], n=8, t=4)
    with pytest.raises(TypeError):
        MFG(mfs=None, n=8, t=4)
