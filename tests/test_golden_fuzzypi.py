"""The sample-level Fuzzy-PI model (golden.fuzzypi): IPM, IM, state and invalid-sample hold."""

import numpy as np
import pytest

from golden import controller_system_plan, paper_controller
from golden.fuzzypi import RUN_KEYS, FuzzyPIState, FuzzyPIStepper, im, ipm, run, run3
from golden.general.convert import controller_plan
from golden.general.model import evaluate_pair


def small_gain_plan(**kw):
    # N = 8: kp = 0.5 -> kp_q = 128, ki = 0.25 -> ki_q = 64; vmax = 0.2 -> rhu(51.2) = 51
    args = dict(n=8, t=4, kp=0.5, ki=0.25, vmin=-0.2, vmax=0.2)
    args.update(kw)
    return controller_system_plan(paper_controller(**args))


def test_plan_constants_used_by_the_hand_values():
    plan = small_gain_plan()
    assert (plan.ipm.kp_q, plan.ipm.ki_q) == (128, 64)
    assert (plan.im.vmin_q, plan.im.vmax_q) == (-51, 51)


def test_ipm_rounding_and_saturation_by_hand():
    plan = small_gain_plan()
    ysp = np.array([3, 3, 0, 0, 1000, 2000, -2000])
    y = np.array([0, 6, 0, 3, 0, 0, 0])
    out = run(plan, ysp, y)
    # E  = YSP - Y:            3, -3,  0, -3, 1000, 2000, -2000
    # ED = E - E_prev:         3, -6,  3, -3, 1003, 1000, -4000
    assert out["e"].tolist() == [3, -3, 0, -3, 1000, 2000, -2000]
    assert out["ed"].tolist() == [3, -6, 3, -3, 1003, 1000, -4000]
    # X0 = sat(rhu(128 ED, 8)): 1.5 -> 2, -3 -> -3, 1.5 -> 2, -1.5 -> -1 (half up),
    #      501.5 -> 502 -> 255, 500 -> 255, -2000 -> -256
    assert out["x0"].tolist() == [2, -3, 2, -1, 255, 255, -256]
    # X1 = sat(rhu(64 E, 8)): 0.75 -> 1, -0.75 -> -1, 0, -0.75 -> -1, 250, 500 -> 255, -256
    assert out["x1"].tolist() == [1, -1, 0, -1, 250, 255, -256]
    assert np.array_equal(out["vd"], evaluate_pair(plan.tsfim, out["x0"],
                                                   out["x1"], divider="binary32"))


def test_ipm_function_and_no_overflow_with_large_gains():
    # N = 20, kp close to the 2^16 limit, ED over its whole [s(M+2).N] range: the products need
    # ~70 bits; compare with Python integers
    plan = controller_system_plan(paper_controller(n=20, t=4, kp=65535.75, ki=65535.5))
    p = plan.ipm
    rng = np.random.default_rng(4)
    ed = np.concatenate([rng.integers(p.ed.min_int, p.ed.max_int + 1, 3000),
                         rng.integers(-40, 41, 3000), [p.ed.min_int, p.ed.max_int, 0]])
    e = np.clip(ed, p.e.min_int, p.e.max_int)
    x0, x1 = ipm(p, e, ed)
    lo, hi = -(2**20), 2**20 - 1

    def exact(k, v):
        return [min(max((k * int(u) + (1 << 19)) >> 20, lo), hi) for u in v]

    assert x0.tolist() == exact(p.kp_q, ed)
    assert x1.tolist() == exact(p.ki_q, e)


def test_im_saturating_accumulator_by_hand():
    plan = small_gain_plan()
    # V = VD + R_prev, R = sat(V, -51, 51); the accumulator keeps the saturated R
    v, r = im(plan.im, [30, 30, -200, 10, 0])
    assert v.tolist() == [30, 60, -149, -41, -41]
    assert r.tolist() == [30, 51, -51, -41, -41]
    v, r = im(plan.im, [5], r_prev=50)
    assert (v.tolist(), r.tolist()) == ([55], [51])


def test_run_integrates_vd_with_limits():
    plan = small_gain_plan()
    ysp = np.full(8, 2000)                # x1 saturates at 255, x0 too on the first sample
    y = np.zeros(8, dtype=np.int64)
    out = run(plan, ysp, y)
    vd = out["vd"]
    r_expected, acc = [], 0
    for d in vd.tolist():
        acc = min(max(acc + d, -51), 51)
        r_expected.append(acc)
    assert out["r"].tolist() == r_expected
    assert out["r"][-1] == 51


