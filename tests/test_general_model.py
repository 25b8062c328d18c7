"""The general-system golden model (golden.general: scaling, plan, model, reference).

(a) the paper's controller through the v2 path with the fixed divider equals the ideal
    quantiser of golden.general.reference (the exact TS-FIM at the quantised inputs rounded once: the
    paper's constants are exact), bit for bit (every input pair at N = 6, random pairs at
    N = 16);
(b) golden vs the float64 reference within 1 output LSB at the rounded inputs, for hand-written
    piecewise-linear systems whose constants are exact after scaling;
(c) their MSE within 1.05 x the ideal quantiser's;
(d) hand-computed values of tiny systems, worked out below from docs/numerics.md;
(e) the checks above fail when the model or the plan is perturbed.
"""

import dataclasses
import math
import warnings
from fractions import Fraction

import numpy as np
import pytest

import golden.general.accuracy as accuracy
import golden.general.model as gmodel
from golden.general.model import evaluate
from golden.general.plan import StepPlan, make_general_plan
from golden.general.reference import evaluate_float
from golden.general.scaling import Scale, input_scale, output_scales
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.spec import SpecWarning, paper_v1

RNG_SEED = 20261215


# -- systems --------------------------------------------------------------------------------

def paper_system(n, t):
    """The paper's controller in v1 form and its system (golden.spec.paper_v1: inputs
    x0, x1 on [-1, 1], the grid as rules, the output vd declared [-1, 1])."""
    spec = paper_v1(n=n, t=t)
    return spec, spec.system


def sys_1d(n=8):
    """k = 1, min, wtaver: a function approximator on [0, 4] (scale c = 2, s = 2) with a
    shoulder, a triangle, a trapezoid and an overlapping shoulder; linear consequents."""
    x = Input("x", 0.0, 4.0, (MF("lo", "rt", (0.0, 1.0)), MF("mid", "tri", (0.0, 1.0, 2.0)),
                              MF("hump", "trap", (1.0, 2.0, 3.0, 3.5)),
                              MF("top", "lt", (3.0, 4.0))))
    rules = (Rule((0,), ((0.5, 0.25),)), Rule((1,), ((-1.0, 2.0),)),
             Rule((2,), ((0.25, 0.5),)), Rule((3,), ((0.75, -1.5),)))
    return FuzzySystem(n=n, t=4, inputs=(x,), outputs=(Output("y", -1.0, 3.0),), rules=rules,
                       name="1d")


def sys_3in(n=8, tnorm="prod"):
    """k = 3, product t-norm: a sparse rule list with don't-care, OR, negation and weights;
    trapezoids with vertical edges (one inside the range); input ``u`` has no MFs and appears
    only in consequents."""
    e = Input("e", -1.0, 1.0, (MF("neg", "rt", (-1.0, 0.0)), MF("zero", "tri", (-1.0, 0.0, 1.0)),
                               MF("pos", "lt", (0.0, 1.0))))
    de = Input("de", -2.0, 2.0, (MF("dn", "trap", (-2.0, -2.0, -1.0, 0.0)),
                                 MF("dz", "trap", (-1.0, 0.0, 0.0, 1.0)),
                                 MF("dp", "trap", (0.0, 1.0, 2.0, 2.0)),
                                 MF("box", "trap", (-0.5, -0.5, 0.5, 0.5))))
    u = Input("u", 0.0, 8.0)
    rules = (
        Rule((0, 0, None), ((0.5, 0.25, 0.125, -1.0),)),
        Rule((0, 1, None), ((0.25, 0.0, 0.0, -0.5),)),
        Rule((1, 1, None), ((0.0, 0.0, 0.0625, 0.0),), weight=0.5),
        Rule((1, None, None), ((0.0, 0.5, 0.0, 0.25),), weight=0.75),
        Rule((2, 2, None), ((0.5, 0.25, -0.125, 1.0),)),
        Rule((2, 1, None), ((0.0, 0.0, 0.0, 0.5),), connective="or"),
        Rule((None, 3, None), ((0.0, 0.0, 0.0, 0.75),), negated=(False, True, False)),
        Rule((0, 2, None), ((1.0, 0.0, 0.0, 0.0),), negated=(True, False, False),
             connective="or", weight=0.25),
    )
    return FuzzySystem(n=n, t=5, inputs=(e, de, u), outputs=(Output("v", -2.0, 2.0),),
                       rules=rules, tnorm=tnorm, name="3in")


def sys_4in_wtsum(n=6):
    """k = 4, wtsum, two outputs (one rule drives only the first, one only the second); input
    ``a`` has a gap (-0.5, 0.5) where no rule fires (every rule names ``a``): MID there."""
    a = Input("a", -1.0, 1.0, (MF("an", "rt", (-1.0, -0.5)), MF("ap", "lt", (0.5, 1.0))))
    b = Input("b", -1.0, 1.0, (MF("bn", "rt", (-0.5, 0.5)), MF("bp", "lt", (-0.5, 0.5))))
    c = Input("c", 0.0, 2.0, (MF("cl", "rt", (0.0, 2.0)), MF("ch", "lt", (0.0, 2.0))))
    d = Input("d", -4.0, 4.0)
    rules = (
        Rule((0, 0, None, None), ((0.25, 0.0, 0.0, 0.125, 0.5), (0.0, 0.0, 0.0, 0.0, -1.0))),
        Rule((0, 1, 0, None), ((0.0, 0.5, 0.0, 0.0, 1.0), (0.5, 0.0, 0.25, 0.0, 0.0))),
        Rule((1, None, 1, None), ((0.0, 0.0, 0.5, 0.0, 0.25), None)),
        Rule((1, 0, None, None), (None, (0.0, 0.0, 0.0, 0.25, -2.0))),
        Rule((1, 1, 1, None), ((0.125, 0.125, 0.0, 0.0, 0.75), (0.0, 1.0, 0.0, 0.0, 0.5))),
    )
    return FuzzySystem(n=n, t=3, inputs=(a, b, c, d),
                       outputs=(Output("p", 0.0, 2.0), Output("q", -3.0, 1.0)), rules=rules,
                       defuzz="wtsum", name="4in")


def sys_or(n=10):
    """k = 2, min, wtaver: OR, negation and weights on a two-by-three partition."""
    x = Input("x", -4.0, 4.0, (MF("l", "rt", (-2.0, 2.0)), MF("h", "lt", (-2.0, 2.0))))
    y = Input("y", 0.0, 1.0, (MF("s", "rt", (0.0, 0.5)), MF("m", "tri", (0.0, 0.5, 1.0)),
                              MF("b", "lt", (0.5, 1.0))))
    rules = (
        Rule((0, 0), ((0.125, 1.0, 0.0),)),
        Rule((0, 2), ((0.0, -1.0, 1.0),), connective="or", weight=0.5),
        Rule((1, 1), ((-0.25, 0.0, 0.5),), negated=(False, True)),
        Rule((1, None), ((0.0, 0.5, -0.25),), weight=0.75),
        Rule((None, 1), ((0.0, 0.0, 0.25),)),
    )
    return FuzzySystem(n=n, t=4, inputs=(x, y), outputs=(Output("z", -1.5, 1.5),), rules=rules,
                       name="or")


