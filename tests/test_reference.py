"""The float64 reference (golden.general.reference), the ideal quantiser and the float Fuzzy-PI
controller, on the paper's controller and on v1-shaped systems (two inputs on [-1, 1], the full
grid of rules).

The float64 TS-FIM is checked against pyfuzzylite 8 (an independent implementation; GPL, used here
as a test oracle only) on the paper's controller and on random specs, to 1e-12. The agreement
check is shown to be sensitive: perturbing one coefficient by 1e-6 makes it fail.
"""

import numpy as np
import pytest

import dataclasses

from golden.general.reference import FloatFuzzyPI, evaluate_float, ideal_exact, \
    ideal_quantiser, mf_degree
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.general.random_system import random_grid_system
from golden import paper_controller

# pyfuzzylite (GPL) is a test-only oracle from the dev extra; a missing oracle is a failure.
import fuzzylite as fl  # noqa: E402

TOL = 1e-12


def v1_system(mfs0, mfs1, a, b, c, *, n=8, t=2):
    """A v1-shaped system: MFs (kind, points) per input, the F0 x F1 coefficient tables."""
    inputs = tuple(Input(f"x{i}", -1.0, 1.0, tuple(MF(f"m{j}", k, p) for j, (k, p) in
                                                    enumerate(mfs)))
                   for i, mfs in enumerate((mfs0, mfs1)))
    rules = tuple(Rule((l, k), ((float(a[l][k]), float(b[l][k]), float(c[l][k])),))
                  for l in range(len(mfs0)) for k in range(len(mfs1)))
    return FuzzySystem(n=n, t=t, inputs=inputs,
                       outputs=(Output("vd", -1.0, 1.0, center=0.0, scale=1.0),), rules=rules)


def reference_tsfim(system, x0, x1):
    """The float64 output at the points (x0, x1), broadcast."""
    x0, x1 = np.broadcast_arrays(np.asarray(x0, dtype=float), np.asarray(x1, dtype=float))
    return evaluate_float(system, np.column_stack([x0.ravel(), x1.ravel()]))[:, 0] \
        .reshape(x0.shape)


def ideal_pair(system, x0, x1):
    """:func:`ideal_quantiser` at the raw points (x0, x1), broadcast."""
    x0, x1 = np.broadcast_arrays(np.asarray(x0), np.asarray(x1))
    return ideal_quantiser(system, np.column_stack([x0.ravel(), x1.ravel()]))[:, 0] \
        .reshape(x0.shape)


def _with_pi(system, **kw):
    return dataclasses.replace(system, fuzzypi={**system.fuzzypi, **kw})


def _replace_coef(system, which, l, k, delta):
    """The system with coefficient ``which`` (a, b, c) of rule (l, k) moved by delta."""
    f1 = len(system.inputs[1].mfs)
    rules = list(system.rules)
    g = l * f1 + k
    cons = list(rules[g].consequents[0])
    cons["abc".index(which)] += delta
    rules[g] = dataclasses.replace(rules[g], consequents=(tuple(cons),))
    return dataclasses.replace(system, rules=tuple(rules))
RANDOM_SEEDS = range(24)
GRID = np.linspace(-1.0, 1.0, 100)


# -- the pyfuzzylite oracle ---------------------------------------------------------------------

def _fl_term(mf, name):
    """pyfuzzylite term with exactly the docs/spec.md §3 definition.

    Ramp(start, end) is linear strictly between start and end, the height at and beyond end and 0
    at and beyond start: Ramp(d, c) is μRT(c, d), Ramp(e, f) is μLT(e, f). Triangle(a, m, b)
    (all three vertices given: with two it means something else) is (x - a)/(m - a) on
    [a, m), 1 at m, (b - x)/(b - m) on (m, b], 0 outside: μT(a, m, b).
    """
    p = mf.params
    if mf.kind == "rt":
        return fl.Ramp(name, start=p[1], end=p[0])
    if mf.kind == "lt":
        return fl.Ramp(name, start=p[0], end=p[1])
    return fl.Triangle(name, left=p[0], top=p[1], right=p[2])


