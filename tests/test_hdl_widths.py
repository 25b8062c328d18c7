# amaranth: UnusedElaboratable=no
"""Every width of the hardware is the width plan's ("the width plan decides every
width"): the ports and probes of the components have the shapes of the plan's formats, the
internal nodes (adder trees, consequent products, IPM band) come from ``golden.plan``, and a plan
with other guard bits still gives hardware bit-exact to the golden model."""

from pathlib import Path

import numpy as np
import pytest
from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from golden import load_spec, make_plan, paper_controller, random_spec
from golden.formats import Q
from golden.plan import adder_tree_plan
from golden.tsfim import evaluate
from hdl_gen.ipm import IPM
from hdl_gen.membership import MFG
from hdl_gen.ofm import AdderTree, Consequents, OutputFunction, wm_bounds
from hdl_gen.rules import OM
from hdl_gen.tsfimm import TSFIMM

EXAMPLE = load_spec(Path(__file__).resolve().parent.parent / "specs" / "example_5x3.toml")

PLANS = [
    pytest.param(make_plan(paper_controller(n=8, t=4)).tsfim, id="paper-n8-t4"),
    pytest.param(make_plan(EXAMPLE).tsfim, id="example-guard"),
    pytest.param(make_plan(EXAMPLE, coef_guard_bits=2, mu_guard_bits=1).tsfim,
                 id="example-narrow-guard"),
    pytest.param(make_plan(random_spec(7, n=9, t=11), mu_guard_bits=0).tsfim,
                 id="random-no-mu-guard"),
]


@pytest.mark.parametrize("plan", PLANS)
def test_tsfimm_shapes_are_the_plans(plan):
    dut = TSFIMM(plan=plan, arch="pipeline")
    assert dut.x0.shape() == dut.x1.shape() == plan.x.shape()
    assert dut.vd.shape() == plan.vd.shape()
    assert all(s.shape() == plan.mu.shape() for s in dut.mu0 + dut.mu1 + dut.o)
    assert [s.shape() for s in dut.z] == [r.z.shape() for r in plan.rules]
    assert [s.shape() for s in dut.a] == [r.wm.shape() for r in plan.rules]
    assert dut.num.shape() == plan.num.shape() and dut.den.shape() == plan.den.shape()
    group = MFG(mfs=plan.mfs0, n=plan.n, t=plan.t)
    assert group.x.shape() == plan.x.shape()
    assert all(m.shape() == plan.mu.shape() for m in group.mu)
    om = OM(f0=plan.f0, f1=plan.f1, n=plan.n, mu=plan.mu)
    assert all(o.shape() == plan.o.shape() for o in om.o)
    cons = Consequents(plan=plan)
    assert [z.shape() for z in cons.z] == [r.z.shape() for r in plan.rules]
    ofm = OutputFunction(plan=plan)
    assert all(o.shape() == plan.o.shape() for o in ofm.o)


@pytest.mark.parametrize("plan", PLANS)
def test_adder_trees_come_from_the_plan(plan):
    one = 1 << plan.o.frac_bits
    # the plan's exact ranges, recomputed here
    assert wm_bounds(plan) == tuple((min(0, one * r.z_min), max(0, one * r.z_max))
                                    for r in plan.rules)
    assert plan.num_tree.bounds == wm_bounds(plan)
    assert plan.den_tree.bounds == ((0, one),) * len(plan.rules)
    assert plan.den_tree.total == plan.den
    assert plan.fp2f_a == plan.num
    assert plan.fp2f_b.signed and plan.fp2f_b.width == plan.den.width + 1
    for tree in (plan.num_tree, plan.den_tree):
        dut = AdderTree(tree=tree)
        assert dut.tree is tree and dut.total.shape() == tree.total.shape()
        assert [t.shape() for t in dut.terms] == [f.shape() for f in tree.terms]


@pytest.mark.parametrize("terms", [1, 2, 3, 5, 8, 49])
def test_adder_tree_plan_by_brute_force(terms):
    rng = np.random.default_rng(terms)
    bounds = [(int(lo), int(lo) + int(rng.integers(0, 500)))
              for lo in rng.integers(-300, 300, terms)]
    tree = adder_tree_plan(bounds, frac_bits=3)
    signed = any(lo < 0 for lo, _ in bounds)
    level, depth = list(bounds), 0
    while len(level) > 1:
        nxt = [(a[0] + b[0], a[1] + b[1]) for a, b in zip(level[::2], level[1::2])]
        fmts = tree.levels[depth]
        assert len(fmts) == len(nxt)
        for fmt, (lo, hi) in zip(fmts, nxt):
            # the narrowest format holding the node: lo, hi fit, one bit less does not
            assert fmt.frac_bits == 3 and fmt.signed == signed
            assert fmt.holds(lo) and fmt.holds(hi)
            narrower = Q(fmt.int_bits - 1, 3, signed) if fmt.width > 1 else None
            assert narrower is None or not (narrower.holds(lo) and narrower.holds(hi))
        nxt += level[len(nxt) * 2:]
        level, depth = nxt, depth + 1
    assert tree.depth == depth == (terms - 1).bit_length()
    assert tree.total.holds(sum(b[0] for b in bounds))
    assert tree.total.holds(sum(b[1] for b in bounds))


def test_ipm_band_and_product_from_the_plan():
    for n in (8, 12, 16):
        plan = make_plan(paper_controller(n=n, t=4)).ipm
        dut = IPM(plan=plan)
        for gain, k, v in ((dut.x0_plan, plan.kp_q, plan.ed), (dut.x1_plan, plan.ki_q, plan.e)):
            assert gain is (plan.x0_gain if k == plan.kp_q else plan.x1_gain)
            assert (gain.k, gain.shift, gain.v_min, gain.v_max) == (k, n, v.min_int, v.max_int)
            assert gain.band.holds(gain.band_min) and gain.band.holds(gain.band_max)
            assert gain.band.width == gain.band_width
            odd = k >> gain.tz
            assert gain.product.holds(odd * gain.band_min)
            assert gain.product.holds(odd * gain.band_max)
        assert dut.x0.shape() == plan.x.shape() and dut.e.shape() == plan.e.shape()


def test_narrow_guard_plan_is_bit_exact():
    # a plan with other guard bits than the default drives the hardware and the golden model
    # alike: the widths live in one place
    plan = make_plan(EXAMPLE.with_resolution(n=8, t=4), coef_guard_bits=2, mu_guard_bits=1).tsfim
    assert plan.mu.frac_bits == 9 and plan.coef.frac_bits == 10
    dut = TSFIMM(plan=plan, arch="oneshot")
    top = Module()
    top.submodules.dut = dut
    top.domains.sync = ClockDomain("sync")
    rng = np.random.default_rng(3)
    x0 = rng.integers(-256, 256, 120)
    x1 = rng.integers(-256, 256, 120)
    want = evaluate(plan, x0, x1)
    got = []

    async def bench(ctx):
        for a, b in zip(x0, x1):
            ctx.set(dut.in_valid, 1)
            ctx.set(dut.x0, int(a))
            ctx.set(dut.x1, int(b))
            await ctx.tick()
            got.append(ctx.get(dut.vd))

    sim = Simulator(top)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert got == want.tolist()
