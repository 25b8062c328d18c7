"""The golden model (golden.general.model) of v1 controllers (golden.general.convert.
controller_plan) against hand values from docs/numerics.md, numpy float32 and the float64
reference / ideal quantiser (golden.general.reference)."""

import warnings

import numpy as np
import pytest

from golden.general.system import MF
from golden.spec import SpecWarning, as_v1, paper_v1, v1_controller
from golden.float32 import bits_to_float
from golden.general.convert import controller_plan
from golden.general.random_system import random_grid_system
from golden.general.model import degree, evaluate_pair
from golden.general.model import evaluate as evaluate_general
from golden.quotient import binary32_quotient
from golden.general.reference import evaluate_float, ideal_quantiser, mf_degree


def plan_of(spec, **kw):
    """The golden model's plan of a v1 spec (rounding warnings of random specs silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return controller_plan(spec.system, **kw)


def reference_tsfim(spec, x0, x1):
    """The float64 system of ``spec`` at the points (x0, x1), broadcast."""
    x0, x1 = np.broadcast_arrays(np.asarray(x0, dtype=float), np.asarray(x1, dtype=float))
    out = evaluate_float(spec.system, np.column_stack([x0.ravel(), x1.ravel()]))
    return out[:, 0].reshape(x0.shape)


def ideal_pair(spec, x0, x1):
    """The ideal quantiser of ``spec`` at the raw points (x0, x1), broadcast."""
    x0, x1 = np.broadcast_arrays(np.asarray(x0), np.asarray(x1))
    out = ideal_quantiser(spec.system, np.column_stack([x0.ravel(), x1.ravel()]))
    return out[:, 0].reshape(x0.shape)


def mf_degrees(spec, x, *, input_index):
    """Float64 degrees (x.shape + (F,)) of every MF of one input."""
    mfs = spec.system.inputs[input_index].mfs
    return np.stack([mf_degree(m, x) for m in mfs], axis=-1)


def memberships(plan, x, *, input_index):
    """Degrees (samples, F_i) of every MF of input ``input_index``."""
    x = np.asarray(x, dtype=np.int64).reshape(-1)
    return np.stack([degree(mf, x, plan=plan) for mf in plan.inputs[input_index].mfs], axis=1)


def evaluate(plan, x0, x1, divider="binary32"):
    return evaluate_pair(plan, x0, x1, divider=divider)


def trace(plan, x0, x1, divider="binary32"):
    """The model's trace of output 0 with the binary32 patterns of its quotient."""
    x0, x1 = np.broadcast_arrays(np.asarray(x0, dtype=np.int64), np.asarray(x1, dtype=np.int64))
    raw = np.stack([x0.reshape(-1), x1.reshape(-1)], axis=1)
    tr = evaluate_general(plan, raw, trace=True, divider=divider)
    op = plan.outputs[0]
    num, den = tr["num"][:, 0], tr["den"][:, 0]
    qt = binary32_quotient(num, den, n=plan.n, zf=op.zf, vd_q=plan.x, den_frac=plan.so)
    return {"mu0": tr["mu"][0], "mu1": tr["mu"][1], "o": tr["o"], "z": tr["z"][0],
            "wm": tr["o"] * tr["z"][0], "num": num, "den": den, "a_f32": qt["a_f32"],
            "b_f32": qt["b_f32"], "q_f32": qt["q_f32"], "vd": tr["vd"][:, 0]}


def scale_of(plan):
    sc = plan.outputs[0].scale
    return sc.center, sc.scale

PAPER_NAMES = ("LN", "MN", "SN", "ZZ", "SP", "MP", "LP")


def paper_mu(n, t, x):
    """Golden membership degrees of the paper's MFs at the real points x (exact on [sV.N])."""
    plan = plan_of(paper_v1(n=n, t=t))
    raw = np.array([round(v * 2**n) for v in x], dtype=np.int64)
    assert np.array_equal(raw / 2**n, np.asarray(x, dtype=np.float64))   # points are exact
    return memberships(plan, raw, input_index=0)


