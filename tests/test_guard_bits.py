"""Guard bits of the width plan (docs/numerics.md, "Guard bits") and the accuracy they buy.

The rule: the coefficients take the fewest fractional bits cf >= N at which every one is exact,
at most N + COEF_GUARD_BITS; the membership degrees take the fewest M >= N at which every ramp
value is exact, at most N + MU_GUARD_BITS. The expected cf and M are found here by brute force
(exact rationals over every input), independently of the plan's own shortcut.
"""

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from golden.formats import Q
from golden.general.convert import controller_plan, load_controller
from golden.general.random_system import random_grid_system
from golden.general.mse import mse_system
from golden.general.spec_toml import is_v2, load_system
from golden.mse import RATIO_LIMIT, TABLE_N, TABLE_T, mse_point
from golden.plan import COEF_GUARD_BITS, MU_GUARD_BITS
from golden.spec import as_v1, load_spec, paper_controller, paper_v1

SPECS = Path(__file__).resolve().parent.parent / "specs"
#: The shipped v1 specs (the v2 examples are checked by ``golden.general.mse`` below).
SHIPPED = sorted(p for p in SPECS.glob("*.toml") if not is_v2(p))
SHIPPED_V2 = sorted(p for p in SPECS.glob("*.toml") if is_v2(p))

#: Seeds of the CI share of the random-spec pass rate (the fuzz seeds start at 1000).
CI_SEEDS = range(1000, 1060)
#: The full range, ``make accuracy`` (marked slow).
SLOW_SEEDS = range(1000, 2000)
#: Required share of random specs within RATIO_LIMIT.
PASS_RATE = 0.95


def _brute_mu_bits(spec, guard):
    """Fewest M in [N, N + guard] at which every ramp degree at every input is an integer."""
    n, t = spec.n, spec.t
    xs = [Fraction(x, 1 << n) for x in range(-(1 << n), 1 << n)]
    sides = []
    for mf in spec.mfs0 + spec.mfs1:
        p = [Fraction(v) for v in mf.points]
        assert all((v * (1 << t)).denominator == 1 for v in p)
        if mf.kind == "rt":
            sides.append((p[0], p[1]))
        elif mf.kind == "lt":
            sides.append((p[0], p[1]))
        else:
            sides += [(p[0], p[1]), (p[1], p[2])]
    # (x - LO)/(HI - LO) is exact where (HI - x)/(HI - LO) is: one check per side, inner x only
    ratios = [(x - lo) / (hi - lo) for lo, hi in sides for x in xs if lo < x < hi]
    for m in range(n, n + guard + 1):
        if all((v * (1 << m)).denominator == 1 for v in ratios):
            return m
    return n + guard


def _brute_coef_bits(spec, guard):
    n = spec.n
    vals = [Fraction(float(v)) for m in tuple(np.array(getattr(spec, k)) for k in "abc") for v in np.ravel(m)]
    for c in range(n, n + guard + 1):
        if all((v * (1 << c)).denominator == 1 for v in vals):
            return c
    return n + guard


def _small_cases():
    out = [pytest.param(paper_v1(n=n, t=t), id=f"paper-n{n}-t{t}")
           for n, t in [(4, 2), (6, 8), (8, 4), (8, 10), (9, 12)]]
    out += [pytest.param(as_v1(random_grid_system(1000 + s, n=n, t=t)),
                         id=f"random{s}-n{n}-t{t}")
            for s, (n, t) in enumerate([(4, 2), (5, 7), (6, 3), (7, 9), (8, 4), (9, 12)])]
    ex = load_spec(SPECS / "example_5x3.toml")
    out += [pytest.param(ex.replace(n=8, t=4), id="example-n8-t4"),
            pytest.param(ex.replace(n=5, t=9), id="example-n5-t9")]
    return out