SYSTEMS = {
    "1d-n8": lambda: sys_1d(8),
    "1d-n12": lambda: sys_1d(12),
    "3in-prod-n8": lambda: sys_3in(8, "prod"),
    "3in-min-n10": lambda: sys_3in(10, "min"),
    "4in-wtsum-n6": lambda: sys_4in_wtsum(6),
    "4in-wtsum-n9": lambda: sys_4in_wtsum(9),
    "or-n10": lambda: sys_or(10),
    "or-n16": lambda: sys_or(16),
}


def plan_of(system, **kw):
    """The plan of a system that must plan without any warning (its constants are exact)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return make_general_plan(system, **kw)


# -- helpers --------------------------------------------------------------------------------

def sample_box(system, count, rng):
    """Physical inputs: uniform in the declared box, plus every corner and the midpoints."""
    lo = np.array([i.lo for i in system.inputs])
    hi = np.array([i.hi for i in system.inputs])
    x = lo + (hi - lo) * rng.random((count, system.k))
    corners = np.array(np.meshgrid(*[(a, (a + b) / 2, b) for a, b in zip(lo, hi)],
                                   indexing="ij")).reshape(system.k, -1).T
    return np.concatenate([x, corners])


def rounded_inputs(plan, x):
    """Raw inputs for physical x (clamped to the declared ranges) and their physical values."""
    raw = np.stack([ip.scale.to_raw(np.clip(x[:, i], ip.lo, ip.hi), plan.n)
                    for i, ip in enumerate(plan.inputs)], axis=1)
    phys = np.stack([ip.scale.to_phys(raw[:, i], plan.n) for i, ip in enumerate(plan.inputs)],
                    axis=1)
    return raw, phys


def in_output_units(plan, y):
    """Physical outputs (samples, outputs) in units of each output's LSB (float)."""
    return np.stack([(y[:, o] - op.scale.center) / op.scale.scale * 2.0**plan.n
                     for o, op in enumerate(plan.outputs)], axis=1)


def max_lsb(system, plan, x):
    """Largest |golden - float64| in output LSBs at the rounded inputs, per output."""
    raw, phys = rounded_inputs(plan, x)
    vd = evaluate(plan, raw)["vd"]
    ref = in_output_units(plan, evaluate_float(system, phys))
    return np.abs(ref - vd).max(axis=0)


def mse_ratios(system, plan, x):
    """Per output: MSE(golden vs float64 at the exact x) / MSE(ideal quantiser vs the same)."""
    raw, phys = rounded_inputs(plan, x)
    exact = evaluate_float(system, np.clip(x, [i.lo for i in system.inputs],
                                           [i.hi for i in system.inputs]))
    vd = evaluate(plan, raw)["vd"]
    ideal = np.clip(np.floor(in_output_units(plan, evaluate_float(system, phys)) + 0.5),
                    -2**plan.n, 2**plan.n - 1)
    out = []
    for o, op in enumerate(plan.outputs):
        g = op.scale.to_phys(vd[:, o], plan.n)
        i = op.scale.to_phys(ideal[:, o].astype(np.int64), plan.n)
        e_g = np.mean((exact[:, o] - g) ** 2)
        e_i = np.mean((exact[:, o] - i) ** 2)
        out.append(e_g / e_i)
    return np.array(out)


def ideal_mismatches(n, t, raw):
    """Samples where the v2 path (fixed divider) and the ideal quantiser
    (golden.general.reference.ideal_quantiser, exact rationals) differ on the paper's
    controller."""
    from golden.general.reference import ideal_quantiser

    spec, system = paper_system(n, t)
    plan = plan_of(system)
    v2 = evaluate(plan, raw)["vd"][:, 0]
    return int(np.count_nonzero(ideal_quantiser(spec.system, raw)[:, 0] != v2))


def full_grid(n, k=2):
    g = np.arange(-(1 << n), 1 << n, dtype=np.int64)
    return np.array(np.meshgrid(*([g] * k), indexing="ij")).reshape(k, -1).T


# -- (a) the paper's controller: v2 == the ideal quantiser ----------------------------------------

def test_paper_v2_is_the_ideal_quantiser_full_grid_n6():
    raw = full_grid(6)
    assert raw.shape == (1 << 14, 2)
    assert ideal_mismatches(6, 4, raw) == 0


@pytest.mark.parametrize("t", [4, 10])
def test_paper_v2_is_the_ideal_quantiser_random_n16(t):
    raw = np.random.default_rng(RNG_SEED).integers(-(1 << 16), 1 << 16, size=(20000, 2))
    # and every pair of values next to the breakpoints (multiples of 2^(N-2)) and the ends
    near = np.unique(np.clip(np.add.outer(np.arange(-4, 5) << 14, [-1, 0, 1]).ravel(),
                             -(1 << 16), (1 << 16) - 1))
    raw = np.concatenate([raw, np.array(np.meshgrid(near, near)).reshape(2, -1).T])
    assert ideal_mismatches(16, t, raw) == 0


def test_paper_plan_constants_by_hand():
    """The paper's controller at N = 8, T = 4, worked out from docs/numerics.md: no guard bits
    (M = cf = N), A = B = 1/16 -> Aq = 16, C = (c_l + c_k)/2 with c_j = (j - 3)/4 -> Cq =
    32 (l + k - 6), zf = N + 4; MF j has its centre at 4 (j - 3) units 2^-T and ramps of
    width 4: F = 8, g = F - T + 2 bitlen(4) + 1 = 11, k = 2^(M + T - F + g) / 4 = 8192."""
    _, system = paper_system(8, 4)
    plan = plan_of(system)
    assert (plan.m, plan.cf, plan.so, plan.f) == (8, 8, 8, 8)
    assert plan.inputs[0].scale == plan.inputs[1].scale == Scale(0.0, 1.0)
    assert plan.outputs[0].scale == Scale(0.0, 1.0)
    assert plan.outputs[0].zf == 12 and plan.outputs[0].mid == 0
    for g, term in enumerate(plan.outputs[0].terms):
        l, k = divmod(g, 7)
        assert term.aq == (16, 16) and term.cq == 32 * (l + k - 6)
    for i in (0, 1):
        for j, mf in enumerate(plan.inputs[i].mfs):
            c = 4 * (j - 3)
            want = {0: [("fall", c, c + 4)], 6: [("rise", c - 4, c)]}.get(
                j, [("rise", c - 4, c), ("fall", c, c + 4)])
            assert [(r.direction, r.lo, r.hi, r.k, r.g) for r in mf.sides] == \
                [w + (8192, 11) for w in want], (i, j)


# -- (b), (c) accuracy against float64 ------------------------------------------------------

@pytest.mark.parametrize("name", list(SYSTEMS))
def test_golden_within_one_lsb_of_float(name):
    system = SYSTEMS[name]()
    plan = plan_of(system)
    rng = np.random.default_rng(RNG_SEED)
    worst = max_lsb(system, plan, sample_box(system, 20000, rng))
    assert np.all(worst <= 1.0), (name, worst)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_mse_within_ideal_quantiser(name):
    system = SYSTEMS[name]()
    plan = plan_of(system)
    ratios = mse_ratios(system, plan, sample_box(system, 20000,
                                                 np.random.default_rng(RNG_SEED + 1)))
    assert np.all(ratios <= 1.05), (name, ratios)


