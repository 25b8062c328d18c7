"""Simulation tests of the Fuzzy-PI components (hdl_gen.ipm, hdl_gen.im, hdl_gen.fuzzypi).

Expected values come from hand calculations with docs/numerics.md and from the golden model
(golden.fuzzypi), never from the code under test.
"""

import gc
import warnings

import numpy as np
import pytest
from amaranth.back import rtlil
from amaranth.hdl import Cat, ClockDomain, Module, Signal, UnusedElaboratable
from amaranth.sim import Simulator

from golden import fuzzypi as golden_fuzzypi
from golden import paper_controller
import dataclasses

from golden.general.convert import controller_system_plan
from golden.general.random_system import random_grid_system
from hdl_gen.im import IM
from hdl_gen.constmul import csd_digits
from hdl_gen.ipm import IPM, SatConstProduct


def simulate(dut, testbench):
    """Run ``testbench(ctx, rst)`` on ``dut`` in a sync domain whose reset it can drive."""
    m = Module()
    m.domains.sync = cd = ClockDomain("sync")
    m.submodules.dut = dut
    sim = Simulator(m)
    sim.add_clock(1e-6)

    async def bench(ctx):
        await testbench(ctx, cd.rst)

    sim.add_testbench(bench)
    sim.run()


def assert_rejects(exc_type, match, build):
    """``build()`` raises ``exc_type`` matching ``match``; the half-built component is dropped
    without its UnusedElaboratable warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusedElaboratable)
        with pytest.raises(exc_type, match=match) as info:
            build()
        del info
        gc.collect()


def rhu(v, s):
    """Round half up by s bits (docs/numerics.md, Operators)."""
    return (v + (1 << (s - 1))) >> s if s > 0 else v


def sat(v, lo, hi):
    return min(max(v, lo), hi)


# --------------------------------------------------------------------------------------------
# CSD digits and the saturating constant product (pure Python)

def test_csd_of_kp_2000_has_three_terms():
    # 2000 = 2048 - 64 + 16: the Kp product is two adders at every N
    assert csd_digits(2000) == ((4, 1), (6, -1), (11, 1))


@pytest.mark.parametrize("k,shift,vrange", [
    (512000, 8, 1024), (26, 8, 4096), (3, 4, 200), (1, 4, 100), (0, 4, 50),
    (2000 << 6, 6, 300), (40, 0, 100), (5, 3, 77),
])
def test_sat_const_product_thresholds_exhaustive(k, shift, vrange):
    lo, hi = -(1 << max(shift, 4)), (1 << max(shift, 4)) - 1
    plan = SatConstProduct(k=k, shift=shift, v_min=-vrange, v_max=vrange - 1, lo=lo, hi=hi)
    for v in range(-vrange, vrange):
        want = sat(rhu(k * v, shift), lo, hi)
        if plan.v_hi is not None and v >= plan.v_hi:
            assert want == hi
        elif plan.v_lo is not None and v <= plan.v_lo:
            assert want == lo
        else:
            assert plan.band_min <= v <= plan.band_max
            assert lo < want < hi


def test_sat_const_product_rejects_bad_parameters():
    with pytest.raises(ValueError, match="k must be non-negative"):
        SatConstProduct(k=-1, shift=2, v_min=-4, v_max=3, lo=-4, hi=3)
    with pytest.raises(ValueError, match="must contain 0"):
        SatConstProduct(k=1, shift=2, v_min=1, v_max=3, lo=-4, hi=3)


# --------------------------------------------------------------------------------------------
# IPM

def ipm_reference(plan, ysp, y, valid):
    """E, ED, X0, X1 per cycle from docs/numerics.md §IPM (state advances on valid only)."""
    n = plan.n
    lo, hi = -(1 << n), (1 << n) - 1
    e_prev = 0
    rows = []
    for s, yy, v in zip(ysp, y, valid):
        e = int(s) - int(yy)
        ed = e - e_prev
        rows.append((e, ed, sat(rhu(plan.kp_q * ed, n), lo, hi), sat(rhu(plan.ki_q * e, n), lo, hi)))
        if v:
            e_prev = e
    return rows


def run_ipm(plan, ysp, y, valid):
    dut = IPM(plan=plan)
    got = []

    async def tb(ctx, rst):
        for s, yy, v in zip(ysp, y, valid):
            ctx.set(dut.ysp, int(s))
            ctx.set(dut.y, int(yy))
            ctx.set(dut.in_valid, int(v))
            got.append((ctx.get(dut.e), ctx.get(dut.ed), ctx.get(dut.x0), ctx.get(dut.x1)))
            assert ctx.get(dut.out_valid) == int(v)
            await ctx.tick()

    simulate(dut, tb)
    return dut, got


@pytest.mark.parametrize("cuts", [(), ("ipm_y", "ipm_e", "ipm_p")])
def test_ipm_control_reset_equals_the_reset_of_e_prev(cuts):
    """reset="control" (a design placed for a clock): E_prev is reset-less and a flag set by
    the reset stands for E_prev = 0 until the next valid sample. Every cycle of a random
    stream with gaps and resets (some with a sample presented, some on consecutive cycles)
    gives the outputs of reset="all", where the reset clears E_prev itself: out_valid on
    every cycle, X0 and X1 on every valid one (the data registers of the cuts hold stale
    values between samples with reset="control")."""
    plan = controller_system_plan(paper_controller(n=8, t=4)).ipm
    rng = np.random.default_rng(7)
    cycles = 600
    ysp = rng.integers(-(1 << plan.n), 1 << plan.n, cycles)
    y = rng.integers(-(1 << plan.n), 1 << plan.n, cycles)
    valid = rng.random(cycles) < 0.7
    rst = rng.random(cycles) < 0.04
    rst[300:303] = True
    got = {}
    for reset in ("all", "control"):
        dut = IPM(plan=plan, cuts=cuts, reset=reset)
        rows = got[reset] = []

        async def tb(ctx, cd_rst, dut=dut, rows=rows):
            for s, yy, v, r in zip(ysp, y, valid, rst):
                ctx.set(dut.ysp, int(s))
                ctx.set(dut.y, int(yy))
                ctx.set(dut.in_valid, int(v))
                ctx.set(cd_rst, int(r))
                rows.append((ctx.get(dut.out_valid), ctx.get(dut.x0), ctx.get(dut.x1)))
                await ctx.tick()

        simulate(dut, tb)
    assert "e_fresh" in rtlil.convert(IPM(plan=plan, cuts=cuts, reset="control"))
    assert "e_fresh" not in rtlil.convert(IPM(plan=plan, cuts=cuts, reset="all"))
    assert [r[0] for r in got["control"]] == [r[0] for r in got["all"]]
    assert [r for r in got["control"] if r[0]] == [r for r in got["all"] if r[0]]
    # the stream reaches E_prev != 0 before resets (else the flag would not be tested)
    assert sum(1 for r in rst if r) > 10 and len({r for r in got["all"] if r[0]}) > 100


def test_ipm_hand_values_n8():
    # N = 8: kp_q = 2000 * 256 = 512000, ki_q = rhu(0.1 * 256) = 26
    plan = controller_system_plan(paper_controller(n=8, t=4)).ipm
    assert (plan.kp_q, plan.ki_q) == (512000, 26)
    e_seq = [0, 1, 64, -64, 63, 2505, 2506, -2515, -2516, 3, 3, 0]
    _, got = run_ipm(plan, e_seq, [0] * len(e_seq), [1] * len(e_seq))
    ed = [e - p for e, p in zip(e_seq, [0] + e_seq[:-1])]
    assert [g[0] for g in got] == e_seq
    assert [g[1] for g in got] == ed
    # x0 = sat(2000 * ed): any nonzero ed saturates at N = 8
    assert [g[2] for g in got] == [0 if d == 0 else (255 if d > 0 else -256) for d in ed]
    # x1 = sat(rhu(26 e, 8)): 26*64/256 = 6.5 -> 7, -6.5 -> -6 (half up), 63 -> 6.398 -> 6,
    # 2505 -> 254.4 -> 254, 2506 -> 254.5 -> 255, -2515 -> -255.4 -> -255, -2516 -> -255.5 -> -256
    assert [g[3] for g in got] == [0, 0, 7, -6, 6, 254, 255, -255, -256, 0, 0, 0]


def test_ipm_hand_values_n16_kp_band():
    # N = 16: x0 = sat(2000 ed, -65536, 65535); 2000 * 32 = 64000 fits, 2000 * 33 saturates
    plan = controller_system_plan(paper_controller(n=16, t=10)).ipm
    assert plan.kp_q == 2000 << 16
    e_seq = [32, 65, 98, 66, 33, 0, -1]
    _, got = run_ipm(plan, e_seq, [0] * len(e_seq), [1] * len(e_seq))
    assert [g[1] for g in got] == [32, 33, 33, -32, -33, -33, -1]
    assert [g[2] for g in got] == [64000, 65535, 65535, -64000, -65536, -65536, -2000]


def test_ipm_rounds_half_up_with_fractional_kp():
    # kp = 1.5: x0 = rhu(1.5 ed): ed = 1 -> 2, ed = -1 -> -1 (half up, towards +inf)
    plan = controller_system_plan(paper_controller(n=8, t=4, kp=1.5, ki=0.0)).ipm
    e_seq = [1, 0, 3, 0]
    _, got = run_ipm(plan, e_seq, [0] * 4, [1] * 4)
    assert [g[1] for g in got] == [1, -1, 3, -3]
    assert [g[2] for g in got] == [2, -1, 5, -4]       # 1.5, -1.5, 4.5, -4.5
    assert [g[3] for g in got] == [0, 0, 0, 0]         # ki = 0


def test_ipm_e_prev_holds_on_invalid():
    plan = controller_system_plan(paper_controller(n=8, t=4)).ipm
    ysp = [10, 50, 60, 70, 70]
    valid = [1, 0, 0, 1, 1]
    _, got = run_ipm(plan, ysp, [0] * 5, valid)
    # e_prev stays 10 through the two invalid cycles, then takes 70
    assert [g[1] for g in got] == [10, 40, 50, 60, 0]


@pytest.mark.parametrize("n,t,kp,ki", [
    (8, 4, 2000.0, 0.1), (16, 10, 2000.0, 0.1), (12, 6, 2000.0, 0.1), (20, 12, 2000.0, 0.1),
    (4, 2, 2000.0, 0.1), (10, 4, 0.75, 3.3), (8, 4, 0.0, 0.0), (14, 8, 65535.5, 65535.5),
])
def test_ipm_random_against_reference(n, t, kp, ki):
    plan = controller_system_plan(paper_controller(n=n, t=t, kp=kp, ki=ki)).ipm
    rng = np.random.default_rng(n * 1000 + t)
    count = 300
    ylo, yhi = plan.y.min_int, plan.y.max_int
    # mix full-range samples, small steps around a level (unsaturated band) and the extremes
    ysp = rng.integers(ylo, yhi + 1, count)
    y = rng.integers(ylo, yhi + 1, count)
    small = rng.random(count) < 0.5
    base = rng.integers(-(1 << n), 1 << n, count)
    y[small] = base[small]
    band = (1 << (2 * n)) // max(plan.ki_q, 1) + 3          # |E| where Ki E reaches 1
    ysp[small] = base[small] + rng.integers(-band, band + 1, small.sum())
    ysp = np.clip(ysp, ylo, yhi)
    ysp[:4] = [yhi, ylo, yhi, ylo]
    y[:4] = [ylo, yhi, ylo, yhi]
    valid = rng.random(count) < 0.7
    _, got = run_ipm(plan, ysp, y, valid)
    assert got == ipm_reference(plan, ysp, y, valid)
    # the golden model agrees on every valid sample (it holds its outputs on invalid ones)
    gold = golden_fuzzypi.run(controller_system_plan(paper_controller(n=n, t=t, kp=kp, ki=ki)), ysp, y, valid)
    for key, col in (("e", 0), ("ed", 1), ("x0", 2), ("x1", 3)):
        assert [g[col] for g, v in zip(got, valid) if v] == gold[key][valid].tolist(), key
    x0 = np.array([g[2] for g in got])
    x1 = np.array([g[3] for g in got])
    lo, hi = -(1 << n), (1 << n) - 1
    if kp > 0 and ki > 0:                  # the stimulus saturates both gains both ways
        assert {lo, hi} <= set(x0.tolist()) and {lo, hi} <= set(x1.tolist())
    if 0 < ki < 1000:                      # and visits the unsaturated band of Ki
        assert ((x1 > lo) & (x1 < hi) & (x1 != 0)).any()


@pytest.mark.parametrize("n", [4, 8, 16, 20])
def test_ipm_uses_no_multiplier(n):
    plan = controller_system_plan(paper_controller(n=n, t=4)).ipm
    dut = IPM(plan=plan)
    # 2000 = 2^11 - 2^6 + 2^4, times 2^N; at N <= 10 every ED != 0 saturates: no adder
    assert dut.kp_adders == (0 if n <= 10 else 2)
    text = rtlil.convert(dut)
    assert "$mul" not in text


def test_ipm_rejects_bad_plan():
    assert_rejects(TypeError, "plan must be an IPMPlan",
                   lambda: IPM(plan=controller_system_plan(paper_controller(n=8, t=4)).im))


# --------------------------------------------------------------------------------------------
# IM

def run_im(plan, vd, valid, rst=None, **kwargs):
    dut = IM(plan=plan, **kwargs)
    rst = rst if rst is not None else [0] * len(vd)
    got = []

    async def tb(ctx, rst_sig):
        for d, v, r in zip(vd, valid, rst):
            ctx.set(dut.vd, int(d))
            ctx.set(dut.in_valid, int(v))
            ctx.set(rst_sig, int(r))
            await ctx.tick()
            got.append((ctx.get(dut.r), ctx.get(dut.out_valid)))

    simulate(dut, tb)
    return got


def im_reference(plan, vd, valid, rst=None):
    """R and out_valid after each clock edge (docs/numerics.md §IM, synchronous reset)."""
    rst = rst if rst is not None else [0] * len(vd)
    r = 0
    rows = []
    for d, v, x in zip(vd, valid, rst):
        if x:
            r, v = 0, 0
        elif v:
            r = sat(int(d) + r, plan.vmin_q, plan.vmax_q)
        rows.append((r, int(bool(v))))
    return rows


def test_im_pinned_at_limits_and_leaving_them():
    # N = 8, vmin/vmax = -/+0.2 -> -/+51
    plan = controller_system_plan(paper_controller(n=8, t=4)).im
    assert (plan.vmin_q, plan.vmax_q) == (-51, 51)
    vd = [30, 30, 30, -1, 100, -256, -256, 2, -2, 255, -256]
    valid = [1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1]
    got = run_im(plan, vd, valid)
    assert [g[0] for g in got] == [30, 51, 51, 50, 50, -51, -51, -49, -51, 51, -51]
    assert [g[1] for g in got] == valid


@pytest.mark.parametrize("n,vmin,vmax", [
    (8, -0.2, 0.2), (16, -0.35, 0.35), (12, -3.0, 5.0), (4, 0.0, 0.5), (20, -0.2, 0.0),
    (10, -1000.0, 1000.0),
])
def test_im_random_against_reference(n, vmin, vmax):
    plan = controller_system_plan(paper_controller(n=n, t=4, vmin=vmin, vmax=vmax)).im
    rng = np.random.default_rng(n)
    count = 300
    # long runs of one sign push the accumulator onto each limit and off it again
    signs = np.repeat(rng.choice([-1, 1], count // 20), 20)
    vd = signs * rng.integers(0, 1 << n, count)
    vd = np.clip(vd, -(1 << n), (1 << n) - 1)
    valid = rng.random(count) < 0.75
    rst = np.zeros(count, bool)
    rst[count // 2: count // 2 + 2] = True                  # reset in mid-stream
    got = run_im(plan, vd, valid, rst)
    want = im_reference(plan, vd, valid, rst)
    assert got == want
    # the golden IM agrees on the valid samples of each side of the reset
    for part in (slice(0, count // 2), slice(count // 2 + 2, count)):
        ok = valid[part]
        _, r_gold = golden_fuzzypi.im(plan, vd[part][ok])
        assert [g[0] for g, v in zip(got[part], ok) if v] == r_gold.tolist()
    rs = [w[0] for w in want]
    if vmax - vmin < 100:
        assert plan.vmax_q in rs and plan.vmin_q in rs      # the stimulus reached both limits


@pytest.mark.parametrize("form,latency", [
    ({}, 1), ({"parallel": True}, 1), ({"parallel": True, "registered_input": True}, 3),
])
@pytest.mark.parametrize("n,vmin,vmax", [(8, -0.2, 0.2), (12, -3.0, 5.0), (10, 0.0, 0.5)])
def test_im_forms_equal_the_reference_at_their_latency(form, latency, n, vmin, vmax):
    plan = controller_system_plan(paper_controller(n=n, t=4, vmin=vmin, vmax=vmax)).im
    assert IM(plan=plan, **form).latency == latency
    rng = np.random.default_rng(n + latency)
    count = 400
    signs = np.repeat(rng.choice([-1, 1], count // 20), 20)
    vd = np.clip(signs * rng.integers(0, 1 << n, count), -(1 << n), (1 << n) - 1)
    valid = rng.random(count) < 0.75
    got = run_im(plan, vd, valid, **form)
    want = im_reference(plan, vd, valid)
    # after the edge that ends cycle k + latency - 1: the R and out_valid of sample k
    assert got[latency - 1:] == want[:count - latency + 1]
    rs = [w[0] for w in want]
    assert plan.vmax_q in rs and plan.vmin_q in rs


def test_im_registered_input_needs_the_parallel_form():
    plan = controller_system_plan(paper_controller(n=8, t=4)).im
    assert_rejects(ValueError, "registered_input applies to the parallel form only",
                   lambda: IM(plan=plan, registered_input=True))


def test_im_rejects_bad_plan():
    assert_rejects(TypeError, "plan must be an IMPlan",
                   lambda: IM(plan=controller_system_plan(paper_controller(n=8, t=4)).ipm))


# --------------------------------------------------------------------------------------------
# FuzzyPI against the golden model, cycle by cycle

def controller_stimulus(plan, count, seed):
    """ysp, y, in_valid, rst per cycle: random levels, steps that saturate x0 and x1, long runs
    of one error sign (the accumulator pinned at vmax / vmin and leaving it), in_valid gaps and
    one reset in mid-stream."""
    rng = np.random.default_rng(seed)
    n = plan.n
    ylo, yhi = plan.ipm.y.min_int, plan.ipm.y.max_int
    ysp = np.empty(count, np.int64)
    y = np.empty(count, np.int64)
    i = 0
    while i < count:
        run = min(int(rng.integers(4, 24)), count - i)
        kind = rng.integers(0, 4)
        level = int(rng.integers(ylo // 2, yhi // 2))
        if kind == 0:        # anything anywhere: x0 and x1 saturate either way
            ysp[i:i + run] = rng.integers(ylo, yhi + 1, run)
            y[i:i + run] = rng.integers(ylo, yhi + 1, run)
        elif kind == 1:      # a held error of one sign: x1 holds, ed = 0, r runs to a limit
            err = int(rng.choice([-1, 1])) * int(rng.integers(1, 40 << n))
            ysp[i:i + run] = level + err
            y[i:i + run] = level
        elif kind == 2:      # small errors around a level: the unsaturated bands of Kp and Ki
            ysp[i:i + run] = level
            y[i:i + run] = level + rng.integers(-(4 << n) // 10, (4 << n) // 10 + 1, run)
        else:                # y creeps towards the set point: small ed, x0 in its linear band
            step = int(rng.integers(1, (1 << max(0, n - 10)) + 2))
            ysp[i:i + run] = level
            y[i:i + run] = level - step * (run - np.arange(run))
        i += run
    ysp = np.clip(ysp, ylo, yhi)
    y = np.clip(y, ylo, yhi)
    valid = rng.random(count) < 0.8
    valid[:3] = True
    rst = np.zeros(count, bool)
    k = count * 3 // 5
    rst[k:k + 2] = True
    return ysp, y, valid, rst


def expected_outputs(plan, latency, ysp, y, valid, rst, extra, divider="binary32"):
    """(out_valid, r) after each clock edge, from golden.fuzzypi.run per reset segment (its
    TS-FIM with ``divider``).

    A sample taken at cycle c (in_valid, no reset) reaches r at edge c + latency - 1 unless a
    reset edge comes first; a reset clears everything in flight, E_prev and R_prev.
    """
    count = len(ysp)
    total = count + extra
    done = {}                                     # edge -> R
    c = 0
    while c < count:
        if rst[c]:
            c += 1
            continue
        end = c
        while end < count and not rst[end]:
            end += 1
        gold = golden_fuzzypi.run(plan, ysp[c:end], y[c:end], valid[c:end], divider=divider)
        for i in range(c, end):
            edge = i + latency - 1
            if valid[i] and (end == count or edge < end):
                done[edge] = int(gold["r"][i - c])
        c = end
    ov, rr = [], []
    r = 0
    for edge in range(total):
        if edge < count and rst[edge]:
            r, v = 0, 0
        elif edge in done:
            r, v = done[edge], 1
        else:
            v = 0
        ov.append(v)
        rr.append(r)
    return ov, rr


def run_controller(dut, inputs, outputs, count, extra):
    """Drive ``inputs`` (port name -> per-cycle values, plus "rst") for ``count`` cycles and
    zeros for ``extra`` more; return each output after every clock edge.

    The input ports are driven from one packed signal so that the testbench changes them all
    at once (one settle of the combinational logic per cycle).
    """
    names = [name for name in inputs if name != "rst"]
    ports = [getattr(dut, name) for name in names]
    m = Module()
    m.domains.sync = cd = ClockDomain("sync")
    m.submodules.dut = dut
    packed = Signal(sum(len(p) for p in ports))
    m.d.comb += Cat(*ports).eq(packed)
    offsets = np.cumsum([0] + [len(p) for p in ports])
    word = [0] * (count + extra)
    for name, port, off in zip(names, ports, offsets):
        mask = (1 << len(port)) - 1
        for c in range(count):
            word[c] |= (int(inputs[name][c]) & mask) << int(off)
    rst_in = list(inputs.get("rst", [0] * count)) + [0] * extra
    got = {name: [] for name in outputs}

    async def tb(ctx):
        last_rst = 0
        for c in range(count + extra):
            ctx.set(packed, word[c])
            if int(rst_in[c]) != last_rst:
                last_rst = int(rst_in[c])
                ctx.set(cd.rst, last_rst)
            await ctx.tick()
            for name in outputs:
                got[name].append(ctx.get(getattr(dut, name)))

    sim = Simulator(m)
    sim.add_clock(1e-6)
    sim.add_testbench(tb)
    sim.run()
    return got


def custom_spec(**kw):
    system = random_grid_system(7, n=12, t=4, f_range=(3, 5))
    return dataclasses.replace(system, fuzzypi=dict(system.fuzzypi, **kw))


# (spec, arch, cycles): the one-shot tops simulate slowly (the whole datapath settles on every
# input change), so they run fewer cycles
CONTROLLER_CASES = [
    pytest.param(paper_controller(n=8, t=10), "oneshot", 200, id="paper-n8-t10-oneshot"),
    pytest.param(paper_controller(n=8, t=10), "pipeline", 300, id="paper-n8-t10-pipeline"),
    pytest.param(paper_controller(n=16, t=10), "oneshot", 150, id="paper-n16-t10-oneshot"),
    pytest.param(paper_controller(n=16, t=10), "pipeline", 300, id="paper-n16-t10-pipeline"),
    pytest.param(custom_spec(kp=3.0, ki=0.7, vmin=-0.5, vmax=0.3), "pipeline", 300,
                 id="custom-n12-t4-kp3-asym-pipeline"),
    pytest.param(custom_spec(kp=3.0, ki=0.7, vmin=0.0, vmax=0.3), "oneshot", 200,
                 id="custom-n12-t4-vmin0-oneshot"),
]

# explicit TS-FIMM cuts: the IM folded into the last stage, and a registered TS-FIM output
STAGES_CASES = [
    pytest.param(("in", "mfm", "om"), 4, id="in-mfm-om"),
    pytest.param(("out",), 2, id="out"),
    pytest.param(("in", "mfm", "om", "wm", "sum", "fp2f", "div", "out"), 9, id="all-cuts"),
]


def left_a_limit(rr, lo, hi):
    """True when r sits on a limit and later takes a value strictly inside the limits."""
    return any(a in (lo, hi) and lo < b < hi for a, b in zip(rr, rr[1:]))


@pytest.mark.parametrize("spec,arch,count", CONTROLLER_CASES)
def test_fuzzypi_against_golden(spec, arch, count):
    from hdl_gen.fuzzypi import FuzzyPI
    plan = controller_system_plan(spec)
    dut = FuzzyPI(plan=plan, arch=arch)
    assert dut.latency == (1 if arch == "oneshot" else 5)
    check_controller(plan, dut, count)


@pytest.mark.parametrize("stages,latency", STAGES_CASES)
def test_fuzzypi_explicit_stages_against_golden(stages, latency):
    from hdl_gen.fuzzypi import FuzzyPI
    plan = controller_system_plan(paper_controller(n=10, t=6))
    dut = FuzzyPI(plan=plan, arch="pipeline", stages=stages)
    assert dut.stages == stages
    assert dut.latency == latency
    check_controller(plan, dut, 200)


def check_controller(plan, dut, count):
    arch = dut.arch
    extra = 12
    ysp, y, valid, rst = controller_stimulus(plan, count, seed=plan.n + len(arch))
    got = run_controller(dut, {"ysp": ysp, "y": y, "in_valid": valid, "rst": rst},
                         ("out_valid", "r"), count, extra)
    ov, rr = expected_outputs(plan, dut.latency, ysp, y, valid, rst, extra)
    assert got["out_valid"] == ov
    assert got["r"] == rr
    # the stimulus did what it is meant to: x0 and x1 saturated both ways, both limits reached,
    # a limit left, results before and after the reset
    gold = golden_fuzzypi.run(plan, ysp, y, valid)
    lo, hi = -(1 << plan.n), (1 << plan.n) - 1
    for key in ("x0", "x1"):
        assert {lo, hi} <= set(gold[key].tolist()), key
    vmin, vmax = plan.im.vmin_q, plan.im.vmax_q
    assert vmax in rr and (vmin in rr if vmin < 0 else True)
    assert left_a_limit(rr, vmin, vmax)
    k = count * 3 // 5
    assert sum(ov[:k]) > count // 4 and sum(ov[k + 2:]) > count // 8


@pytest.mark.parametrize("arch", ["oneshot", "pipeline"])
def test_fuzzypi_latency_is_measured(arch):
    from hdl_gen.fuzzypi import FuzzyPI
    plan = controller_system_plan(paper_controller(n=8, t=4))
    dut = FuzzyPI(plan=plan, arch=arch)
    edges = []

    async def tb(ctx, rst):
        ctx.set(dut.ysp, 40 << plan.n)           # a large error: r moves off 0
        ctx.set(dut.in_valid, 1)
        for edge in range(12):
            await ctx.tick()
            ctx.set(dut.in_valid, 0)
            if ctx.get(dut.out_valid):
                edges.append((edge + 1, ctx.get(dut.r)))

    simulate(dut, tb)
    assert len(edges) == 1
    assert edges[0][0] == dut.latency
    assert edges[0][1] == int(golden_fuzzypi.run(plan, [40 << plan.n], [0])["r"][0]) != 0


def test_fuzzypi_rejects_bad_parameters():
    from hdl_gen.fuzzypi import FuzzyPI
    plan = controller_system_plan(paper_controller(n=8, t=4))
    assert_rejects(TypeError, "plan must be a GeneralControllerPlan", lambda: FuzzyPI(plan=plan.ipm))
    assert_rejects(ValueError, "arch must be one of", lambda: FuzzyPI(plan=plan, arch="fast"))
