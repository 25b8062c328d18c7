# amaranth: UnusedElaboratable=no
"""amaranth.sim tests of the OFM quotient VD = NUM / DEN (hdl_gen.quotient)."""

import numpy as np
import pytest
from amaranth.sim import Simulator

from golden import make_plan, paper_controller, random_spec
from golden.tsfim import trace
from hdl_gen.quotient import QUOTIENT_CUTS, Quotient

SPECS = [paper_controller(n=8, t=4), paper_controller(n=16, t=10), random_spec(32, n=13, t=8)]


def _cases(plan, count, seed):
    """(num, den) pairs of real TS-FIM samples, plus den = 0, and the golden VD."""
    rng = np.random.default_rng(seed)
    lo, hi = plan.x.min_int, plan.x.max_int
    x0 = rng.integers(lo, hi + 1, count)
    x1 = rng.integers(lo, hi + 1, count)
    x0[:4] = [lo, lo, hi, hi]
    x1[:4] = [lo, hi, lo, hi]
    tr = trace(plan, x0, x1)
    num, den, vd = list(tr["num"]), list(tr["den"]), list(tr["vd"])
    num.append(0), den.append(0), vd.append(0)
    return num, den, vd


def run_streaming(dut, num, den):
    """Present one sample per clock (with a gap every 7th cycle); return the valid outputs."""
    out = []
    lat = dut.latency

    async def bench(ctx):
        slots = []
        for i in range(len(num)):
            slots.append(i)
            if i % 7 == 3:
                slots.append(None)
        slots += [None] * (lat + 1)
        for cycle, s in enumerate(slots):
            if s is None:
                ctx.set(dut.in_valid, 0)
                ctx.set(dut.num, 0)
                ctx.set(dut.den, 0)
            else:
                ctx.set(dut.in_valid, 1)
                ctx.set(dut.num, int(num[s]))
                ctx.set(dut.den, int(den[s]))
            if lat == 0:
                if ctx.get(dut.out_valid):
                    out.append(ctx.get(dut.vd))
            if lat:
                await ctx.tick()
            if lat and ctx.get(dut.out_valid) and cycle >= lat - 1:
                out.append(ctx.get(dut.vd))

    sim = Simulator(dut)
    if lat:
        sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    return out


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"n{s.n}_t{s.t}")
@pytest.mark.parametrize("stages", [(), QUOTIENT_CUTS, ("div",)], ids=lambda s: "_".join(s) or "comb")
def test_quotient_binary32_matches_golden(spec, stages):
    plan = make_plan(spec).tsfim
    num, den, vd = _cases(plan, 60, spec.n)
    dut = Quotient(plan=plan, stages=stages)
    assert dut.latency == len(stages)
    got = run_streaming(dut, num, den)
    assert got == [int(v) for v in vd]


def test_quotient_bad_parameters():
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    with pytest.raises(ValueError, match="divider"):
        Quotient(plan=plan, divider="float64")
    with pytest.raises(ValueError, match="unknown cut"):
        Quotient(plan=plan, stages=("wm",))
    with pytest.raises(TypeError, match="plan"):
        Quotient(plan=None)