def test_1d_every_input_within_one_lsb():
    system = sys_1d(10)
    plan = plan_of(system)
    raw = np.arange(-(1 << 10), 1 << 10).reshape(-1, 1)
    x = plan.inputs[0].scale.to_phys(raw[:, 0], 10).reshape(-1, 1)
    vd = evaluate(plan, raw)["vd"]
    ref = in_output_units(plan, evaluate_float(system, x))
    assert np.abs(ref - vd).max() <= 1.0
    # the min t-norm with exact ramps and coefficients is the ideal quantiser, sample by sample
    assert np.array_equal(vd[:, 0], np.floor(ref[:, 0] + 0.5).astype(np.int64))


def test_systems_exercise_their_features():
    """Each feature the accuracy tests claim to cover is really there (and reached)."""
    p3 = plan_of(sys_3in(8))
    assert p3.k == 3 and p3.tnorm == "prod" and not p3.inputs[2].mfs
    assert any(isinstance(s, StepPlan) for mf in p3.inputs[1].mfs for s in mf.sides)
    assert {r.op for r in p3.rules} == {"prod", "max"}
    assert any(r.weight_q is not None for r in p3.rules)
    assert any(neg for r in p3.rules for _, _, neg in r.antecedents)
    # ramps of power-of-two width: M = N; strengths exact (docs/numerics.md §3): the widest is
    # rule 3's t_1·t_2 (2M bits) times W = 1 for w = 0.5 (Mw = 1): So = 2·8 + 1
    assert p3.m == p3.n == 8 and p3.so == 17
    assert [(r.s_frac, r.w_bits, r.shift) for r in p3.rules] == [
        (16, None, 1), (16, None, 1), (16, 1, 0), (8, 2, 7), (16, None, 1), (8, None, 9),
        (8, None, 9), (8, 2, 7)]
    assert any(a != 0 for t in p3.outputs[0].terms for a in t.aq[2:])   # u in consequents
    p4 = plan_of(sys_4in_wtsum(6))
    assert p4.k == 4 and p4.defuzz == "wtsum" and len(p4.outputs) == 2 and not p4.den_shared
    assert p4.outputs[0].rules == (0, 1, 2, 4) and p4.outputs[1].rules == (0, 1, 3, 4)
    assert all(op.d != 0 for op in p4.outputs)
    raw = np.zeros((1, 4), dtype=np.int64)     # a = 0: in the gap, no rule fires
    tr = evaluate(p4, raw, trace=True)
    assert np.all(tr["den"] == 0)
    assert tr["vd"][0].tolist() == [op.mid for op in p4.outputs]
    assert plan_of(sys_1d()).k == 1
    assert plan_of(sys_or()).rules[1].op == "max"


def test_intermediates_inside_their_formats():
    """Every traced stage lies in the range the plan gives it, at the corners of the FULL raw
    input box (not only the declared one) and at random raw inputs."""
    rng = np.random.default_rng(RNG_SEED + 2)
    for name, make in SYSTEMS.items():
        system = make()
        plan = plan_of(system)
        lo, hi = plan.x.min_int, plan.x.max_int
        corners = np.array(np.meshgrid(*([(lo, 0, hi)] * plan.k), indexing="ij")) \
            .reshape(plan.k, -1).T
        raw = np.concatenate([corners, rng.integers(lo, hi + 1, size=(5000, plan.k))])
        tr = evaluate(plan, raw, trace=True)
        smax = [1 << rp.s_frac for rp in plan.rules]       # s exact at s_frac bits
        assert np.all((tr["s"] >= 0) & (tr["s"] <= smax)), name
        assert np.all((tr["o"] >= 0) & (tr["o"] <= [r.o_max for r in plan.rules])), name
        for o, op in enumerate(plan.outputs):
            z = tr["z"][o]
            for j, term in enumerate(op.terms):
                assert np.all((z[:, j] >= term.z_min) & (z[:, j] <= term.z_max)), name
                assert term.z.holds(int(z[:, j].min())) and term.z.holds(int(z[:, j].max()))
            num = tr["num"][:, o].astype(object)
            assert op.num.holds(int(num.min())) and op.num.holds(int(num.max())), name
            assert op.den.holds(int(tr["den"][:, o].max())), name
            assert np.all(tr["den"][:, o] == tr["o"][:, list(op.rules)].sum(axis=1))


# -- (d) hand-computed values ---------------------------------------------------------------

def hand_h1():
    """N = 4, T = 2. x in [-1, 1] (c = 0, s = 1); A = rt(-0.5, 0), B = lt(-0.5, 0);
    r0: A -> -0.75, r1: B -> 0.5 x - 0.5; output declared [-0.75, 0.75].

    Output range: hull of [-0.75, 0.75] and the rules' [-0.75, -0.75], [-1, 0] = [-1, 0.75];
    h = 0.875, e = 0, s = 1; c in [0.75 - 1, -1 + 1] = [-0.25, 0]: 0; 0.75 <= 1 - 1/16: fits.
    Ramps of width 0.5 = 8 input LSBs: exact at M = N = 4; mu_A = sat(-2X, 0, 16),
    mu_B = sat(2X + 16, 0, 16).
    A' = 0, 0.5; C' = -0.75, -0.5; cf = 4: Aq = 0, 8; Cq = -12, -8.
    tz = min(cf = 4, tz(8) = 3, tz(-12) + N = 6, tz(-8) + N = 7) = 3: zf = 5, z_shift = 3;
    Z0 = rhu(-12·16, 3) = -24; Z1 = rhu(8X - 128, 3) = X - 16.
    VD = rhu(NUM·2^4 / (DEN·2^5)) = rhu(NUM / (2 DEN)).
    """
    system = FuzzySystem(
        n=4, t=2, inputs=(Input("x", -1.0, 1.0, (MF("A", "rt", (-0.5, 0.0)),
                                                   MF("B", "lt", (-0.5, 0.0)))),),
        outputs=(Output("y", -0.75, 0.75),),
        rules=(Rule((0,), ((0.0, -0.75),)), Rule((1,), ((0.5, -0.5),))))
    cases = {}
    # X = 3: mu_A = 0, mu_B = 16; NUM = 16·(3 - 16) = -208, DEN = 16;
    # -208 / 32 = -6.5: half up (towards +inf) gives -6
    cases[3] = math.floor(Fraction(-208, 32) + Fraction(1, 2))
    # X = -3: mu_A = 6, mu_B = 10; NUM = 6·(-24) + 10·(-19) = -334; -334/32 = -10.4375 -> -10
    cases[-3] = math.floor(Fraction(6 * -24 + 10 * -19, 32) + Fraction(1, 2))
    # X = -16: mu_A = 16 (saturated), mu_B = 0; NUM = 16·(-24); -12 (y = -0.75 exactly)
    cases[-16] = -12
    # X = 15: mu_B = 16, Z1 = -1; -16/32 = -0.5 -> 0
    cases[15] = 0
    assert cases[3] == -6 and cases[-3] == -10
    return system, {(x,): (v,) for x, v in cases.items()}