# Hand table: degree of each paper MF (LN MN SN ZZ SP MP LP) at points of the [sV.N] grid.
# LN = μRT(-0.75, -0.5), LP = μLT(0.5, 0.75), the others triangles between neighbouring centres.
HAND = {
    -1.0:   {"LN": 1.0},
    -0.75:  {"LN": 1.0},                 # x <= c: 1; MN rises from 0 at its foot
    -0.625: {"LN": 0.5, "MN": 0.5},
    -0.5:   {"MN": 1.0},                 # triangle centre: the fall branch, 1
    -0.25:  {"SN": 1.0},
    -0.125: {"SN": 0.5, "ZZ": 0.5},
    0.0:    {"ZZ": 1.0},
    0.125:  {"ZZ": 0.5, "SP": 0.5},
    0.3125: {"SP": 0.75, "MP": 0.25},
    0.5:    {"MP": 1.0},
    0.625:  {"MP": 0.5, "LP": 0.5},
    0.75:   {"LP": 1.0},
}


@pytest.mark.parametrize("n, t", [(8, 4), (8, 10), (12, 6), (16, 10), (20, 12), (4, 2)])
def test_paper_mf_values_at_breakpoints(n, t):
    points = [x for x in HAND if (x * 2**n) == int(x * 2**n)]
    mu = paper_mu(n, t, points)
    for row, x in zip(mu, points):
        expected = [int(HAND[x].get(name, 0.0) * 2**n) for name in PAPER_NAMES]
        assert row.tolist() == expected, (x, row.tolist(), expected)
    # the largest input, 1 - 2^-N: LP = 1 and nothing else
    top = memberships(plan_of(paper_v1(n=n, t=t)), [2**n - 1], input_index=0)
    assert top[0].tolist() == [0] * 6 + [2**n]


def test_paper_mf_value_off_breakpoints():
    # N = 8: x = -179/256 (~ -0.7). LN = (d - x)/(d - c) = (-128 + 179)/64 = 51/64 -> 204/256;
    # MN = (x - a)/(m - a) = (-179 + 192)/64 = 13/64 -> 52/256 (exact: k is a power of two)
    plan = plan_of(paper_v1(n=8, t=4))
    assert memberships(plan, [-179], input_index=0)[0].tolist() == [204, 52, 0, 0, 0, 0, 0]
    assert memberships(plan, [-179], input_index=1)[0].tolist() == [204, 52, 0, 0, 0, 0, 0]


def thirds_spec(**kw):
    """N = 8, T = 2, ramps of width 3 (0.75): the slope constant k is rounded."""
    mfs = (MF("A", "rt", (-0.75, 0.0)),
           MF("B", "tri", (-0.75, 0.0, 0.5)),
           MF("C", "lt", (0.0, 0.5)))
    zero = tuple((0.0,) * 3 for _ in range(3))
    args = dict(n=8, t=2, mfs0=mfs, mfs1=mfs, a=zero, b=zero, c=zero)
    args.update(kw)
    return v1_controller(**args)


def test_ramp_with_rounded_slope_constant():
    # the plain N-bit plan (no guard bits), so the hand values below are in units 2^-8
    plan = plan_of(thirds_spec(), mu_guard_bits=0)
    # numerics.md: F = 8, HI - LO = 3, g = F - T + 2 bitlen(3) + 1 = 11,
    # k = ceil(2^(N + T - F + g) / 3) = ceil(8192 / 3 = 2730.67) = 2731
    rise = plan.inputs[0].mfs[1].sides[0]
    assert (rise.k, rise.g) == (2731, 11)
    x = np.array([-256, -192, -128, -64, -1, 0, 1])
    mu = memberships(plan, x, input_index=0)
    # rt(-0.75, 0): delta = 0 - X; ramp = sat(rhu(delta * 2731, 11), 0, 256)
    #   X=-256: 699136 -> 341 -> sat 256; X=-192: (524352 + 1024) >> 11 = 256;
    #   X=-128: (349568 + 1024) >> 11 = 171; X=-64: (174784 + 1024) >> 11 = 85;
    #   X=-1: (2731 + 1024) >> 11 = 1; X=0: 0; X=1: (-2731 + 1024) >> 11 = -1 -> sat 0
    # (the exact ramp -X/192 rounded half up: 341.3, 256, 170.7, 85.3, 1.3, 0, -1.3)
    assert mu[:, 0].tolist() == [256, 256, 171, 85, 1, 0, 0]
    # tri(-0.75, 0, 0.5), rise for X < 0: delta = X + 192
    #   X=-256: negative -> 0; X=-192: 0; X=-128: 85; X=-64: 171;
    #   X=-1: 191 * 2731 = 521621 -> (521621 + 1024) >> 11 = 255 (exact 254.67)
    # fall from X = 0 (width 2 = 0.5): 256 at 0, (128 - 1) * 2 = 254 at X=1
    assert mu[:, 1].tolist() == [0, 0, 85, 171, 255, 256, 254]
    # lt(0, 0.5): rise, 0 up to X = 0, 2 at X = 1
    assert mu[:, 2].tolist() == [0, 0, 0, 0, 0, 0, 2]