@pytest.mark.parametrize("spec", _small_cases())
def test_guard_bits_follow_the_rule(spec):
    ts = controller_plan(spec.system)
    out = ts.outputs[0]
    n = spec.n
    m = _brute_mu_bits(spec, MU_GUARD_BITS)
    cf = _brute_coef_bits(spec, COEF_GUARD_BITS)
    assert ts.mu == ts.o == Q(1, m, False) and ts.m == ts.so == m
    assert ts.cf == ts.coef.frac_bits == cf
    assert out.den.frac_bits == m and out.num.frac_bits == m + out.zf
    assert all(tm.wm.frac_bits == m + out.zf for tm in out.terms)
    assert all(rp.mu == ts.mu for inp in ts.inputs for mf in inp.mfs for rp in mf.sides)
    assert out.z_shift == n + cf - out.zf
    # the coefficients are the spec's rounded half up once to cf bits (rule g = l·F1 + k)
    a, b, c = tuple(np.array(getattr(spec, k)) for k in "abc")
    for g, tm in enumerate(out.terms):
        l, k = divmod(g, len(spec.mfs1))
        for got, real in zip((*tm.aq, tm.cq), (a[l, k], b[l, k], c[l, k])):
            e = Fraction(float(real)) * (1 << cf) + Fraction(1, 2)
            assert got == max(-(1 << cf), min((1 << cf) - 1, e.numerator // e.denominator))


@pytest.mark.parametrize("n", TABLE_N)
@pytest.mark.parametrize("t", TABLE_T)
def test_paper_controller_gets_no_guard_bits(n, t):
    # the paper's A = B = 1/16, C = (c_l + c_k)/2 and its ramps of width 1/4 are exact at N bits
    ts = controller_plan(paper_controller(n=n, t=t))
    assert ts.mu == Q(1, n, False) and ts.m == ts.cf == n and ts.coef.frac_bits == n
    assert ts.outputs[0].zf == n + 4 and ts.outputs[0].den.frac_bits == n


def test_guard_bound_zero_is_the_plain_plan():
    spec = load_controller(SPECS / "example_5x3.toml").system
    ts = controller_plan(spec, coef_guard_bits=0, mu_guard_bits=0)
    assert ts.mu == Q(1, spec.n, False) and ts.m == ts.cf == spec.n
    guarded = controller_plan(spec)
    assert guarded.mu.frac_bits == spec.n + MU_GUARD_BITS        # widths 0.375, 0.625
    assert guarded.coef.frac_bits == spec.n + COEF_GUARD_BITS    # 0.1, 0.05, ...
    with pytest.raises(ValueError, match=r"mu_guard_bits must be in \[0, 16\]"):
        controller_plan(spec, mu_guard_bits=17)
    with pytest.raises(TypeError, match="coef_guard_bits"):
        controller_plan(spec, coef_guard_bits=1.5)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_examples_meet_the_accuracy_limit(path):
    r = mse_point(load_controller(path).system)
    assert r["pass"] and r["ratio"] <= RATIO_LIMIT, f"{path.name}: ratio {r['ratio']:.4f}"


@pytest.mark.parametrize("path", SHIPPED_V2, ids=[p.stem for p in SHIPPED_V2])
def test_shipped_v2_examples_meet_the_accuracy_goal(path):
    r = mse_system(load_system(path))
    for o in r["outputs"]:
        assert o["max_lsb"] <= 1.0 and o["ratio"] <= RATIO_LIMIT, (
            f"{path.name} {o['output']}: max {o['max_lsb']:.3f} LSB, ratio {o['ratio']:.4f}")


def test_the_example_failed_without_guard_bits(monkeypatch):
    # the test above can fail: the plain N-bit plan misses the limit on the shipped example
    import golden.general.plan as plan_mod

    spec = load_controller(SPECS / "example_5x3.toml").system
    assert mse_point(spec)["pass"]
    monkeypatch.setattr(plan_mod, "COEF_GUARD_BITS", 0)
    monkeypatch.setattr(plan_mod, "MU_GUARD_BITS", 0)
    r = mse_point(spec)
    assert r["ratio"] > 1.5 and not r["pass"]


def _pass_rate(seeds):
    ratios = {s: mse_point(random_grid_system(s))["ratio"] for s in seeds}
    bad = {s: round(v, 4) for s, v in ratios.items() if not v <= RATIO_LIMIT}
    return 1 - len(bad) / len(ratios), bad


def test_random_specs_pass_rate():
    rate, bad = _pass_rate(CI_SEEDS)
    assert rate >= PASS_RATE, f"{rate:.1%} of seeds {CI_SEEDS} within {RATIO_LIMIT}: {bad}"


@pytest.mark.slow
def test_random_specs_pass_rate_full():
    rate, bad = _pass_rate(SLOW_SEEDS)
    assert rate >= PASS_RATE, f"{rate:.1%} of seeds {SLOW_SEEDS} within {RATIO_LIMIT}: {bad}"