def hand_h2():
    """N = 4, T = 2. a, b in [-1, 1]; P = lt(-1, 1) on a, Q = lt(-1, 1) on b;
    r0: P and Q (prod), weight 0.5 -> 0.5; r1: not P -> -0.5; output [-0.5, 0.5] (c 0, s 1).

    Ramps of width 2 = 32 input LSBs: exact at M = N + 1 = 5, mu = X + 16 (units 2^-5).
    Strengths exact (docs/numerics.md §3): r0's t_1·t_2 at 2M = 10 bits, times W = 1 for
    w = 0.5 = 1·2^-1 (Mw = 1): 11 bits; r1's 2^M - mu at 5 bits. So = 11; shifts 0 and 6.
    At a = 3, b = -5: mu_P = 19, mu_Q = 11; s0 = 209 (units 2^-10), O0 = 209 (2^-11);
    s1 = 32 - 19 = 13 (2^-5), O1 = 13·2^6 = 832.
    C' = 0.5, -0.5; cf = 4: Cq = 8, -8; tz = min(4, 3 + 4) = 4: zf = 4, Z = 8, -8.
    NUM = 209·8 - 832·8 = -4984, DEN = 1041; VD = rhu(-4984·16 / (1041·16)) = rhu(-4.79) = -5
    (float64: (0.59375·0.34375·0.5·0.5 - 0.40625·0.5) / (0.10205 + 0.40625) = -0.2991,
    -4.79 LSB).
    """
    mf = lambda name: MF(name, "lt", (-1.0, 1.0))
    system = FuzzySystem(
        n=4, t=2, inputs=(Input("a", -1.0, 1.0, (mf("P"),)), Input("b", -1.0, 1.0, (mf("Q"),))),
        outputs=(Output("y", -0.5, 0.5),),
        rules=(Rule((0, 0), ((0.0, 0.0, 0.5),), weight=0.5),
               Rule((0, None), ((0.0, 0.0, -0.5),), negated=(True, False))),
        tnorm="prod")
    s0 = 19 * 11
    o0 = s0 * 1
    s1 = 32 - 19
    o1 = s1 << 6
    num, den = o0 * 8 + o1 * -8, o0 + o1
    vd = math.floor(Fraction(num * 16, den * 16) + Fraction(1, 2))
    assert (s0, o0, o1, num, den, vd) == (209, 209, 832, -4984, 1041, -5)
    # a = -15, b = -14: mu_P = 1, mu_Q = 2; s0 = O0 = 2 (the old rounded product gave 0 here);
    # s1 = 31, O1 = 31·64 = 1984; NUM = 16 - 15872 = -15856, DEN = 1986; -7.98 -> -8
    return system, {(3, -5): {"vd": (vd,), "s": (s0, s1), "o": (o0, o1), "num": (num,),
                              "den": (den,)},
                    (-15, -14): {"vd": (-8,), "s": (2, 31), "o": (2, 1984),
                                 "num": (-15856,), "den": (1986,)}}


def hand_h3():
    """N = 4, T = 2, wtsum. x in [-1, 1]; A = rt(-1, -0.5), B = lt(0.5, 1) (gap between);
    r0: A -> 0.25, r1: B -> 2; output declared [0, 2].

    Output interval (wtsum): [0, 0.25] + [0, 2] = [0, 2.25]; hull [0, 2.25]; h = 1.125, e = 1,
    s = 2; c in [0.25, 2], multiples of 2: c = 2; 2.25 <= 2 + 2·15/16: fits.
    D = 2·16/2 = 16; MID = rhu((1 - 2)/2·16) = -8.
    C' = 0.25/2 = 0.125, 2/2 = 1; cf = 4: Cq = 2, 16; zf = 4, z_shift = 4: Z = 2, 16.
    mu_A = sat(2(-8 - X), 0, 16), mu_B = sat(2(X - 8), 0, 16); M = N = 4.
    VD = rhu(NUM, M + zf - N = 4) - D.
    """
    system = FuzzySystem(
        n=4, t=2, inputs=(Input("x", -1.0, 1.0, (MF("A", "rt", (-1.0, -0.5)),
                                                   MF("B", "lt", (0.5, 1.0)))),),
        outputs=(Output("y", 0.0, 2.0),),
        rules=(Rule((0,), ((0.0, 0.25),)), Rule((1,), ((0.0, 2.0),))), defuzz="wtsum")
    rhu4 = lambda v: (v + 8) >> 4
    cases = {
        (-10,): {"vd": (rhu4(4 * 2) - 16,), "num": (8,)},   # mu_A = 4: 8/16 = 0.5 -> 1: -15
        (-16,): {"vd": (rhu4(16 * 2) - 16,)},     # mu_A = 16: -14 (y = 2 - 1.75 = 0.25)
        (0,): {"vd": (-8,), "den": (0,)},          # no rule fires: MID (y = 1)
        (15,): {"vd": (rhu4(14 * 16) - 16,)},     # mu_B = 14: -2 (y = 1.75)
    }
    assert [c["vd"][0] for c in cases.values()] == [-15, -14, -8, -2]
    return system, cases


def hand_h4():
    """N = 4, T = 2. A box trap(-0.5, -0.5, 0.25, 0.25): two vertical edges, P = (-2, -2, 1,
    1); with F = 4, rise: X >= -8, fall: X <= 4 (MATLAB: 1 on [-0.5, 0.25]).
    r0: box -> 0.5, r1: not box -> -0.5; output [-0.5, 0.5] (c 0, s 1); Cq = ±8, zf = 4.
    Inside: VD = rhu(16·8·16 / (16·16)) = 8; outside -8."""
    system = FuzzySystem(
        n=4, t=2, inputs=(Input("x", -1.0, 1.0, (MF("box", "trap", (-0.5, -0.5, 0.25, 0.25)),)),),
        outputs=(Output("y", -0.5, 0.5),),
        rules=(Rule((0,), ((0.0, 0.5),)), Rule((0,), ((0.0, -0.5),), negated=(True,))))
    return system, {(-9,): (-8,), (-8,): (8,), (0,): (8,), (4,): (8,), (5,): (-8,)}


HAND = {"h1": hand_h1, "h2": hand_h2, "h3": hand_h3, "h4": hand_h4}


def hand_failures(name):
    """(inputs, stage, expected, got) of every hand value the model gets wrong; a case is
    either the tuple of the outputs or a dict of traced stages (per-sample rows)."""
    system, cases = HAND[name]()
    plan = plan_of(system)
    raw = np.array(list(cases), dtype=np.int64)
    tr = evaluate(plan, raw, trace=True)
    bad = []
    for j, (x, want) in enumerate(cases.items()):
        want = want if isinstance(want, dict) else {"vd": want}
        for key, value in want.items():
            got = tuple(int(v) for v in np.asarray(tr[key])[j].tolist())
            if got != tuple(value):
                bad.append((x, key, value, got))
    return bad


@pytest.mark.parametrize("name", list(HAND))
def test_hand_values(name):
    assert hand_failures(name) == []


