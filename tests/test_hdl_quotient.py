# amaranth: UnusedElaboratable=no
"""amaranth.sim tests of the OFM quotient VD = NUM / DEN (hdl_gen.quotient)."""

import numpy as np
import pytest
from amaranth.sim import Simulator

from golden import controller_plan, paper_controller
from golden.general.random_system import random_grid_system
from golden.quotient import binary32_quotient, fixed_quotient, fixed_quotient_int
from hdl_gen.general_view import _quotient_plan, hardware_view
from hdl_gen.quotient import QUOTIENT_CUTS, Quotient, fixed_steps, quotient_cuts

SPECS = [paper_controller(n=8, t=4), paper_controller(n=16, t=10),
         random_grid_system(32, n=13, t=8)]


def quotient_plan(spec):
    """The quotient plan of the TS-FIMM of a v1 spec (its general form's one output), checked
    against the output plan it comes from: the formats the OFM's sums have."""
    gp = controller_plan(spec)
    qp = _quotient_plan(hardware_view(gp), 0)
    out = gp.outputs[0]
    assert (qp.n, qp.zf, qp.num, qp.den, qp.vd) == (spec.n, out.zf, out.num, out.den, gp.vd)
    assert [(r.z_min, r.z_max) for r in qp.rules] == [(t.z_min, t.z_max) for t in out.terms]
    return qp, 1 << gp.so