def test_ramp_with_guard_bits():
    # the default plan gives the width-3 ramps 4 guard bits: M = 12, units 2^-12;
    # numerics.md: g = 11 as before, k = ceil(2^(M + T - F + g) / 3) = ceil(2^17 / 3) = 43691
    plan = plan_of(thirds_spec())
    assert plan.m == 12
    rise = plan.inputs[0].mfs[1].sides[0]
    assert (rise.k, rise.g) == (43691, 11)
    x = np.array([-256, -192, -128, -64, -1, 0, 1])
    mu = memberships(plan, x, input_index=0)
    # rt(-0.75, 0): -X/192 of 4096 = 5461.3 (sat 4096), 4096, 2730.7, 1365.3, 21.3, 0, -21.3
    assert mu[:, 0].tolist() == [4096, 4096, 2731, 1365, 21, 0, 0]
    # tri rise (X + 192)/192: X=-128: 1365.3, X=-64: 2730.7, X=-1: 191/192 -> 4074.7 -> 4075;
    # fall of width 0.5 from X = 0: 4096 at 0, (128 - 1)/128 of 4096 = 4064 at X = 1
    assert mu[:, 1].tolist() == [0, 0, 1365, 2731, 4075, 4096, 4064]
    assert mu[:, 2].tolist() == [0, 0, 0, 0, 0, 0, 32]


def test_rule_strength_is_min_and_rule_order():
    plan = plan_of(paper_v1(n=8, t=4))
    # x0 = -0.625 (LN .5, MN .5), x1 = 0.3125 (SP .75, MP .25)
    tr = trace(plan, [-160], [80])
    o = tr["o"][0].reshape(7, 7)
    expected = np.zeros((7, 7), dtype=np.int64)
    expected[0, 4] = 128    # min(LN .5, SP .75)
    expected[0, 5] = 64     # min(LN .5, MP .25)
    expected[1, 4] = 128
    expected[1, 5] = 64
    assert np.array_equal(o, expected)
    assert tr["den"][0] == 384


def test_paper_output_by_hand():
    # x0 = -0.625 (LN .5, MN .5), x1 = 0 (ZZ 1), N = 8: zf = N + 4 = 12 (A = B = 1/16 exact)
    # Z(LN,ZZ) = -0.625/16 + (-0.75 + 0)/2 = -0.4140625 = -1696 / 2^12
    # Z(MN,ZZ) = -0.625/16 + (-0.5 + 0)/2  = -0.2890625 = -1184 / 2^12
    # A = 128 * (-1696) + 128 * (-1184) = -368640 (units 2^-20), B = 256 (units 2^-8)
    # VD = (-0.4140625 - 0.2890625) / 2 = -0.3515625 = -90 / 2^8
    plan = plan_of(paper_v1(n=8, t=4))
    assert plan.outputs[0].zf == 12
    tr = trace(plan, [-160], [0])
    g_ln, g_mn = 0 * 7 + 3, 1 * 7 + 3
    assert tr["z"][0, g_ln] == -1696 and tr["z"][0, g_mn] == -1184
    assert tr["wm"][0, g_ln] == 128 * -1696
    assert tr["num"][0] == -368640 and tr["den"][0] == 256
    assert bits_to_float(tr["a_f32"])[0] == np.float32(-368640 / 2**20)
    assert bits_to_float(tr["b_f32"])[0] == np.float32(1.0)
    assert bits_to_float(tr["q_f32"])[0] == np.float32(-0.3515625)
    assert tr["vd"][0] == -90
    assert evaluate(plan, [-160], [0]).tolist() == [-90]