def fl_engine(spec, *, default=float("nan")):
    """A Takagi-Sugeno engine: Minimum conjunction, one Linear output term per rule,
    WeightedAverage over all rules."""
    inputs = [
        fl.InputVariable(name=f"x{i}", minimum=-1.0, maximum=1.0, lock_range=False,
                         terms=[_fl_term(mf, f"m{i}_{j}")
                                for j, mf in enumerate(spec.inputs[i].mfs)])
        for i in (0, 1)
    ]
    terms, rules = [], []
    for g, rule in enumerate(spec.rules):
        l, k = rule.antecedents
        terms.append(fl.Linear(f"r{g}", list(rule.consequents[0])))
        rules.append(fl.Rule.create(f"if x0 is m0_{l} and x1 is m1_{k} then vd is r{g}"))
    output = fl.OutputVariable(name="vd", minimum=-3.0, maximum=3.0, lock_range=False,
                               lock_previous=False, default_value=default, aggregation=None,
                               defuzzifier=fl.WeightedAverage("TakagiSugeno"), terms=terms)
    block = fl.RuleBlock(name="rules", conjunction=fl.Minimum(), disjunction=None,
                         implication=None, activation=fl.General(), rules=rules)
    return fl.Engine(name="tsfim", input_variables=inputs, output_variables=[output],
                     rule_blocks=[block])


def fl_evaluate(engine, x0, x1):
    engine.input_values = np.column_stack([np.ravel(x0), np.ravel(x1)])
    engine.process()
    return np.asarray(engine.output_variables[0].value, dtype=np.float64)


def assert_agrees(spec, x0, x1, *, engine=None):
    """reference_tsfim(spec) equals pyfuzzylite to TOL at every point (NaN fails too)."""
    engine = fl_engine(spec) if engine is None else engine
    ours = reference_tsfim(spec, np.ravel(x0), np.ravel(x1))
    theirs = fl_evaluate(engine, x0, x1)
    ok = np.abs(ours - theirs) <= TOL
    assert ok.all(), (f"{np.count_nonzero(~ok)} of {ok.size} points disagree, max "
                      f"{np.nanmax(np.abs(ours - theirs))}")


def probe_points(spec):
    """The 100 x 100 grid of the MSE test, every breakpoint pair and some random points."""
    g0, g1 = np.meshgrid(GRID, GRID, indexing="ij")
    pts = [(g0.ravel(), g1.ravel())]
    bp = [np.unique([p for mf in spec.inputs[i].mfs for p in mf.params] + [-1.0, 1.0])
          for i in (0, 1)]
    b0, b1 = np.meshgrid(*bp, indexing="ij")
    pts.append((b0.ravel(), b1.ravel()))
    rng = np.random.default_rng(1234)
    pts.append(tuple(rng.uniform(-1.2, 1.2, size=(2, 2000))))
    return np.concatenate([p[0] for p in pts]), np.concatenate([p[1] for p in pts])


# -- agreement with pyfuzzylite -----------------------------------------------------------------

def test_paper_controller_agrees_with_fuzzylite_on_the_grid():
    spec = paper_controller()
    g0, g1 = np.meshgrid(GRID, GRID, indexing="ij")
    assert_agrees(spec, g0, g1)
    assert_agrees(spec, *probe_points(spec))


@pytest.mark.parametrize("seed", RANDOM_SEEDS)
def test_random_spec_agrees_with_fuzzylite(seed):
    spec = random_grid_system(seed)
    assert_agrees(spec, *probe_points(spec))


def test_gap_spec_agrees_with_fuzzylite_default_zero():
    spec = _gap_spec()
    x0, x1 = probe_points(spec)
    assert_agrees(spec, x0, x1, engine=fl_engine(spec, default=0.0))
    # the gap really is exercised
    assert np.count_nonzero(reference_tsfim(spec, 0.0, x1) == 0.0) > 0


@pytest.mark.parametrize("which", ["a", "b", "c"])
def test_agreement_check_detects_a_perturbed_coefficient(which):
    spec = paper_controller()
    perturbed = _replace_coef(spec, which, 3, 4, 1e-6)      # rule (ZZ, SP)
    x0, x1 = probe_points(spec)
    with pytest.raises(AssertionError):
        assert_agrees(spec, x0, x1, engine=fl_engine(perturbed))


@pytest.mark.parametrize("seed", [0, 5])
def test_agreement_check_detects_a_perturbed_random_coefficient(seed):
    spec = random_grid_system(seed)
    x0, x1 = probe_points(spec)
    with pytest.raises(AssertionError):
        assert_agrees(spec, x0, x1, engine=fl_engine(_replace_coef(spec, "c", 0, 0, 1e-6)))


def test_agreement_check_detects_a_moved_breakpoint():
    spec = paper_controller()
    engine = fl_engine(spec)
    engine.input_variables[1].terms[2].top += 1e-6      # SN of x1
    with pytest.raises(AssertionError):
        assert_agrees(spec, *probe_points(spec), engine=engine)


