# amaranth: UnusedElaboratable=no
"""amaranth.sim tests of the deep pipeline: fine register cuts, cuts placed for a clock, both
dividers, bit-exact against the golden model sample by sample, one sample per clock."""

import numpy as np
import pytest
from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from sim_stream import stream
from golden import make_plan, paper_controller, random_spec
from golden import fuzzypi as golden_fuzzypi
from golden.tsfim import evaluate, trace
from hdl_gen.fuzzypi import FuzzyPI
from hdl_gen.timing import MODELS
from hdl_gen.tsfimm import TSFIMM, place_tsfimm as place, tsfimm_cuts, tsfimm_segments


def _check_tsfimm(dut, plan, divider, count=60, seed=1):
    rng = np.random.default_rng(seed)
    lo, hi = plan.x.min_int, plan.x.max_int
    x0 = rng.integers(lo, hi + 1, count)
    x1 = rng.integers(lo, hi + 1, count)
    x0[:4], x1[:4] = [lo, lo, hi, 0], [lo, hi, hi, 0]
    valid = rng.random(count) < 0.8
    valid[:4] = True
    want = evaluate(plan, x0, x1, divider=divider)
    rows = stream(dut, {"x0": x0, "x1": x1}, valid, ("out_valid", "vd"))
    lat = dut.latency
    for c, row in enumerate(rows):
        s = c - lat
        ok = 0 <= s < count and bool(valid[s])
        assert row["out_valid"] == int(ok), f"cycle {c}"
        assert row["vd"] == (int(want[s]) if ok else 0), f"cycle {c}, sample {s}"


SPECS = [paper_controller(n=8, t=4), random_spec(41, n=9, t=6)]


@pytest.mark.parametrize("divider", ["binary32", "fixed"])
@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"n{s.n}_t{s.t}")
def test_every_cut_enabled(spec, divider):
    plan = make_plan(spec).tsfim
    cuts = tsfimm_cuts(plan, divider)
    dut = TSFIMM(plan=plan, stages=cuts, divider=divider)
    assert dut.latency == len(cuts)
    _check_tsfimm(dut, plan, divider)


@pytest.mark.parametrize("divider", ["binary32", "fixed"])
def test_random_cut_subsets(divider):
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    cuts = tsfimm_cuts(plan, divider)
    rng = np.random.default_rng(7 if divider == "fixed" else 8)
    for trial in range(3):
        stages = tuple(c for c in cuts if rng.random() < 0.4)
        dut = TSFIMM(plan=plan, stages=stages, divider=divider)
        assert dut.latency == len(stages)
        _check_tsfimm(dut, plan, divider, count=30, seed=trial)


def test_deep_probes_have_their_delay():
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    stages = tsfimm_cuts(plan, "binary32")
    dut = TSFIMM(plan=plan, stages=stages)
    x0 = np.arange(-200, 200, 37)
    x1 = np.arange(150, -250, -37)[:len(x0)]
    tr = trace(plan, x0, x1)
    top = Module()
    top.submodules.dut = dut
    top.domains.sync = ClockDomain("sync")
    names = ("num", "den", "a_f32", "b_f32", "q_f32")
    rows = []

    async def bench(ctx):
        for c in range(len(x0) + dut.latency + 1):
            i = min(c, len(x0) - 1)
            ctx.set(dut.in_valid, 1)
            ctx.set(dut.x0, int(x0[i]))
            ctx.set(dut.x1, int(x1[i]))
            rows.append({n: ctx.get(getattr(dut, n)) for n in names})
            await ctx.tick()

    sim = Simulator(top)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    for name in names:
        d = dut.probe_delay(name)
        got = [rows[i + d][name] for i in range(len(x0) - 1)]
        assert got == [int(v) for v in tr[name][:-1]], name


@pytest.mark.parametrize("target,fmax", [("ecp5", 100), ("xc6v", 200), ("ecp5", 50)])
@pytest.mark.parametrize("divider", ["binary32", "fixed"])
def test_placed_tsfimm_matches_golden(target, fmax, divider):
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    pl = place(plan, divider=divider, target=target, fmax_mhz=fmax)
    assert pl.stages[0] == "in" and pl.stages[-1] == "out"
    dut = TSFIMM(plan=plan, arch="pipeline", stages=pl.stages, divider=divider)
    assert dut.latency == pl.latency
    _check_tsfimm(dut, plan, divider, count=40)


def test_placement_fits_the_period_where_it_can():
    plan = make_plan(paper_controller(n=16, t=10)).tsfim
    for target in MODELS:
        for fmax in (50, 100, 150):
            for divider in ("binary32", "fixed"):
                pl = place(plan, divider=divider, target=target, fmax_mhz=fmax)
                longest = max(ns for _, ns in tsfimm_segments(plan, divider, target).cuts)
                budget = 1000 / fmax
                # every stage fits, unless one segment alone does not
                assert pl.slowest_ns <= max(budget, longest + MODELS[target].reg_ns) + 1e-9
                # a faster clock never gives fewer cuts
                if fmax > 50:
                    slower = place(plan, divider=divider, target=target, fmax_mhz=fmax / 2)
                    assert pl.latency >= slower.latency


@pytest.mark.parametrize("divider", ["binary32", "fixed"])
def test_fuzzypi_deep_matches_golden(divider):
    plan = make_plan(paper_controller(n=8, t=4))
    pl = place(plan.tsfim, divider=divider, target="ecp5", fmax_mhz=150, controller=plan)
    assert pl.stages[:2] == ("ipm_e", "ipm_p") or pl.stages[0] in ("ipm_e", "ipm_p", "in")
    dut = FuzzyPI(plan=plan, arch="pipeline", stages=pl.stages, divider=divider)
    assert dut.latency == pl.latency + 1
    rng = np.random.default_rng(3)
    count = 50
    y = plan.ipm.y
    ysp = rng.integers(y.min_int // 64, y.max_int // 64, count)
    yy = rng.integers(y.min_int // 64, y.max_int // 64, count)
    valid = rng.random(count) < 0.8
    want = golden_fuzzypi.run(plan, ysp, yy, valid, divider=divider)
    rows = stream(dut, {"ysp": ysp, "y": yy}, valid, ("out_valid", "r"))
    lat = dut.latency
    got = [(c - lat, row["r"]) for c, row in enumerate(rows) if row["out_valid"]]
    assert [s for s, _ in got] == [s for s in range(count) if valid[s]]
    assert [r for _, r in got] == [int(want["r"][s]) for s, _ in got]


@pytest.mark.parametrize("n", [8, 16])
def test_parallel_im_matches_golden(n):
    from hdl_gen.im import IM

    plan = make_plan(paper_controller(n=n, t=10))
    lo, hi = plan.tsfim.vd.min_int, plan.tsfim.vd.max_int
    rng = np.random.default_rng(n)
    count = 400
    # runs of large steps of one sign reach both limits and leave them again
    vd = np.concatenate([rng.integers(hi // 2, hi + 1, 100), rng.integers(lo, hi + 1, 100),
                         rng.integers(lo, lo // 2, 100), rng.integers(lo, hi + 1, 100)])
    valid = rng.random(count) < 0.85
    _, r_want = golden_fuzzypi.im(plan.im, vd[valid])
    assert plan.im.vmax_q in r_want and plan.im.vmin_q in r_want
    dut = IM(plan=plan.im, parallel=True)
    rows = stream(dut, {"vd": vd}, valid, ("out_valid", "r"))
    got = [row["r"] for row in rows if row["out_valid"]]
    assert got == [int(v) for v in r_want]