def test_consequent_rounding_half_up():
    # N = 12, Aq = 3, Bq = 1 (odd): no common trailing zeros, zf = min(2N, N + 8) = 20,
    # z_shift = 4: Z = rhu(3 X0 + X1 + Cq 2^12, 4)
    two = (MF("", "rt", (-0.5, 0.5)), MF("", "lt", (-0.5, 0.5)))
    a = ((3 / 4096, 0.0), (0.0, 0.0))
    b = ((1 / 4096, 0.0), (0.0, 0.0))
    c = ((0.0, 0.0), (0.0, 0.0))
    plan = plan_of(v1_controller(n=12, t=2, mfs0=two, mfs1=two, a=a, b=b, c=c))
    assert (plan.outputs[0].zf, plan.outputs[0].z_shift) == (20, 4)
    x0 = np.array([0, 0, 0, 0, 5, -5, 3, 0])
    x1 = np.array([8, -8, 24, -24, 0, 0, -1, 7])
    #   zfull:      8   -8   24  -24   15  -15   8    7
    #   /16:      0.5 -0.5  1.5 -1.5  .94  -.94 0.5  .44  -> half up
    assert trace(plan, x0, x1)["z"][:, 0].tolist() == [1, 0, 2, -1, 1, -1, 1, 0]


def test_output_scale_holds_consequents_beyond_one():
    full = tuple((0.9,) * 7 for _ in range(7))
    zero = tuple((0.0,) * 7 for _ in range(7))
    spec = paper_v1(n=8, t=4).replace(a=full, b=full, c=zero)
    plan = plan_of(spec)
    # z reaches +-1.8 over the input box, but a v1 output keeps its unit scale (centre 0,
    # scale 1, docs/numerics.md §1) and saturates beyond it, as the v1 [sV.N] output:
    # x0 = x1 = 255/256: only (LP, LP), z = 1.79 -> 2^8 - 1; x0 = x1 = -1: z = -1.8 -> -2^8;
    # x0 = x1 = 1/4: only (SP, SP), z = 0.9/4 + 0.9/4 = 0.45 -> 115.2 -> 115
    assert scale_of(plan) == (0.0, 1.0)
    vd = evaluate(plan, [255, -256, 0, 64], [255, -256, 0, 64]).tolist()
    assert vd == [255, -256, 0, 115]


def test_zero_denominator_gives_zero():
    gap = (MF("", "rt", (-0.5, -0.25)), MF("", "lt", (0.25, 0.5)))
    coef = ((0.5, 0.5), (0.5, 0.5))
    with pytest.warns(SpecWarning, match="gaps"):
        spec = v1_controller(n=8, t=4, mfs0=gap, mfs1=gap, a=coef, b=coef, c=coef)
    plan = plan_of(spec)
    tr = trace(plan, [0, 0, -256], [-256, 0, -256])
    assert tr["den"].tolist() == [0, 0, 256]
    assert tr["num"][:2].tolist() == [0, 0]
    assert tr["vd"][:2].tolist() == [0, 0]
    # x0 = x1 = -1: only rule (0, 0), z = 0.5 (-1) + 0.5 (-1) + 0.5 = -0.5: -128 in units
    # 2^-8 (the v1 output keeps its unit scale although the consequents reach 1.5)
    assert scale_of(plan) == (0.0, 1.0)
    assert tr["vd"][2] == -128