# -- the reference by hand (docs/spec.md §3) ------------------------------------------------------------

@pytest.mark.parametrize("x0, x1, expected", [
    (0.0, 0.0, 0.0),                  # only (ZZ, ZZ): 0
    (0.25, 0.0, 1 / 64 + 0.125),      # only (SP, ZZ): x0/16 + (0.25 + 0)/2
    (0.125, 0.0, 0.0703125),          # ZZ = SP = 1/2 on x0: mean of 1/128 and 1/128 + 1/8
    (-1.0, -1.0, -0.875),             # only (LN, LN): -1/16 - 1/16 - 0.75
    (1.0, -1.0, 0.0),                 # only (LP, LN): 1/16 - 1/16 + 0
    (-0.9, 0.95, -0.9 / 16 + 0.95 / 16 + 0.0),
])
def test_paper_controller_values_by_hand(x0, x1, expected):
    assert reference_tsfim(paper_controller(), x0, x1) == pytest.approx(expected, abs=1e-15)


def test_paper_mf_degrees_by_hand():
    x = np.array([-1.0, -0.75, -0.625, 0.1, 0.75, 2.0])
    mu = np.column_stack([mf_degree(m, x) for m in paper_controller().inputs[0].mfs])
    expected = np.zeros((6, 7))
    expected[0, 0] = expected[1, 0] = 1.0
    expected[2, 0] = expected[2, 1] = 0.5
    expected[3, 3], expected[3, 4] = 0.6, 0.4
    expected[4, 6] = expected[5, 6] = 1.0
    np.testing.assert_allclose(mu, expected, atol=1e-15)


