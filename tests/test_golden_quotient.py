"""The golden fixed divider (golden.quotient) against exact rationals, and its CLI option."""

from fractions import Fraction
import math
import warnings

import numpy as np
import pytest

from golden import paper_controller
from golden.cli import main as golden_main
from golden.general.convert import controller_plan
from golden.general.plan import make_general_plan
from golden.general.random_system import random_grid_system
from golden.general.model import evaluate as evaluate_general
from golden.general.model import evaluate_pair
from golden.quotient import DIVIDERS, check_divider, fixed_quotient, fixed_quotient_int
from golden.tsfim_memo import MemoTSFIM


def evaluate(plan, x0, x1, divider="binary32"):
    return evaluate_pair(plan, x0, x1, divider=divider)


def _reference(num, den, n, zf):
    """rhu of the exact rational by Fraction, then sat (docs/numerics.md, the fixed divider)."""
    if den == 0:
        return 0
    q = Fraction(num * 2 ** n, den * 2 ** zf)
    v = math.floor(q + Fraction(1, 2))
    return max(-(1 << n), min((1 << n) - 1, v))


@pytest.mark.parametrize("n,zf", [(8, 12), (16, 20), (12, 4), (20, 28), (4, 0)])
def test_fixed_matches_exact_rationals(n, zf):
    rng = np.random.default_rng(n * 100 + zf)
    den = rng.integers(0, 49 << n, 3000)
    num = rng.integers(-(3 << zf), 3 << zf, 3000) * den // (1 << n) + rng.integers(-99, 99, 3000)
    den[:5] = [0, 1, 1, 2, 3]
    num[:5] = [0, 1 << (zf - n) if zf >= n else 1, -(1 << max(0, zf - n - 1)), 3, -3]
    want = [_reference(int(a), int(b), n, zf) for a, b in zip(num, den)]
    assert fixed_quotient(num, den, n=n, zf=zf).tolist() == want
    assert [fixed_quotient_int(int(a), int(b), n=n, zf=zf) for a, b in zip(num, den)] == want


def test_exact_halves_round_towards_plus_infinity():
    # N = 4, zf = 4: VD = rhu(A / B) in LSB units
    assert [fixed_quotient_int(a, 2, n=4, zf=4) for a in (5, -5, 7, -7)] == [3, -2, 4, -3]


def test_fixed_is_within_half_an_lsb_and_agrees_with_binary32_mostly():
    plan = controller_plan(paper_controller(n=12, t=10))
    rng = np.random.default_rng(5)
    x = rng.integers(plan.x.min_int, plan.x.max_int + 1, (20000, 2))
    tr = evaluate_general(plan, x, trace=True, divider="binary32")
    vd = tr["vd"][:, 0]
    fx = evaluate(plan, x[:, 0], x[:, 1], divider="fixed")
    exact = tr["num"][:, 0] / tr["den"][:, 0] * 2.0 ** (plan.n - plan.outputs[0].zf)
    assert np.all(np.abs(fx - exact) <= 0.5 + 1e-9)
    assert 1 <= np.count_nonzero(fx != vd) <= 20
    assert np.all(np.abs(fx - vd) <= 1)


def test_memo_fixed_agrees():
    with warnings.catch_warnings():         # the rounded consequents of a random spec
        warnings.simplefilter("ignore")
        plan = make_general_plan(random_grid_system(17, n=10, t=6))
    ev = MemoTSFIM(plan=plan, divider="fixed", block=8)
    rng = np.random.default_rng(2)
    x0 = rng.integers(plan.x.min_int, plan.x.max_int + 1, 300)
    x1 = rng.integers(plan.x.min_int, plan.x.max_int + 1, 300)
    want = evaluate(plan, x0, x1, divider="fixed")
    assert [ev(int(a), int(b)) for a, b in zip(x0, x1)] == want.tolist()


def test_bad_divider():
    assert DIVIDERS == ("binary32", "fixed")
    with pytest.raises(ValueError, match="divider must be one of binary32, fixed"):
        check_divider("float")
    plan = controller_plan(paper_controller(n=8, t=4))
    with pytest.raises(ValueError, match="divider"):
        evaluate(plan, [0], [0], divider="x")
    with pytest.raises(ValueError, match="divider"):
        MemoTSFIM(plan=plan, divider="x")


def test_cli_mse_and_eval_take_the_divider(tmp_path, capsys):
    assert golden_main(["mse", "--n", "8", "--t", "4", "--divider", "fixed", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"divider": "fixed"' in out
    src = tmp_path / "in.csv"
    src.write_text("x0,x1\n0.25,-0.5\n0.9,0.9\n")
    dst = tmp_path / "out.csv"
    assert golden_main(["eval", "--n", "16", "--t", "10", "--divider", "fixed", "--in",
                        str(src), "--out", str(dst)]) == 0
    plan = controller_plan(paper_controller(n=16, t=10))
    rows = dst.read_text().splitlines()[1:]
    x0, x1 = [int(r.split(",")[0]) for r in rows], [int(r.split(",")[1]) for r in rows]
    assert [int(r.split(",")[2]) for r in rows] == \
        evaluate(plan, x0, x1, divider="fixed").tolist()
    assert golden_main(["mse", "--table", "--divider", "fixed"]) == 2