def test_trace_shapes_and_consistency():
    spec = as_v1(random_grid_system(3, n=10, t=5))
    plan = plan_of(spec)
    rng = np.random.default_rng(0)
    x0 = rng.integers(-1024, 1024, 500)
    x1 = rng.integers(-1024, 1024, 500)
    tr = trace(plan, x0, x1)
    s, r = 500, len(spec.mfs0) * len(spec.mfs1)
    assert tr["mu0"].shape == (s, len(spec.mfs0)) and tr["mu1"].shape == (s, len(spec.mfs1))
    for key in ("o", "z", "wm"):
        assert tr[key].shape == (s, r)
    for key in ("num", "den", "a_f32", "b_f32", "q_f32", "vd"):
        assert tr[key].shape == (s,)
    for key in ("a_f32", "b_f32", "q_f32"):
        assert tr[key].dtype == np.uint32
    assert np.array_equal(tr["vd"], evaluate(plan, x0, x1))
    assert np.array_equal(tr["o"].sum(axis=1), tr["den"])
    # every signal inside its planned format
    assert tr["mu0"].min() >= 0 and tr["mu0"].max() <= 1 << plan.m
    op = plan.outputs[0]
    for g, tm in enumerate(op.terms):
        assert tm.z.min_int <= tr["z"][:, g].min() and tr["z"][:, g].max() <= tm.z.max_int
        assert tm.wm.min_int <= tr["wm"][:, g].min() and tr["wm"][:, g].max() <= tm.wm.max_int
    assert op.num.min_int <= tr["num"].min() and tr["num"].max() <= op.num.max_int
    assert tr["den"].max() <= op.den.max_int


def test_evaluate_keeps_shape_and_blocks_agree():
    plan = plan_of(paper_v1(n=12, t=8))
    rng = np.random.default_rng(1)
    x0 = rng.integers(-4096, 4096, (300, 250))      # more samples than one internal block
    x1 = rng.integers(-4096, 4096, (300, 250))
    vd = evaluate(plan, x0, x1)
    assert vd.shape == (300, 250) and vd.dtype == np.int64
    assert np.array_equal(vd[7], evaluate(plan, x0[7], x1[7]))


@pytest.mark.parametrize("seed, n", [(0, 16), (1, 20), (2, 12), (3, 18), (4, 8)])
def test_binary32_stages_against_numpy(seed, n):
    # FP2F, the division and F2FP of the model checked with numpy float32 as the oracle
    spec = as_v1(random_grid_system(seed, n=n))
    plan = plan_of(spec)
    rng = np.random.default_rng(seed)
    x0 = rng.integers(-(2**n), 2**n, 4000)
    x1 = rng.integers(-(2**n), 2**n, 4000)
    tr = trace(plan, x0, x1)
    num, den = tr["num"], tr["den"]
    exact = np.abs(num) < 2**53                    # float64 holds num exactly
    a_ref = (num.astype(np.float64) * 2.0 ** -plan.outputs[0].num.frac_bits).astype(np.float32)
    b_ref = (den.astype(np.float64) * 2.0 ** -plan.so).astype(np.float32)
    assert exact.all()
    assert np.array_equal(tr["a_f32"], a_ref.view(np.uint32))
    assert np.array_equal(tr["b_f32"], b_ref.view(np.uint32))
    q_ref = bits_to_float(tr["a_f32"]) / bits_to_float(tr["b_f32"])
    assert np.array_equal(tr["q_f32"], q_ref.view(np.uint32))
    vd_ref = np.clip(np.floor(q_ref.astype(np.float64) * 2.0**n + 0.5), -(2**n), 2**n - 1)
    assert np.array_equal(tr["vd"], vd_ref.astype(np.int64))


def test_numerator_beyond_24_bits_is_rounded_by_fp2f():
    # N = 16: |A| reaches 2^36 units, so FP2F really rounds; check such samples exist
    plan = plan_of(paper_v1(n=16, t=10))
    rng = np.random.default_rng(5)
    tr = trace(plan, rng.integers(-(2**16), 2**16, 5000), rng.integers(-(2**16), 2**16, 5000))
    big = np.abs(tr["num"]) >= 2**24
    assert big.sum() > 100
    back = bits_to_float(tr["a_f32"][big]).astype(np.float64) * 2.0 ** (16 + plan.outputs[0].zf)
    assert not np.array_equal(back, tr["num"][big].astype(np.float64))