def test_hand_plan_constants():
    """The constants worked out in the hand cases' docstrings."""
    p1 = plan_of(hand_h1()[0])
    assert p1.outputs[0].scale == Scale(0.0, 1.0) and p1.m == 4 and p1.cf == 4
    assert [(t.aq, t.cq) for t in p1.outputs[0].terms] == [((0,), -12), ((8,), -8)]
    assert (p1.outputs[0].zf, p1.outputs[0].z_shift) == (5, 3)
    p2 = plan_of(hand_h2()[0])
    assert (p2.m, p2.so) == (5, 11)
    assert p2.rules[0].weight_q == 1 and p2.rules[0].w_bits == 1 and p2.rules[1].weight_q is None
    assert [(r.s_frac, r.shift, r.o_max) for r in p2.rules] == [(10, 0, 1024), (5, 6, 2048)]
    assert (p2.outputs[0].num.frac_bits, p2.outputs[0].den.frac_bits) == (15, 11)
    assert p2.rules[0].op == "prod" and p2.rules[1].antecedents == ((0, 0, True),)
    p3 = plan_of(hand_h3()[0])
    op = p3.outputs[0]
    assert op.scale == Scale(2.0, 2.0) and (op.d, op.mid, op.wtsum_shift) == (16, -8, 4)
    assert [t.cq for t in op.terms] == [2, 16] and op.zf == 4
    p4 = plan_of(hand_h4()[0])
    assert p4.inputs[0].mfs[0].points == (-2, -2, 1, 1)
    assert all(isinstance(s, StepPlan) for s in p4.inputs[0].mfs[0].sides)


def test_hand_values_agree_with_float():
    """The hand systems are within 1 LSB of float64 too (so the hand values are MATLAB's)."""
    for make in HAND.values():
        system, cases = make()
        plan = plan_of(system)
        raw = np.array(list(cases), dtype=np.int64)
        x = np.stack([ip.scale.to_phys(raw[:, i], plan.n) for i, ip in enumerate(plan.inputs)],
                     axis=1)
        ref = in_output_units(plan, evaluate_float(system, x))
        want = np.array([c["vd"] if isinstance(c, dict) else c for c in cases.values()])
        assert np.abs(ref - want).max() <= 1.0


# -- scaling ----------------------------------------------------------------------------------

@pytest.mark.parametrize("lo, hi, want", [
    (-1.0, 1.0, (0.0, 1.0)),     # e = 0; c in [0, 0]
    (0.0, 1.0, (0.5, 0.5)),      # e = -1; c in [0.5, 0.5]
    (0.0, 30.0, (16.0, 16.0)),   # e = 4; c in [14, 16]: the multiple of 16
    (0.0, 100.0, (64.0, 64.0)),  # e = 6; c in [36, 64]: 64
    (-10.0, 10.0, (0.0, 16.0)),  # e = 4; c in [-6, 6]: 0
    (3.0, 7.0, (5.0, 2.0)),      # e = 1; c in [5, 5]
    (-0.75, 2.5, (1.0, 2.0)),    # e = 1 (h = 1.625); c in [0.5, 1.25]: 1 (2^0)
    (0.0, 3.0, (2.0, 2.0)),      # e = 1; c in [1, 2]: 2 is a multiple of 2^1
    (1.0, 2.0, (1.5, 0.5)),      # e = -1; c in [1.5, 1.5]
])
def test_input_scale_rule(lo, hi, want):
    assert input_scale(Input("x", lo, hi), 8) == Scale(*want)


def test_input_scale_overrides():
    assert input_scale(Input("x", 0.0, 1.0, center=0.25), 8) == Scale(0.25, 1.0)
    assert input_scale(Input("x", 0.0, 1.0, scale=2.0), 8) == Scale(0.0, 2.0)
    assert input_scale(Input("x", 0.0, 1.0, center=0.5, scale=0.5), 8) == Scale(0.5, 0.5)
    with pytest.raises(ValueError, match="power of two"):
        input_scale(Input("x", 0.0, 1.0, scale=0.75), 8)
    with pytest.raises(ValueError, match=r"must lie in \[center - scale"):
        input_scale(Input("x", 0.0, 1.0, center=0.0, scale=0.5), 8)
    with pytest.raises(ValueError, match="cannot hold"):
        input_scale(Input("x", 0.0, 1.0, scale=0.25), 8)


def test_output_scales_hand():
    inp = (Input("a", 0.0, 1.0), Input("b", -1.0, 1.0))
    system = FuzzySystem(n=8, t=4, inputs=inp,
                         outputs=(Output("y", 0.0, 1.0), Output("z", -1.0, 1.0),
                                  Output("w", 0.0, 1.0)),
                         rules=(Rule((None, None), ((0.5, 2.0, 0.25), (1.0, 1.0, 0.0), None)),
                                Rule((None, None), (None, (0.0, 0.0, 3.0), None))))
    # y: consequent 0.25 + 0.5 a + 2 b over the box: [-1.75, 2.75]; h = 2.25, e = 2, s = 4;
    #    c in [-1.25, 2.25], multiples of 4: 0
    # z: hull of [-1, 1], [-1, 2] and [3, 3]: [-1, 3]; e = 1: c in [1, 1], 3 > 1 + 2·255/256:
    #    e = 2, c in [-1, 3]: 0
    # w: no rule, only the declared [0, 1], which fits as an input's: e = -1, c = 0.5
    assert output_scales(system) == (Scale(0.0, 4.0), Scale(0.0, 4.0), Scale(0.5, 0.5))
    # a rule that can produce 1 makes the fit strict: e = -1 fails 1 <= 0.5 + 0.5·255/256;
    # e = 0: c in [0, 1], 0 and 1 equally near 0.5, the lower: 0, and 1 > 1 - 1/256; e = 1:
    # c in [-1, 2], multiples of 2: 0
    one = dataclasses.replace(system, rules=system.rules + (
        Rule((None, None), (None, None, (0.0, 0.0, 1.0))),))
    assert output_scales(one)[2] == Scale(0.0, 2.0)
    # the paper's output: declared [-1, 1], consequents within [-0.875, 0.875]: the v1 scale
    assert output_scales(paper_system(8, 4)[1]) == (Scale(0.0, 1.0),)
    ws = dataclasses.replace(system, defuzz="wtsum", outputs=system.outputs[:2],
                             rules=tuple(dataclasses.replace(r, consequents=r.consequents[:2],
                                                             weight=0.5)
                                         for r in system.rules))
    # wtsum, weights 0.5: y = [0.5·-1.75, 0.5·2.75] = [-0.875, 1.375] hulled with [0, 1]:
    #   h = 1.125, e = 1, s = 2, c in [-0.625, 1.125], multiples of 2: 0
    # z: [min(0, 0.5·-1), 0.5·2] + [0, 1.5] = [-0.5, 2.5] hulled with [-1, 1]: [-1, 2.5];
    #   h = 1.75, e = 1, c in [0.5, 1]: no multiple of 2, 1 is one of 2^0: c = 1;
    #   2.5 <= 1 + 2·255/256
    assert output_scales(ws) == (Scale(0.0, 2.0), Scale(1.0, 2.0))