def test_reference_broadcasts_and_validates():
    spec = paper_controller()
    out = reference_tsfim(spec, GRID[:, None], GRID[None, :5])
    assert out.shape == (100, 5) and out.dtype == np.float64
    with pytest.raises(TypeError, match="FuzzySystem"):
        evaluate_float("paper", np.zeros((1, 2)))
    with pytest.raises(ValueError, match=r"shape \(samples, 2\)"):
        evaluate_float(spec, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        evaluate_float(spec, [[0.0, np.nan]])


# -- the ideal quantiser ------------------------------------------------------------------------

def _gap_spec(n=8):
    mfs = (("rt", (-1.0, -0.5)), ("lt", (0.5, 1.0)))
    full = (("rt", (-1.0, 1.0)), ("lt", (-1.0, 1.0)))
    coef = ((0.5, -0.25), (0.125, 0.75))
    return v1_system(mfs, full, coef, coef, coef, n=n)


def _constant_spec(c, *, n=8, a=0.0, b=0.0):
    """Two overlapping ramps per input (no gap) and the same consequent in every rule."""
    mfs = (("rt", (-1.0, 1.0)), ("lt", (-1.0, 1.0)))
    tab = lambda v: ((v, v), (v, v))
    return v1_system(mfs, mfs, tab(a), tab(b), tab(c), n=n)


@pytest.mark.parametrize("n", [4, 8, 13, 20])
@pytest.mark.parametrize("halves, expected", [(1, 1), (-1, 0), (3, 2), (-3, -1), (0, 0)])
def test_ideal_quantiser_rounds_half_up(n, halves, expected):
    spec = _constant_spec(halves * 2.0 ** -(n + 1), n=n)
    X = np.array([-(1 << n), -3, 0, 5, (1 << n) - 1])
    q = ideal_pair(spec, X[:, None], X[None, :])
    assert q.dtype == np.int64
    assert (q == expected).all()


@pytest.mark.parametrize("n", [4, 12])
def test_ideal_quantiser_saturates(n):
    top = (1 << n) - 1
    spec = _constant_spec(0.99, n=n, a=0.9, b=0.9)
    assert ideal_pair(spec, top, top) == top
    spec = _constant_spec(-0.99, n=n, a=0.9, b=0.9)
    assert ideal_pair(spec, -(1 << n), -(1 << n)) == -(1 << n)


def test_ideal_quantiser_is_zero_in_a_gap():
    spec = _gap_spec()
    X1 = np.arange(-256, 256)
    assert (ideal_pair(spec, 0, X1) == 0).all()
    assert ideal_exact(spec, (0, 17)) == (0,)


def _paper_exact(n, X0, X1):
    """The paper's controller in integers (independent of the reference): with centres
    C_j = (j - 3) 2^(N-2), mu = clip(2^N - 4|X - C_j|, 0, 2^N) (LN and LP are 2^N beyond their
    centres), z 2^(N+4) = X0 + X1 + 8 (C_l + C_k), v 2^N = num / (16 den)."""
    one = 1 << n
    centres = [(j - 3) * (one >> 2) for j in range(7)]

    def mus(X):
        m = [np.clip(one - 4 * np.abs(X - cj), 0, one) for cj in centres]
        m[0] = np.where(X <= centres[0], one, m[0])
        m[6] = np.where(X >= centres[6], one, m[6])
        return m

    m0, m1 = mus(X0), mus(X1)
    num = np.zeros(np.broadcast(X0, X1).shape, dtype=np.int64)
    den = np.zeros_like(num)
    for l in range(7):
        for k in range(7):
            o = np.minimum(m0[l], m1[k])
            num += o * (X0 + X1 + 8 * (centres[l] + centres[k]))
            den += o
    vd = (2 * num + 16 * den) // (32 * den)
    return np.clip(vd, -one, one - 1)


@pytest.mark.parametrize("n, t", [(4, 2), (6, 10), (8, 4)])
def test_ideal_quantiser_exhaustive_on_the_paper_controller(n, t):
    X = np.arange(-(1 << n), 1 << n, dtype=np.int64)
    X0, X1 = np.meshgrid(X, X, indexing="ij")
    spec = paper_controller(n=n, t=t)
    assert np.array_equal(ideal_pair(spec, X0, X1), _paper_exact(n, X0, X1))


@pytest.mark.parametrize("seed", range(6))
def test_ideal_quantiser_equals_exact_rational_arithmetic(seed):
    spec = random_grid_system(100 + seed)
    rng = np.random.default_rng(seed)
    one = 1 << spec.n
    X = rng.integers(-one, one, size=(2, 300))
    X[:, :4] = [[-one, one - 1, 0, -one], [-one, one - 1, 0, one - 1]]
    q = ideal_pair(spec, X[0], X[1])
    assert [int(v) for v in q] == [ideal_exact(spec, (a, b))[0] for a, b in zip(X[0], X[1])]


def test_ideal_quantiser_exact_at_ties_float64_gets_wrong():
    """Widths of 3/16 give degrees like 1/3: some exact ties then come out of float64 a hair
    low or high. The tie fallback must give the exact rounding at every input."""
    n = 6
    mfs = _mfs_3_16()
    rng = np.random.default_rng(0)
    coef = [rng.integers(-60, 60, size=(5, 5)) / 64 for _ in range(3)]
    spec = v1_system(mfs, mfs, *coef, n=n, t=4)
    X = np.arange(-(1 << n), 1 << n)
    X0, X1 = (v.ravel() for v in np.meshgrid(X, X, indexing="ij"))
    v = reference_tsfim(spec, X0 / (1 << n), X1 / (1 << n))
    naive = np.clip(np.floor(v * (1 << n) + 0.5), -(1 << n), (1 << n) - 1).astype(np.int64)
    exact = np.array([ideal_exact(spec, (a, b))[0] for a, b in zip(X0, X1)])
    assert np.count_nonzero(naive != exact) > 0          # the case this test is about
    assert np.array_equal(ideal_pair(spec, X0, X1), exact)


def _mfs_3_16():
    return (("rt", (-0.75, -0.5625)), ("tri", (-0.75, -0.5625, -0.375)),
            ("tri", (-0.5625, -0.375, 0.0625)), ("tri", (-0.375, 0.0625, 0.25)),
            ("lt", (0.0625, 0.25)))


def test_ideal_quantiser_validates_inputs():
    spec = paper_controller(n=8)
    with pytest.raises(TypeError, match="integers"):
        ideal_quantiser(spec, [[0.5, 0]])
    with pytest.raises(ValueError, match=r"in \[-256, 255\]"):
        ideal_quantiser(spec, [[0, 256]])
    with pytest.raises(ValueError, match=r"in \[-256, 255\]"):
        ideal_quantiser(spec, [[-257, 0]])
    with pytest.raises(ValueError, match=r"shape \(samples, 2\)"):
        ideal_quantiser(spec, [0, 1])


def test_ideal_exact_refuses_smooth_mfs():
    smooth = FuzzySystem(n=8, t=4, inputs=(Input("x", -1.0, 1.0, (MF("g", "gauss",
                                                                        (0.5, 0.0)),)),),
                         outputs=(Output("y", -1.0, 1.0),),
                         rules=(Rule((0,), ((0.5, 0.0),)),))
    with pytest.raises(ValueError, match="piecewise"):
        ideal_exact(smooth, (0,))


# -- the float Fuzzy-PI controller --------------------------------------------------------------

def test_float_fuzzypi_steps_by_hand():
    spec = _with_pi(paper_controller(), ki=0.0)      # x1 = 0 throughout
    pi = FloatFuzzyPI(system=spec)
    s = pi.step(0.125 / 2000, 0.0)                   # e = ed = 1/16000: x0 = 0.125
    assert s["x0"][0] == pytest.approx(0.125, abs=1e-15) and s["x1"][0] == 0.0
    assert s["vd"][0] == pytest.approx(0.0703125, abs=1e-15)
    assert s["r"][0] == pytest.approx(0.0703125, abs=1e-15)
    s = pi.step(0.125 / 2000, 0.0)                   # ed = 0: vd = 0, r holds
    assert s["ed"][0] == 0.0 and s["vd"][0] == 0.0
    assert s["r"][0] == pytest.approx(0.0703125, abs=1e-15)
    s = pi.step(1.0, 0.0)                            # Kp ed >> 1: x0 = 1, rule (LP, ZZ)
    assert s["x0"][0] == 1.0
    assert s["vd"][0] == pytest.approx(1 / 16 + 0.375, abs=1e-15)
    assert s["v"][0] == pytest.approx(0.4375 + 0.0703125, abs=1e-15)
    assert s["r"][0] == 0.2                          # clipped to vmax
    pi.reset()
    assert (pi.e_prev == 0).all() and (pi.r_prev == 0).all()


def test_float_fuzzypi_clips_inputs_and_integrates():
    spec = paper_controller()
    pi = FloatFuzzyPI(system=spec)
    out = pi.run(np.full((50, 1), 90.0), np.zeros((50, 1)))
    assert (out["x1"] == 1.0).all()                  # Ki e = 9: clipped
    assert out["x0"][0, 0] == 1.0 and (out["x0"][1:] == 0.0).all()
    # the accumulator: r(n) = clip(vd(n) + r(n-1))
    r_prev = np.concatenate([[0.0], out["r"][:-1, 0]])
    np.testing.assert_array_equal(out["v"][:, 0], out["vd"][:, 0] + r_prev)
    np.testing.assert_array_equal(out["r"][:, 0], np.clip(out["v"][:, 0], -0.2, 0.2))
    assert out["r"][-1, 0] == 0.2


def test_float_fuzzypi_batch_equals_single_joints():
    limits = [(-0.2, 0.2), (-0.35, 0.35), (-0.2, 0.2)]
    specs = [paper_controller(vmin=lo, vmax=hi) for lo, hi in limits]
    specs[2] = _with_pi(specs[2], kp=500.0)
    rng = np.random.default_rng(7)
    ysp = np.repeat(rng.uniform(-90, 90, size=(4, 3)), 25, axis=0)
    y = ysp + rng.normal(scale=0.01, size=ysp.shape)
    batch = FloatFuzzyPI(system=specs).run(ysp, y)
    for j, spec in enumerate(specs):
        single = FloatFuzzyPI(system=spec).run(ysp[:, j:j + 1], y[:, j:j + 1])
        for key in batch:
            np.testing.assert_array_equal(batch[key][:, j], single[key][:, 0])
    assert batch["r"][:, 1].max() > 0.2 + 1e-9 or batch["r"][:, 1].min() < -0.2 - 1e-9
    for j, (lo, hi) in enumerate(limits):
        assert lo <= batch["r"][:, j].min() and batch["r"][:, j].max() <= hi


def test_float_fuzzypi_validates():
    spec = paper_controller()
    with pytest.raises(TypeError):
        FloatFuzzyPI(spec)                            # keyword-only
    with pytest.raises(TypeError, match="system"):
        FloatFuzzyPI(system=[spec, "x"])
    with pytest.raises(ValueError, match="fuzzypi"):
        FloatFuzzyPI(system=dataclasses.replace(spec, fuzzypi=None))
    with pytest.raises(ValueError, match="joints"):
        FloatFuzzyPI(system=spec, joints=0)
    with pytest.raises(ValueError, match="joints"):
        FloatFuzzyPI(system=[spec, spec], joints=3)
    pi = FloatFuzzyPI(system=spec, joints=3)
    assert pi.joints == 3 and pi.kp.tolist() == [2000.0] * 3
    with pytest.raises(ValueError, match="ysp"):
        pi.step(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="ysp and y"):
        pi.run(np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(AttributeError):
        pi.kp = 1.0