@pytest.mark.parametrize("n, t", [(8, 4), (10, 6), (12, 8), (14, 10), (16, 4), (20, 12)])
def test_paper_controller_matches_ideal_quantiser(n, t):
    spec = paper_v1(n=n, t=t)
    plan = plan_of(spec)
    g = np.arange(-(2**n), 2**n, max(1, 2 ** (n - 6)))
    x0, x1 = np.meshgrid(g, g, indexing="ij")
    vd = evaluate(plan, x0, x1)
    vq = ideal_pair(spec, x0, x1)
    diff = np.abs(vd - vq)
    # the paper's constants are exact: only binary32 rounding near ties can move VD by 1 LSB
    assert diff.max() <= 1
    assert np.mean(diff == 0) >= 0.995
    # and VD is the float64 value on the quantised inputs rounded once, give or take the
    # binary32 error (relative 2^-23 of |v| <= 1, i.e. 2^(N-23) LSB)
    v64 = reference_tsfim(spec, x0 / 2**n, x1 / 2**n) * 2**n
    assert np.max(np.abs(vd - v64)) <= 0.5 + 2.0 ** (n - 22)


@pytest.mark.parametrize("seed", range(12))
def test_random_specs_close_to_ideal_quantiser(seed):
    spec = as_v1(random_grid_system(seed))
    plan = plan_of(spec)
    n = spec.n
    rng = np.random.default_rng(seed)
    x0 = rng.integers(-(2**n), 2**n, 5000)
    x1 = rng.integers(-(2**n), 2**n, 5000)
    sc = plan.outputs[0].scale
    assert scale_of(plan) == (0.0, 1.0)              # a v1 output: unit scale, saturating
    y = sc.to_phys(evaluate(plan, x0, x1), n)
    # against the float64 TS-FIM at the quantised inputs saturated to the output's range
    # [-1, 1 - 2^-N] (docs/numerics.md §1), in output LSBs
    ref = np.clip(reference_tsfim(spec, x0 / 2**n, x1 / 2**n), -1.0, 1.0 - 2.0 ** -n)
    err = np.abs(y - ref) / (sc.scale * 2.0 ** -n)
    # coefficients and degrees rounded with guard bits: within 1 LSB on most points, never far
    assert np.mean(err <= 1.5) >= 0.97
    assert err.max() <= 4.5
    diff = np.abs(evaluate(plan, x0, x1) - ideal_pair(spec, x0, x1))
    assert np.mean(diff <= 1) >= 0.97 and diff.max() <= 4


@pytest.mark.parametrize("seed", range(8))
def test_membership_within_half_lsb_of_exact(seed):
    # numerics.md: with k = ceil(...) and g = F - T + 2 bitlen(w) + 1 every ramp is the exact
    # rational degree rounded half up, so within half an LSB of the exact degree (the float64
    # degrees carry a rounding error of ~1e-16 relative)
    spec = as_v1(random_grid_system(seed))
    plan = plan_of(spec)
    n, m = spec.n, plan.m
    x = np.arange(-(2**n), 2**n, max(1, 2 ** (n - 10)))
    for i in (0, 1):
        exact = mf_degrees(spec, x / 2**n, input_index=i) * 2**m
        assert np.max(np.abs(memberships(plan, x, input_index=i) - exact)) <= 0.5 + 1e-9


def test_input_validation():
    plan = plan_of(paper_v1(n=8, t=4))
    with pytest.raises(ValueError, match=r"raw inputs must be integers in \[-256, 255\]"):
        evaluate(plan, [256], [0])
    with pytest.raises(ValueError, match=r"raw inputs must be integers in \[-256, 255\]"):
        evaluate(plan, [0], [-257])
    with pytest.raises(TypeError, match="raw must be an integer array"):
        evaluate(plan, [0.5], [0])
    with pytest.raises(TypeError, match="plan must be the GeneralPlan of a system with two"):
        evaluate(paper_v1(), [0], [0])
    with pytest.raises(ValueError, match="same shape"):
        evaluate(plan, [0, 1], [0, 1, 2])
    with pytest.raises(ValueError, match=r"output must be an integer in \[0, 0\]"):
        evaluate_pair(plan, [0], [0], output=1)
    with pytest.raises(TypeError, match="spec must be a FuzzySystem, not"):
        controller_plan("paper")
    assert evaluate(plan, [0], [0]).tolist() == [0]