def test_to_raw_exact_and_saturating():
    sc = Scale(2.0, 2.0)
    # (x - 2)/2·16: ties go up, also below the centre
    x = np.array([2.0, 2.0625, 2.0 + 2 * 2.5 / 16, 2.0 - 2 * 2.5 / 16, 2.0 - 2 * 0.5 / 16,
                  4.0, 100.0, -3.0, 0.0, 2.0 + 2 * (15.5 - 1e-12) / 16])
    assert sc.to_raw(x, 4).tolist() == [0, 1, 3, -2, 0, 15, 15, -16, -16, 15]
    rng = np.random.default_rng(RNG_SEED + 3)
    for sc, n in ((Scale(0.375, 0.5), 6), (Scale(-3.0, 4.0), 16), (Scale(1e6, 0.5), 10)):
        xs = np.concatenate([sc.center + sc.scale * rng.uniform(-1.5, 1.5, 2000),
                             sc.center + sc.scale * (np.arange(-70, 70) + 0.5) / 2**n])
        want = [min(max(math.floor((Fraction(v) - Fraction(sc.center)) / Fraction(sc.scale)
                                   * 2**n + Fraction(1, 2)), -2**n), 2**n - 1) for v in xs]
        assert sc.to_raw(xs, n).tolist() == want
        raw = np.arange(-2**n, 2**n, 97)
        assert np.array_equal(sc.to_raw(sc.to_phys(raw, n), n), raw)
    with pytest.raises(ValueError, match="power of two"):
        Scale(0.0, 3.0)
    with pytest.raises(ValueError, match="finite"):
        Scale(0.0, 1.0).to_raw([np.nan], 8)


# -- plan: errors and warnings --------------------------------------------------------------

def one_input(mfs, *, n=8, t=4, weight=1.0, cons=(0.0, 0.5), lo=-1.0, hi=1.0):
    return FuzzySystem(n=n, t=t, inputs=(Input("x", lo, hi, mfs),),
                       outputs=(Output("y", -1.0, 1.0),),
                       rules=(Rule((0,), (cons,), weight=weight),))


def test_breakpoint_off_grid_is_an_error_naming_it():
    system = one_input((MF("bad", "tri", (-0.5, 0.03125, 0.5)),), t=4)
    with pytest.raises(ValueError, match=r"input 'x', MF 'bad': point 0\.03125 .* T = 4; "
                                         r"it needs T = 5"):
        make_general_plan(system)
    with pytest.warns(SpecWarning, match=r"largest change is 0\.03125"):
        plan = make_general_plan(system, round_breakpoints=True)
    assert plan.inputs[0].mfs[0].points == (-8, 1, 8)     # 0.5 half up
    # rounding that merges a shoulder's points leaves a step
    merged = one_input((MF("s", "lt", (0.0, 0.01)),), t=2)
    with pytest.warns(SpecWarning, match="rounded"):
        plan = make_general_plan(merged, round_breakpoints=True)
    assert isinstance(plan.inputs[0].mfs[0].sides[0], StepPlan)


def test_breakpoint_outside_format_is_an_error():
    with pytest.raises(ValueError, match=r"outside the breakpoint format \[s5\.2\]"):
        make_general_plan(one_input((MF("far", "lt", (0.0, 5.0)),), t=2))


def test_weight_and_coefficient_warnings():
    with pytest.warns(SpecWarning, match=r"weight\(s\) .* largest error"):
        plan = make_general_plan(one_input((MF("a", "lt", (-1.0, 1.0)),), weight=0.3))
    # ramp width 2: M = N + 1; 0.3 is not dyadic at N + 4 bits: W rounded there, So = M + N + 4
    rp = plan.rules[0]
    assert plan.m == plan.n + 1 and rp.w_bits == plan.n + 4
    assert rp.weight_q == round(0.3 * 2**(plan.n + 4)) and plan.so == plan.m + plan.n + 4
    with pytest.warns(SpecWarning, match=r"output 'y'.* more than N \+ 6 .* largest error"):
        plan = make_general_plan(one_input((MF("a", "lt", (-1.0, 1.0)),), cons=(0.1, 0.0)))
    assert plan.cf == plan.n + 6 and plan.outputs[0].error > 0
    with pytest.warns(SpecWarning, match=r"more than N \+ 0"):
        plan = make_general_plan(one_input((MF("a", "lt", (-1.0, 1.0)),),
                                           cons=(2.0**-10, 0.0)), coef_guard_bits=0)
    assert plan.cf == plan.n


def test_guard_bits_for_weights():
    """A dyadic weight keeps M (the ramps') and adds its bits to So: s·w exact."""
    plan = plan_of(one_input((MF("a", "lt", (-1.0, 1.0)),), weight=0.25))
    assert plan.m == plan.n + 1           # ramp width 2: N + 1
    assert plan.so == plan.m + 2 and plan.rules[0].weight_q == 1   # w = 1·2^-2: two more
    plan = plan_of(one_input((MF("a", "lt", (-1.0, 1.0)),), weight=0.75), mu_guard_bits=0)
    assert plan.m == plan.n and plan.so == plan.n + 2 and plan.rules[0].weight_q == 3


def sys_smooth(n):
    """k = 1, min: three Gaussians between a z- and an s-shaped shoulder (tables)."""
    x = Input("x", -2.0, 2.0, (MF("n", "gauss", (0.5, -1.0)), MF("z", "gauss", (0.5, 0.0)),
                               MF("p", "gauss", (0.5, 1.0)), MF("l", "z", (-2.0, -1.0)),
                               MF("h", "s", (1.0, 2.0))))
    rules = (Rule((0,), ((0.5, -0.5),)), Rule((1,), ((-0.25, 0.0),)),
             Rule((2,), ((0.25, 0.5),)), Rule((3,), ((0.0, -1.0),)), Rule((4,), ((0.0, 1.0),)))
    return FuzzySystem(n=n, t=4, inputs=(x,), outputs=(Output("o", -1.5, 1.5),), rules=rules)


@pytest.mark.parametrize("n", [6, 12])
def test_smooth_tables_take_the_guard_bits(n):
    """Smooth MFs are tables (golden.general.smooth) with M = N + G_mu: within 1 LSB of
    float64 and 1.05 x the ideal quantiser on a well-covered input (measured: 0.55 / 0.64 LSB,
    1.006 / 1.023)."""
    system = sys_smooth(n)
    plan = plan_of(system)
    assert plan.m == n + 4
    assert all(mf.table is not None and mf.table.m == plan.m for mf in plan.inputs[0].mfs)
    x = sample_box(system, 20000, np.random.default_rng(RNG_SEED))
    assert max_lsb(system, plan, x).max() <= 1.0
    assert mse_ratios(system, plan, x).max() <= 1.05


def test_python_int_fallback_equals_int64(monkeypatch):
    """With every intermediate forced onto exact Python integers the results are the same."""
    rng = np.random.default_rng(RNG_SEED + 4)
    cases = []
    for name in ("3in-prod-n8", "4in-wtsum-n6", "or-n16"):
        system = SYSTEMS[name]()
        plan = plan_of(system)
        raw = rng.integers(plan.x.min_int, plan.x.max_int + 1, size=(3000, plan.k))
        cases.append((plan, raw, evaluate(plan, raw, trace=True)))
    monkeypatch.setattr(gmodel, "INT64_BITS", 0)
    for plan, raw, want in cases:
        got = evaluate(plan, raw, trace=True)
        assert got["num"].dtype == object
        for key in ("vd", "num", "den", "s", "o"):
            assert np.array_equal(got[key].astype(object), want[key].astype(object)), key
        for zg, zw in zip(got["z"], want["z"]):
            assert np.array_equal(zg.astype(object), zw.astype(object))