def test_invalid_samples_hold_and_do_not_advance_state():
    plan = small_gain_plan()
    ysp = np.array([3, 999, 999, 3, 0, -999, 0, 5])
    y = np.array([0, -999, 7, 6, 0, 999, 3, 0])
    valid = np.array([1, 0, 0, 1, 1, 0, 1, 1], dtype=bool)
    out = run(plan, ysp, y, valid)
    # valid samples see E = 3, -3, 0, -3, 5 and E_prev of the previous *valid* sample
    assert out["e"].tolist() == [3, 3, 3, -3, 0, 0, -3, 5]
    assert out["ed"].tolist() == [3, 3, 3, -6, 3, 3, -3, 8]
    # the valid samples are exactly the run of the valid samples alone
    compact = run(plan, ysp[valid], y[valid])
    for key in RUN_KEYS:
        assert np.array_equal(out[key][valid], compact[key]), key
        # every invalid sample repeats the previous sample's value (the strobe itself aside)
        idx = np.flatnonzero(~valid)
        if key != "valid":
            assert np.array_equal(out[key][idx], out[key][idx - 1]), key
    assert out["valid"].tolist() == valid.tolist()


def test_leading_invalid_samples_show_the_reset_state():
    plan = small_gain_plan()
    out = run(plan, [100, 100, 3], [0, 0, 0], valid=[0, 0, 1])
    for key in ("e", "ed", "x0", "x1", "vd", "v", "r"):
        assert out[key][:2].tolist() == [0, 0], key
    assert out["e"][2] == 3 and out["ed"][2] == 3
    none = run(plan, [5, 6], [0, 0], valid=[False, False])
    assert all(none[k].tolist() == [0, 0] for k in ("e", "r", "vd"))


def test_state_carries_over_between_calls():
    plan = controller_system_plan(paper_controller(n=12, t=8))
    rng = np.random.default_rng(2)
    ysp = rng.integers(-(90 << 12), 90 << 12, 400)
    y = rng.integers(-(90 << 12), 90 << 12, 400)
    valid = rng.random(400) < 0.7
    whole = run(plan, ysp, y, valid)
    st = FuzzyPIState()
    a = run(plan, ysp[:150], y[:150], valid[:150], state=st)
    b = run(plan, ysp[150:], y[150:], valid[150:], state=st)
    for key in RUN_KEYS:
        assert np.array_equal(np.concatenate([a[key], b[key]]), whole[key]), key
    last = np.flatnonzero(valid)[-1]
    assert (st.e_prev, st.r_prev) == (int(whole["e"][last]), int(whole["r"][last]))


def test_run3_is_three_independent_controllers():
    specs = [paper_controller(n=12, t=8, vmin=-v, vmax=v) for v in (0.2, 0.35, 0.2)]
    plans = [controller_system_plan(s) for s in specs]
    rng = np.random.default_rng(3)
    ysp = rng.integers(-(45 << 12), 45 << 12, (300, 3))
    y = rng.integers(-(45 << 12), 45 << 12, (300, 3))
    valid = rng.random(300) < 0.8
    out = run3(plans, ysp, y, valid)
    per_joint = rng.random((300, 3)) < 0.5
    out2 = run3(plans, ysp, y, per_joint)
    for j in range(3):
        one = run(plans[j], ysp[:, j], y[:, j], valid)
        two = run(plans[j], ysp[:, j], y[:, j], per_joint[:, j])
        for key in RUN_KEYS:
            assert np.array_equal(out[key][:, j], one[key])
            assert np.array_equal(out2[key][:, j], two[key])
    assert out["r"].shape == (300, 3)


def test_run_validation():
    plan = small_gain_plan()
    top = plan.ipm.y.max_int
    with pytest.raises(ValueError, match="ysp must be in"):
        run(plan, [top + 1], [0])
    with pytest.raises(TypeError, match="y must be raw integers"):
        run(plan, [0], [0.5])
    with pytest.raises(ValueError, match="same length"):
        run(plan, [0, 1], [0])
    with pytest.raises(ValueError, match="valid must have shape"):
        run(plan, [0, 1], [0, 1], valid=[1])
    with pytest.raises(ValueError, match="valid must hold only 0/1"):
        run(plan, [0, 1], [0, 1], valid=[1, 2])
    with pytest.raises(TypeError, match="plan must be a GeneralControllerPlan"):
        run(plan.tsfim, [0], [0])
    with pytest.raises(TypeError, match="plan must be a GeneralControllerPlan"):
        FuzzyPIStepper(plan=plan.ipm)
    with pytest.raises(ValueError, match="3 GeneralControllerPlans"):
        run3([plan, plan], np.zeros((2, 3), int), np.zeros((2, 3), int))
    with pytest.raises(ValueError, match=r"shape \(S, 3\)"):
        run3([plan] * 3, np.zeros((2, 2), int), np.zeros((2, 2), int))