@pytest.mark.parametrize("seed", range(10))
def test_membership_is_the_exact_ramp_rounded_half_up(seed):
    # numerics.md §MFM: the ramp equals the rational (x - LO)/(HI - LO) (or (HI - x)/(HI - LO))
    # rounded half up to M bits (M = N + guard bits, plan.mu) and saturated to [0, 1]. Oracle in
    # exact integers: with x = X 2^-N and breakpoints P 2^-T,
    # 2^M (x - LO)/(HI - LO) = (X 2^T - LO 2^N) 2^(M-N) / (HI - LO),
    # rounded half up as floor((2 num + den) / (2 den)).
    spec = as_v1(random_grid_system(100 + seed))
    plan = plan_of(spec)
    n, t, m = spec.n, spec.t, plan.m
    x = np.arange(-(2**n), 2**n, max(1, 2 ** (n - 11)), dtype=np.int64)
    for i in (0, 1):
        mu = memberships(plan, x, input_index=i)
        for j, mf in enumerate(plan.inputs[i].mfs):
            pts = mf.points
            xt = x << t                              # X 2^T

            def rise(lo, hi):                        # 2^M (x - lo)/(hi - lo), half up
                num = (xt - (lo << n)) << (m - n)
                den = hi - lo
                return np.clip((2 * num + den) // (2 * den), 0, 2**m)

            def fall(lo, hi):
                num = ((hi << n) - xt) << (m - n)
                den = hi - lo
                return np.clip((2 * num + den) // (2 * den), 0, 2**m)

            if mf.kind == "rt":
                want = fall(pts[0], pts[1])
            elif mf.kind == "lt":
                want = rise(pts[0], pts[1])
            else:
                want = np.where(xt < (pts[1] << n), rise(pts[0], pts[1]), fall(pts[1], pts[2]))
            assert np.array_equal(mu[:, j], want), (i, j, mf)


def test_f2fp_ties_inside_the_tsfim_round_up():
    # outputs that fall exactly half way between two LSBs, on both signs, round towards +inf
    plan = plan_of(paper_v1(n=8, t=4))
    x0, x1 = (a.ravel() for a in np.meshgrid(np.arange(-256, 256), np.arange(-256, 256, 4),
                                             indexing="ij"))
    tr = trace(plan, x0, x1)
    scaled = bits_to_float(tr["q_f32"]).astype(np.float64) * 256
    tie = scaled - np.floor(scaled) == 0.5
    assert (tie & (scaled < 0)).sum() > 50 and (tie & (scaled > 0)).sum() > 50
    assert np.array_equal(tr["vd"][tie], (scaled[tie] + 0.5).astype(np.int64))


def test_empty_and_scalar_inputs():
    plan = plan_of(paper_v1(n=8, t=4))
    assert evaluate(plan, [], []).shape == (0,)
    assert trace(plan, [], [])["o"].shape == (0, 49)
    # x0 = x1 = 0: ZZ/ZZ only, z = 0
    assert evaluate(plan, 0, 0).shape == () and int(evaluate(plan, 0, 0)) == 0


def test_wide_ramps_beyond_int64_products():
    # breakpoints far outside [-1, 1] (allowed by [sW.T]) make delta * k wider than 64 bits;
    # the degrees must still be the exact ramps rounded half up
    mfs = (MF("", "rt", (-2048.0, 1000.0)),
           MF("", "tri", (-2048.0, 0.0, 2047.0)),
           MF("", "lt", (-1.0, 2047.0)))
    coef = tuple((0.5,) * 3 for _ in range(3))
    spec = v1_controller(n=20, t=12, mfs0=mfs, mfs1=mfs, a=coef, b=coef, c=coef)
    plan = plan_of(spec)
    assert max(rp.product.width for mf in plan.inputs[0].mfs for rp in mf.sides) > 64
    m = plan.m
    assert m == 24                                     # width 3048 is not a power of two
    x = np.arange(-(2**20), 2**20, 4099)
    mu = memberships(plan, x, input_index=0)
    exact = mf_degrees(spec, x / 2**20, input_index=0) * 2**m
    assert np.max(np.abs(mu - exact)) <= 0.5 + 1e-6
    # the rt ramp at x = -1: (1000 + 1) / 3048 of 2^24 = 5509840.3 -> 5509840
    assert memberships(plan, [-(2**20)], input_index=0)[0, 0] == (2 * 1001 * 2**24 + 3048) // 6096