def test_wide_system_beyond_int64():
    """A system whose sums need more than 63 bits (N = 20, non-dyadic coefficients, an input
    whose scale 2^10 is far wider than its range, so Z over the full raw box is wide)
    evaluates exactly: equal to a scalar Python-integer evaluation of the contract."""
    mfs = tuple(MF(f"m{j}", "tri", (-1.0 + j / 8, -1.0 + (j + 1) / 8, -1.0 + (j + 2) / 8))
                for j in range(15))
    ins = (Input("a", -1.0, 1.0, mfs), Input("b", -1.0, 1.0, mfs[:5]),
           Input("c", -1.0, 1.0, scale=1024.0))
    rules = tuple(Rule((i, j, None), ((0.1 * (i - 7), 0.3, -0.2, 0.01 * i * j - 0.4),))
                  for i in range(15) for j in range(5))
    system = FuzzySystem(n=20, t=6, inputs=ins, outputs=(Output("y", -3.0, 3.0),),
                         rules=rules, tnorm="prod")
    with pytest.warns(SpecWarning, match="consequent coefficients"):
        plan = make_general_plan(system)
    op = plan.outputs[0]
    assert op.num.width > 63
    rng = np.random.default_rng(RNG_SEED + 5)
    raw = np.concatenate([rng.integers(-(1 << 20), 1 << 20, size=(40, 3)),
                          np.array([[-(1 << 20) + 1, -(1 << 20) + 1, -(1 << 20) + 1]])])
    got = evaluate(plan, raw)["vd"][:, 0]
    m, n = plan.m, plan.n

    def rhu(v, s):
        return (v + (1 << (s - 1))) >> s if s else v

    def mu(mf, x):                      # min of the two ramps: the v1 formulas, scalar
        out = 1 << m
        for sp in mf.sides:
            d = (sp.hi << (plan.f - plan.t)) - (x << (plan.f - n)) if sp.direction == "fall" \
                else (x << (plan.f - n)) - (sp.lo << (plan.f - plan.t))
            out = min(out, min(max(rhu(d * sp.k, sp.g), 0), 1 << m))
        return out

    for row, vd in zip(raw.tolist(), got.tolist()):
        num = den = 0
        for rp, tm in zip(plan.rules, op.terms):
            degs = [mu(plan.inputs[i].mfs[j], row[i]) for i, j, _ in rp.antecedents]
            s = math.prod(degs)            # exact at 2M bits, So = 2M (no weights)
            o = s << (plan.so - len(degs) * m)
            z = rhu(sum(a * x for a, x in zip(tm.aq, row)) + (tm.cq << n), op.z_shift)
            num += o * z
            den += o
        want = op.mid if den == 0 else min(max(
            (2 * num * (1 << n) + den * (1 << op.zf)) // (2 * den * (1 << op.zf)),
            -(1 << n)), (1 << n) - 1)
        assert vd == want


def test_bad_raw_inputs():
    plan = plan_of(sys_1d(8))
    with pytest.raises(ValueError, match=r"\[-256, 255\]"):
        evaluate(plan, np.array([[256]]))
    with pytest.raises(ValueError, match="shape"):
        evaluate(plan, np.zeros((3, 2), dtype=np.int64))
    assert evaluate(plan, np.zeros((0, 1), dtype=np.int64))["vd"].shape == (0, 1)


# -- (e) the checks fail on a perturbed model or plan ----------------------------------------

def _rhu_half_down(v, s):
    return (v + (1 << (s - 1)) - 1) >> s if s > 0 else v


def test_perturbed_tie_rounding_is_caught(monkeypatch):
    """Half down instead of half up: the tie of the hand case of wtsum is caught; the product
    and the weight (h2) round nothing any more (docs/numerics.md §3), so nothing changes there."""
    monkeypatch.setattr(gmodel, "rhu", _rhu_half_down)
    assert hand_failures("h2") == []
    assert [x for x, key, _, _ in hand_failures("h3") if key == "vd"] == [(-10,)]


def test_perturbed_rounding_off_by_one_is_caught(monkeypatch):
    """Every rhu one LSB high: the ideal-quantiser comparison, the float comparison and the hand values."""
    monkeypatch.setattr(gmodel, "rhu",
                        lambda v, s: ((v + (1 << (s - 1))) >> s) + 1 if s > 0 else v)
    assert ideal_mismatches(6, 4, full_grid(6)) > 0
    system = sys_4in_wtsum(6)            # the final rhu of wtsum is one LSB high
    assert max_lsb(system, plan_of(system),
                   sample_box(system, 2000, np.random.default_rng(2))).max() > 1.0
    assert hand_failures("h1") and hand_failures("h2")


def test_perturbed_divider_is_caught(monkeypatch):
    def floor_quotient(num, den, *, n, zf):
        safe = np.where(den == 0, 1, den)
        q = np.floor_divide(num.astype(np.int64) << n, safe << zf)
        return np.clip(q, -(1 << n), (1 << n) - 1)
    monkeypatch.setattr(gmodel, "fixed_quotient", floor_quotient)
    assert hand_failures("h1") and ideal_mismatches(6, 4, full_grid(6)) > 0
    system = sys_1d(8)
    assert max_lsb(system, plan_of(system), sample_box(system, 5000,
                                                       np.random.default_rng(1))).max() > 0.5


def test_perturbed_plan_is_caught():
    """A constant off by one LSB in the plan shows in the float comparison and the hand
    values."""
    system = sys_or(10)
    plan = plan_of(system)
    x = sample_box(system, 20000, np.random.default_rng(RNG_SEED))
    assert max_lsb(system, plan, x).max() <= 0.5     # exact constants: the ideal quantiser
    op = plan.outputs[0]
    terms = list(op.terms)
    terms[0] = dataclasses.replace(terms[0], cq=terms[0].cq + (1 << (plan.cf - plan.n)) * 3)
    bad = dataclasses.replace(plan, outputs=(dataclasses.replace(op, terms=tuple(terms)),))
    assert max_lsb(system, bad, x).max() > 1.0
    # an M one bit short (the ramps no longer exact) misses the ideal quantiser
    rp = plan.rules[1]
    bad = dataclasses.replace(plan, rules=(plan.rules[0], dataclasses.replace(
        rp, weight_q=rp.weight_q + 1)) + plan.rules[2:])
    raw, _ = rounded_inputs(plan, x)
    assert not np.array_equal(evaluate(bad, raw)["vd"], evaluate(plan, raw)["vd"])


def test_perturbed_mid_is_caught():
    system, _ = hand_h3()
    plan = plan_of(system)
    bad = dataclasses.replace(plan, outputs=(dataclasses.replace(plan.outputs[0], mid=-7),))
    assert evaluate(bad, np.array([[0]]))["vd"].tolist() == [[-7]]
    assert max_lsb(system, bad, np.array([[0.0]])).max() > 0.5


# -- (f) random exact systems against float64 (the accuracy goal of docs/numerics.md §4.2) -----------------------------

