"""The IPM whose gains are fields (``--tunable all``, docs/tunable.md): its products v·k, in
one multiplier or in tile products, rounded and saturated, against golden.fuzzypi.gain_sat
for gains drawn over the whole field (0, 1, the largest, small ones) and errors both
saturating and not, with and without cuts, and with a negative shift."""

import dataclasses

import numpy as np
import pytest
from amaranth.hdl import Module, Signal
from amaranth.sim import Simulator

from golden.fuzzypi import gain_sat
from golden.general.convert import load_controller
from golden.general.plan import make_system_plan
from golden.general.tunable import pi_formats
from golden.plan import gain_constant
from hdl_gen.ipm import IPM
from tb.launch import REPO_ROOT

SAMPLES = 300


def _plan(spec):
    system = load_controller(None, n=8, t=4).system if spec is None else \
        load_controller(str(REPO_ROOT / spec)).system
    return make_system_plan(system)


def _run(p, pf, cuts, tile, seed):
    dut = IPM(plan=p, cuts=cuts, state="port", fields=pf, tile=tile)
    rng = np.random.default_rng(seed)
    ks = rng.integers(0, pf.gain_max + 1, (SAMPLES, 2))
    ks[:10], ks[10:20], ks[20:30] = 0, pf.gain_max, 1
    small_k = rng.random(SAMPLES) < 0.6
    ks[small_k] = rng.integers(0, 1 << (p.n + 1), (int(small_k.sum()), 2))
    ysp = rng.integers(p.y.min_int, p.y.max_int + 1, SAMPLES)
    small = rng.random(SAMPLES) < 0.6
    y = np.where(small, ysp - rng.integers(-40, 41, SAMPLES),
                 rng.integers(p.y.min_int, p.y.max_int + 1, SAMPLES))
    y = np.clip(y, p.y.min_int, p.y.max_int)
    e = ysp - y
    ep = np.where(rng.random(SAMPLES) < 0.6, e - rng.integers(-40, 41, SAMPLES),
                  rng.integers(p.e.min_int, p.e.max_int + 1, SAMPLES))
    ep = np.clip(ep, p.e.min_int, p.e.max_int)
    want = []
    for i in range(SAMPLES):
        k0, s0 = gain_constant(int(ks[i, 0]), pf.shifts[0])
        k1, s1 = gain_constant(int(ks[i, 1]), pf.shifts[1])
        want.append((gain_sat(k0, int(e[i] - ep[i]), p.n, s0), gain_sat(k1, int(e[i]), p.n, s1)))
    got = []

    async def bench(ctx):
        for i in range(SAMPLES + dut.latency + 1):
            if i < SAMPLES:
                for port, v in ((dut.ysp, ysp[i]), (dut.y, y[i]), (dut.e_prev, ep[i]),
                                (dut.kp, ks[i, 0]), (dut.ki, ks[i, 1])):
                    ctx.set(port, int(v))
                ctx.set(dut.in_valid, 1)
            else:
                ctx.set(dut.in_valid, 0)
            if ctx.get(dut.out_valid):
                got.append((ctx.get(dut.x0), ctx.get(dut.x1)))
            await ctx.tick()

    top = Module()
    top.submodules.dut = dut
    tick = Signal()
    top.d.sync += tick.eq(~tick)        # a clock domain for a combinational IPM
    sim = Simulator(top)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    return got, want


@pytest.mark.parametrize("spec", [None, "specs/pi_general.toml"])
@pytest.mark.parametrize("cuts,tile,shifts", [
    ((), None, None),
    (("ipm_e", "ipm_m1", "ipm_p"), None, None),
    (("ipm_y", "ipm_e", "ipm_m1", "ipm_m2", "ipm_m3", "ipm_p"), 17, None),
    # 5-bit tiles: more products than the levels add (the rest summed before rhu)
    (("ipm_e", "ipm_m1"), 5, None),
    ((), None, (-2, 3)),
    (("ipm_e", "ipm_m1", "ipm_p"), 17, (-2, 3)),
])
def test_gain_fields_equal_gain_sat(spec, cuts, tile, shifts):
    p = _plan(spec)
    pf = pi_formats(p)
    if shifts is not None:
        pf = dataclasses.replace(pf, shifts=shifts)
    got, want = _run(p.ipm, pf, cuts, tile, seed=len(cuts) + (tile or 0))
    assert len(got) == SAMPLES and got == want
    # the products mattered: many results inside the saturation bounds (with the shift -2,
    # a left shift of the product, x0 saturates but for the smallest products)
    lim = (1 << p.n) - 1
    inside = [sum(1 for w in want if 0 < abs(w[j]) < lim) for j in (0, 1)]
    assert inside[0] > (0 if shifts else 30) and inside[1] > 20, inside
