"""The active-rule precondition (golden.general.active: three overlapping MFs are refused, with
the input, the raw input and the MFs) on v1 controllers, checked against the golden model's own
degrees (golden.general.model.degree at every raw input), and ``--rules active`` of ``python -m
golden``."""

import warnings

import numpy as np
import pytest

from golden.general.system import MF
from golden.spec import SpecWarning, as_v1, paper_v1, v1_controller
from golden.general.active import active_cells, active_violation
from golden.general.convert import controller_plan
from golden.general.plan import make_general_plan
from golden.general.random_system import random_active_grid_system, random_grid_system
from golden.general.model import degree, evaluate_pair


def _all_pairs(plan):
    xs = np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64)
    x0, x1 = np.meshgrid(xs, xs, indexing="ij")
    return x0.ravel(), x1.ravel()


def _most_nonzero(plan):
    """The most MFs of one input non-zero at one raw input, over every raw input (exhaustive)."""
    xs = np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64)
    return max(int(np.stack([degree(mf, xs, plan=plan) > 0 for mf in ip.mfs]).sum(axis=0).max())
               for ip in plan.inputs)


@pytest.mark.parametrize("t", [4, 10])
def test_paper_holds_n8(t):
    spec = paper_v1(n=8, t=t)
    plan = controller_plan(spec.system)
    assert _most_nonzero(plan) == 2 and active_violation(plan) is None


def _paper_with(mfs0):
    base = paper_v1(n=8, t=4)
    f0 = len(mfs0)
    rows = lambda v: tuple(tuple(v for _ in range(len(base.mfs1))) for _ in range(f0))
    return base.replace(mfs0=tuple(mfs0), a=rows(1 / 16), b=rows(1 / 16), c=rows(0.0))


def test_three_overlapping_mfs_are_refused_with_the_interval():
    base = paper_v1(n=8, t=4)
    mfs = list(base.mfs0)
    # SN widened to (-0.75, -0.25, 0): on (-0.75, -0.5) LN, MN and SN are all non-zero
    mfs[2] = MF("SN", "tri", (-0.75, -0.25, 0.0))
    msg = active_violation(controller_plan(_paper_with(mfs).system))
    assert msg is not None and "\n" not in msg
    assert "input 'x0'" in msg and "LN, MN, SN" in msg and "--rules all" in msg
    # the first raw input where the three overlap: just above -0.75
    assert "raw input -191 (x = -0.74609375)" in msg
    # x1 is untouched: only input x0 is named
    assert "'x1'" not in msg


def test_overlap_on_input1_is_named():
    base = paper_v1(n=8, t=4)
    mfs = list(base.mfs1)
    # SP widened to (-0.25, 0.25, 0.75): SN, ZZ, SP overlap on (-0.25, 0) (the first such
    # interval; ZZ, SP, MP also overlap on (0.25, 0.5))
    mfs[4] = MF("SP", "tri", (-0.25, 0.25, 0.75))
    msg = active_violation(controller_plan((base.replace(mfs1=tuple(mfs))).system))
    assert msg is not None and "input 'x1'" in msg and "SN, ZZ, SP" in msg
    assert "(x = -0.24609375)" in msg and "'x0'" not in msg


def test_touching_supports_are_allowed_and_outside_domain_ignored():
    # feet that only touch (open supports) are fine; a triple overlap beyond [-1, 1) is never
    # reached by an input and is not a violation
    mfs = [MF("A", "rt", (-3.0, -2.0)),
           MF("B", "tri", (-3.0, -1.0, 0.0)),
           MF("C", "tri", (-2.5, 0.0, 1.0)),
           MF("D", "lt", (0.0, 1.0))]
    # A, B, C overlap on (-2.5, -2): outside the domain. B and C on (-1, 0), C and D on (0, 1).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = controller_plan(_paper_with(mfs).system)
    assert active_violation(plan) is None
    assert _most_nonzero(plan) == 2
    # A's end moved into the domain: A = rt(-3, -0.5) overlaps B and C on (-1, -0.5)
    mfs[0] = MF("A", "rt", (-3.0, -0.5))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = controller_plan(_paper_with(mfs).system)
    msg = active_violation(plan)
    # the first raw input of the domain, x = -1, is inside (-3, -0.5) of A's ramp
    assert msg is not None and "(x = -1.0)" in msg and "A, B, C" in msg