def _cases(plan, count, seed, one):
    """(num, den) pairs as the TS-FIM forms them, plus den = 0, and the golden VD.

    DEN is a sum of at most four rule strengths (0 .. 4·2^M, and 2^M, the full degree, often),
    NUM = sum O·Z with every Z within the rules' planned range (the extremes included): the
    pairs the OFM gives, drawn without a TS-FIM model; VD is the golden quotient
    (golden.quotient.binary32_quotient, docs/numerics.md).
    """
    rng = np.random.default_rng(seed)
    zlo = min(r.z_min for r in plan.rules)
    zhi = max(r.z_max for r in plan.rules)
    o = rng.integers(0, one + 1, (count, 4))
    o[: count // 4, 1:] = 0                              # one rule at a time
    o[: count // 8, 0] = one                             # at its full degree
    z = rng.integers(zlo, zhi + 1, (count, 4))
    z[:4, :] = np.array([zlo, zhi, zlo, zhi])[:, None]
    num = (o * z).sum(axis=1)
    den = o.sum(axis=1)
    keep = [plan.num.holds(int(a)) and 0 < int(b) <= plan.den.max_int
            for a, b in zip(num, den)]
    num, den = num[keep], den[keep]
    num, den = np.append(num, 0), np.append(den, 0)
    vd = binary32_quotient(num, den, n=plan.n, zf=plan.zf, vd_q=plan.vd,
                           den_frac=plan.den.frac_bits)["vd"]
    return [int(v) for v in num], [int(v) for v in den], [int(v) for v in vd]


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
    plan, one = quotient_plan(spec)
    num, den, vd = _cases(plan, 60, spec.n, one)
    dut = Quotient(plan=plan, stages=stages)
    assert dut.latency == len(stages)
    got = run_streaming(dut, num, den)
    assert got == [int(v) for v in vd]


def _extreme_cases(plan):
    """Hand-made (num, den): exact halves of both signs, the bounds of |A| <= max|Z|·B."""
    zmax = max(max(-r.z_min, r.z_max) for r in plan.rules)
    one = 1 << plan.n
    dmax = len(plan.rules) * one
    unit = 1 << plan.zf            # A = B·2^zf·v gives VD = v·2^N
    cases = [(0, 1), (0, dmax), (1, 1), (-1, 1), (zmax, 1), (-zmax, 1), (zmax * dmax, dmax),
             (-zmax * dmax, dmax), (unit, 2 * one), (-unit, 2 * one), (unit // 2, 1),
             (-(unit // 2), 1), (3, 2 * unit), (-3, 2 * unit), (1, 2 * unit), (-1, 2 * unit)]
    return [(a, b) for a, b in cases if plan.num.holds(a) and b <= dmax and abs(a) <= zmax * b]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"n{s.n}_t{s.t}")
@pytest.mark.parametrize("every", [0, 1, 3], ids=["comb", "every_step", "every_3rd"])
def test_quotient_fixed_matches_golden(spec, every):
    plan, one = quotient_plan(spec)
    num, den, _ = _cases(plan, 60, spec.n + 1, one)
    extra = _extreme_cases(plan)
    num += [a for a, _ in extra]
    den += [b for _, b in extra]
    cuts = quotient_cuts(plan, "fixed")
    # fp2f_c, fp2f, d1 .. d{K-1}, div, sign
    assert len(cuts) == fixed_steps(plan) + 3
    stages = () if not every else tuple(c for j, c in enumerate(cuts)
                                        if j % every == 0 or c in ("div", "sign"))
    dut = Quotient(plan=plan, divider="fixed", stages=stages)
    assert dut.latency == len(stages)
    want = fixed_quotient(np.array(num), np.array(den), n=plan.n, zf=plan.zf)
    assert [fixed_quotient_int(int(a), int(b), n=plan.n, zf=plan.zf)
            for a, b in zip(num, den)] == want.tolist()
    assert run_streaming(dut, num, den) == want.tolist()


def test_quotient_binary32_divider_step_cuts():
    plan, one = quotient_plan(paper_controller(n=8, t=4))
    num, den, vd = _cases(plan, 40, 5, one)
    stages = ("fp2f", "d3", "d13", "d26", "div")
    dut = Quotient(plan=plan, stages=stages)
    assert dut.latency == 5
    assert run_streaming(dut, num, den) == [int(v) for v in vd]


def test_fixed_golden_by_hand():
    # N = 2, zf = 3: VD = rhu(A·4 / (B·8)) = rhu(A / 2B)
    assert fixed_quotient_int(5, 1, n=2, zf=3) == 3       # 2.5 -> 3 (half up)
    assert fixed_quotient_int(-5, 1, n=2, zf=3) == -2     # -2.5 -> -2 (towards +inf)
    assert fixed_quotient_int(3, 1, n=2, zf=3) == 2       # 1.5 -> 2
    assert fixed_quotient_int(-3, 1, n=2, zf=3) == -1     # -1.5 -> -1
    assert fixed_quotient_int(100, 1, n=2, zf=3) == 3     # saturates to 2^N - 1
    assert fixed_quotient_int(-100, 1, n=2, zf=3) == -4   # saturates to -2^N
    assert fixed_quotient_int(7, 0, n=2, zf=3) == 0       # B = 0
    assert fixed_quotient(np.array([5, -5, 3, -3]), np.array([1, 1, 1, 1]),
                          n=2, zf=3).tolist() == [3, -2, 2, -1]


def test_quotient_bad_parameters():
    plan, one = quotient_plan(paper_controller(n=8, t=4))
    with pytest.raises(ValueError, match="divider"):
        Quotient(plan=plan, divider="float64")
    with pytest.raises(ValueError, match="unknown cut"):
        Quotient(plan=plan, stages=("wm",))
    with pytest.raises(TypeError, match="plan"):
        Quotient(plan=None)


def test_quotient_levels_and_zero():
    """``levels`` (binary32) names more FP2F levels than the numerator has (one cut list for
    several quotients): the extra level is a register, the values unchanged; ``zero`` is the
    value at DEN = 0 for either divider (a general output's MID)."""
    from amaranth.hdl import Module
    from amaranth.lib import wiring
    from amaranth.lib.wiring import In, Out

    from hdl_gen.quotient import QuotientPath, fp2f_levels

    plan, one = quotient_plan(paper_controller(n=8, t=4))
    need = fp2f_levels(plan)
    cuts = quotient_cuts(plan, "binary32", levels=need + 1)
    assert f"fp2f_l{need}" in cuts and f"fp2f_l{need}" not in quotient_cuts(plan, "binary32")
    with pytest.raises(ValueError, match="levels must be an integer"):
        quotient_cuts(plan, "binary32", levels=need - 1)
    with pytest.raises(ValueError, match="binary32 divider only"):
        QuotientPath(plan=plan, divider="fixed", levels=need)

    class Top(wiring.Component):
        def __init__(self, divider, stages, zero, **size):
            self.path = QuotientPath(plan=plan, divider=divider, stages=stages, **size)
            self.zero = zero
            super().__init__({"in_valid": In(1), "num": In(plan.num.shape()),
                              "den": In(plan.den.shape()), "out_valid": Out(1),
                              "vd": Out(plan.vd.shape())})

        @property
        def latency(self):
            return self.path.latency

        def elaborate(self, platform):
            m = Module()
            valid, vd = self.path.build(m, self.in_valid, self.num, self.den, zero=self.zero)
            m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
            return m

    num, den, vd = _cases(plan, 30, 8, one)
    want = [int(v) if d else -77 for v, d in zip(vd, den)]
    assert want[-1] == -77
    for divider, stages, size in (("binary32", (f"fp2f_l{need}", "div"), {"levels": need + 1}),
                                  ("fixed", ("div",), {})):
        dut = Top(divider, stages, -77, **size)
        assert dut.latency == (2 if divider == "binary32" else 1)
        assert run_streaming(dut, num, den) == want
    with pytest.raises(ValueError, match="zero must be"):
        Top("binary32", (), 1 << 9).elaborate(None)