#: (seed, t-norm) of random_system(seed, exact=True): every constant exact (15, 111, 154, 191,
#: 102), and the product-t-norm systems that rounded strengths took furthest off (seeds 35,
#: 52, 148, 40: 26.4, 9.4, 9.1, 2.7 LSB and ratios up to 1.45 before the strengths were
#: exact), and one of the min t-norm with rounded ramps (35).
ACCURACY_CASES = ((15, "min"), (191, "min"), (35, "min"), (111, "prod"), (154, "prod"),
                  (102, "prod"), (35, "prod"), (52, "prod"), (148, "prod"), (40, "prod"))


@pytest.mark.parametrize("seed,tnorm", ACCURACY_CASES)
def test_random_exact_systems_within_the_goal(seed, tnorm):
    """Max <= 1 output LSB against float64 at the rounded inputs, MSE <= 1.05 x the ideal
    quantiser; with every constant exact, the ideal quantiser itself (0.5 LSB, up to the
    2^-9 LSB of a Z at the zf cap and float64's own error)."""
    rows = accuracy.measure(seed, tnorm)
    for r in rows:
        assert r["max_lsb"] <= 1.0 and r["ratio"] <= 1.05, r
        if r["exact"]:
            assert r["max_lsb"] <= 0.5 + 2.0**-8 and r["ratio"] <= 1.0 + 1e-3, r


@pytest.mark.slow
def test_accuracy_general_seeds_0_to_199():
    """``make accuracy-general``'s sweep (reports/accuracy_general.md): every output of a system
    with exact constants is the ideal quantiser's; no product-t-norm output over 1 LSB."""
    rows = [r for seed in range(200) for tn in accuracy.TNORMS
            for r in accuracy.measure(seed, tn)]
    exact = [r for r in rows if r["exact"]]
    assert len(exact) >= 10
    bad = [r for r in exact if not (r["max_lsb"] <= 0.5 + 2.0**-8 and r["ratio"] <= 1.05)]
    assert bad == []
    assert [r for r in rows if r["tnorm"] == "prod" and r["max_lsb"] > 1.0] == []


# -- the binary32 divider (docs/numerics.md §4.1, "The quotient") -----------------------

def _rne24(x: Fraction) -> Fraction:
    """x > 0 rounded to 24 significant bits, ties to even (a normal binary32 value)."""
    e = x.numerator.bit_length() - x.denominator.bit_length()
    if Fraction(2) ** e > x:
        e -= 1
    ulp = Fraction(2) ** (e - 23)
    return round(x / ulp) * ulp


def _binary32_oracle(num: int, den: int, *, n: int, zf: int, so: int, mid: int) -> int:
    """The binary32 path in exact rationals: fl32(fl32(NUM·2^-(So+zf)) / fl32(DEN·2^-So)),
    then floor(q·2^N + 1/2) saturated; MID at DEN = 0."""
    if den == 0:
        return mid
    if num == 0:
        return 0
    a = _rne24(Fraction(abs(num), 1 << (so + zf)))
    b = _rne24(Fraction(den, 1 << so))
    q = _rne24(a / b) * (1 if num > 0 else -1)
    v = math.floor(q * (1 << n) + Fraction(1, 2))
    return min(max(v, -(1 << n)), (1 << n) - 1)


@pytest.mark.parametrize("n, t", [(12, 6), (16, 10)])
def test_paper_v2_binary32_is_the_exact_binary32_path(n, t):
    """The paper's controller through the v2 path with divider binary32: every sample equals
    the exact-rational oracle of the binary32 path on its NUM, DEN; the fixed divider equals
    the ideal quantiser (golden.general.reference); and the two dividers differ on some samples
    (so a fixed quotient in the binary32 path would be caught)."""
    from golden.general.reference import ideal_quantiser

    spec, system = paper_system(n, t)
    plan = plan_of(system)
    op = plan.outputs[0]
    rng = np.random.default_rng(RNG_SEED + n)
    raw = rng.integers(-(1 << n), 1 << n, size=(20000, 2))
    tr = evaluate(plan, raw, trace=True, divider="binary32")
    want = [_binary32_oracle(int(a), int(b), n=n, zf=op.zf, so=plan.so, mid=op.mid)
            for a, b in zip(tr["num"][:, 0].tolist(), tr["den"][:, 0].tolist())]
    assert tr["vd"][:, 0].tolist() == want
    more = rng.integers(-(1 << n), 1 << n, size=(300000, 2))
    fixed = evaluate(plan, more)["vd"][:, 0]
    assert np.array_equal(fixed, ideal_quantiser(spec.system, more)[:, 0])
    assert np.count_nonzero(fixed != evaluate(plan, more, divider="binary32")["vd"][:, 0]) >= 1


def test_binary32_matches_exact_oracle():
    """The 3-input prod system (weights, OR, negation, MID where no rule fires) and the wide
    system beyond int64 with divider binary32: every sample equals the exact-rational oracle of
    the binary32 path on the traced NUM, DEN."""
    # the output declared [0, 3]: MID (its middle, 1.5) is not 0
    three = make_general_plan(dataclasses.replace(sys_3in(10),
                                                  outputs=(Output("v", 0.0, 3.0),)))
    assert three.outputs[0].mid == 384
    cases = [(three, 4000)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        mfs = tuple(MF(f"m{j}", "tri", (-1.0 + j / 8, -1.0 + (j + 1) / 8, -1.0 + (j + 2) / 8))
                    for j in range(15))
        ins = (Input("a", -1.0, 1.0, mfs), Input("b", -1.0, 1.0, mfs[:5]),
               Input("c", -1.0, 1.0, scale=1024.0))
        rules = tuple(Rule((i, j, None), ((0.1 * (i - 7), 0.3, -0.2, 0.01 * i * j - 0.4),))
                      for i in range(15) for j in range(5))
        wide = make_general_plan(FuzzySystem(n=20, t=6, inputs=ins,
                                             outputs=(Output("y", -3.0, 3.0),), rules=rules,
                                             tnorm="prod"))
    assert wide.outputs[0].num.width > 63
    cases.append((wide, 300))
    zeros = 0
    for plan, count in cases:
        raw = np.random.default_rng(RNG_SEED + 9).integers(-(1 << plan.n), 1 << plan.n,
                                                             size=(count, plan.k))
        tr = evaluate(plan, raw, trace=True, divider="binary32")
        for o, op in enumerate(plan.outputs):
            for s in range(count):
                num, den = int(tr["num"][s, o]), int(tr["den"][s, o])
                zeros += den == 0
                want = _binary32_oracle(num, den, n=plan.n, zf=op.zf, so=plan.so, mid=op.mid)
                assert int(tr["vd"][s, o]) == want, (s, num, den)
    assert zeros > 0                                # MID really checked


def test_binary32_refused_where_it_means_nothing():
    """wtsum has no quotient: binary32 is a one-line ValueError; an unknown divider too."""
    plan = plan_of(sys_4in_wtsum())
    raw = np.zeros((1, plan.k), dtype=np.int64)
    with pytest.raises(ValueError, match="wtaver"):
        evaluate(plan, raw, divider="binary32")
    assert gmodel.divider_violation(plan, "fixed") is None
    with pytest.raises(ValueError, match="divider must be one of"):
        evaluate(plan_of(sys_1d()), np.zeros((1, 1), dtype=np.int64), divider="float")