def test_random_active_specs_hold_and_random_specs_mostly_do_not():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        assert all(active_violation(make_general_plan(random_active_grid_system(s))) is None
                   for s in range(50))
        broken = sum(active_violation(make_general_plan(random_grid_system(s))) is not None
                     for s in range(20))
    assert broken >= 10        # the precondition check does refuse overlapping triangles


def test_gaps_give_zero():
    # a gap between two MFs of x0: no rule fires there, and the golden model gives the output's
    # MID, 0 (the output's range is [-1, 1]; the consequents reach 1.25, its scale is 2)
    mfs = [MF("A", "rt", (-0.5, -0.25)), MF("B", "lt", (0.25, 0.5))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        base = paper_v1(n=8, t=4)
        spec = v1_controller(n=8, t=4, mfs0=tuple(mfs), mfs1=base.mfs1,
                              a=[[0.5] * 7] * 2, b=[[0.25] * 7] * 2, c=[[0.5] * 7] * 2)
        plan = controller_plan(spec.system)
    assert active_violation(plan) is None
    x0, x1 = _all_pairs(plan)
    got = evaluate_pair(plan, x0, x1, divider="binary32")
    assert np.all(got[(x0 > -64) & (x0 < 64)] == 0)
    assert np.count_nonzero(got[(x0 <= -64) | (x0 >= 64)]) > 1000


def test_cli_eval_and_mse_rules_active(tmp_path, capsys):
    from golden.cli import main

    src = tmp_path / "in.csv"
    rng = np.random.default_rng(2)
    src.write_text("x0,x1\n" + "".join(f"{a!r},{b!r}\n" for a, b in
                                       rng.uniform(-1.1, 1.1, size=(300, 2))))
    outs = {}
    for rules in ("all", "active"):
        dst = tmp_path / f"{rules}.csv"
        assert main(["eval", "--n", "12", "--t", "6", "--in", str(src), "--out", str(dst),
                     "--rules", rules]) == 0
        outs[rules] = dst.read_text()
    assert outs["all"] == outs["active"] and outs["all"].count("\n") == 301
    assert main(["mse", "--n", "8", "--t", "4", "--rules", "active", "--json"]) == 0
    capsys.readouterr()
    # a spec with three overlapping MFs: one line, exit status 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        (tmp_path / "bad.toml").write_text(as_v1(random_grid_system(0, n=8, t=4))
                                           .text)
    for cmd in (["eval", "--spec", str(tmp_path / "bad.toml"), "--in", str(src), "--out", "-"],
                ["mse", "--spec", str(tmp_path / "bad.toml")]):
        assert main(cmd + ["--rules", "active"]) == 2
        # one error line (the eval input's clamping warning may stand before it)
        errors = [line for line in capsys.readouterr().err.splitlines() if ": error: " in line]
        assert len(errors) == 1 and "--rules all" in errors[0] and "input 'x0'" in errors[0]


@pytest.mark.parametrize("seed", range(6))
def test_random_active_specs_have_two_mfs_at_most_everywhere(seed):
    """What the precondition promises, checked on the golden model's degrees at every raw
    input (N = 8): at most two non-zero MFs per input value; and the general machine's
    precondition (adjacent pairs, the full grid) holds too, with 4 cells."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = make_general_plan(random_active_grid_system(seed, n=8))
    assert _most_nonzero(plan) <= 2
    assert active_violation(plan) is None and active_cells(plan) == 4
