# amaranth: UnusedElaboratable=no
"""Widths the width plan decides: the adder-tree plan is the narrowest format of every node
(brute force), and the IPM's band and products are the plan's formats."""

import numpy as np
import pytest

from golden import controller_system_plan, paper_controller
from golden.formats import Q
from golden.plan import adder_tree_plan
from hdl_gen.ipm import IPM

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
        plan = controller_system_plan(paper_controller(n=n, t=4)).ipm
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