@pytest.mark.parametrize("seed", range(6))
def test_stepper_agrees_with_run(seed):
    import dataclasses

    from golden.general.random_system import random_grid_system
    from golden.tsfim_memo import MemoTSFIM

    spec = (random_grid_system(seed, n=[12, 8, 16, 10, 20, 6][seed]) if seed
            else paper_controller(n=12, t=10))
    spec = dataclasses.replace(spec, fuzzypi=dict(spec.fuzzypi, kp=[2000.0, 3.0, 0.7][seed % 3],
                                                  ki=[0.1, 1.5, 0.02][seed % 3]))
    plan = controller_system_plan(spec)
    n = spec.n
    rng = np.random.default_rng(seed)
    s = 1500
    # slowly moving measurements around a set point, so the TS-FIM sees unsaturated inputs
    ysp = np.repeat(rng.integers(-(30 << n), 30 << n, 5), s // 5)
    step = max(2, int(2**n / (2 * spec.fuzzypi["kp"])))        # Kp * step <= 1/2: x0 unsaturated
    y = np.clip(ysp + np.cumsum(rng.integers(-step, step + 1, s)),
                plan.ipm.y.min_int, plan.ipm.y.max_int)
    valid = rng.random(s) < 0.8
    ref = run(plan, ysp, y, valid)
    # the scalar TS-FIM, and with Kp = 2000 (X0 mostly saturated, few distinct rows, as in the
    # loop of docs/spec.md §6) the memoised one, blocks of 16 samples
    shared = MemoTSFIM(plan=plan, block=16)
    for kw in ({}, {"tsfim": shared}) if seed % 3 == 0 else ({},):
        st = FuzzyPIStepper(plan=plan, **kw)
        rs = []
        for a, b, v in zip(ysp.tolist(), y.tolist(), valid.tolist()):
            rs.append(st.step(a, b, v))
            if v:
                i = len(rs) - 1
                assert st.signals == {k: int(ref[k][i]) for k in RUN_KEYS if k != "valid"}
        assert rs == ref["r"].tolist()
    assert len(set(ref["vd"].tolist())) > 5           # the TS-FIM was exercised
    if seed % 3 == 0:
        blocks = {(a, (b + 2**n) // 16) for a, b in zip(ref["x0"][valid].tolist(),
                                                        ref["x1"][valid].tolist())}
        assert shared.blocks == len(blocks) and shared.evaluated == 16 * len(blocks)
    st.reset()
    assert (st.state.e_prev, st.state.r_prev) == (0, 0)


@pytest.mark.parametrize("seed", range(10))
def test_memo_agrees_with_evaluate(seed):
    import warnings

    from golden.general.random_system import random_grid_system
    from golden.tsfim_memo import MemoTSFIM

    spec = random_grid_system(200 + seed, n=4 + seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plan = controller_plan(spec)
    rng = np.random.default_rng(seed)
    x0 = rng.integers(plan.x.min_int, plan.x.max_int + 1, 400)
    x1 = rng.integers(plan.x.min_int, plan.x.max_int + 1, 400)
    x0[::3] = plan.x.min_int                     # repeated rows: blocks filled once, hit again
    x0[1::7] = 0
    want = evaluate_pair(plan, x0, x1, divider="binary32").tolist()
    memo = MemoTSFIM(plan=plan, block=min(16, 1 << (spec.n + 1)))
    pairs = list(zip(x0.tolist(), x1.tolist()))
    assert [memo(a, b) for a, b in pairs + pairs] == want + want
    assert memo.blocks == len({(a, (b - plan.x.min_int) // memo.block) for a, b in pairs})
    with pytest.raises(ValueError, match="x0, x1 must be in"):
        memo(plan.x.max_int + 1, 0)
    with pytest.raises(ValueError, match="x0, x1 must be in"):
        memo(plan.x.min_int, plan.x.min_int - 1)
    with pytest.raises(ValueError, match="block must be a power of two"):
        MemoTSFIM(plan=plan, block=3)
    with pytest.raises(TypeError, match="two inputs and one output"):
        MemoTSFIM(plan=spec)
