"""The closed loop of docs/spec.md §6 (golden.closed_loop) and the ``robot`` command (golden.robot)."""

import argparse
import json
import math

import numpy as np
import pytest

from golden import fuzzypi
from golden.general.model import evaluate_pair
from golden.closed_loop import ClosedLoop, FloatLoop, GoldenLoop, degrees_to_raw, simulate
from golden.metrics import segment_metrics
from golden.scenario import joint_plans
from golden.tsfim_memo import MemoTSFIM
from golden.plant import OmniArm, sensor_degrees
from golden.quantise import to_fixed
from golden.setpoints import SETPOINTS_DEG, TORQUE_LIMITS_NM

SHORT = 2000            # 0.02 s


def sensed_raw(traj, a, plans):
    """(ysp, y) raw [sM.N] of every recorded sample of arm a, by the vectorised golden to_fixed."""
    fmt = plans[0].ipm.y
    y = to_fixed(traj.theta_deg[:, a, :], fmt)
    n = np.arange(traj.start, traj.start + traj.samples)
    sp = np.array(SETPOINTS_DEG).T[n // 200_000]
    return to_fixed(sp, fmt), y


def test_joint_plans_follow_spec_section_6():
    for n in (12, 16):
        plans = joint_plans(n=n)
        for plan, (lo, hi) in zip(plans, TORQUE_LIMITS_NM):
            assert plan.ipm.kp_q == 2000 << n
            assert plan.ipm.ki_q == round(0.1 * 2 ** n)
            assert plan.system.fuzzypi["ymax"] == 180.0 and plan.ipm.m == n + 9
            assert (plan.im.vmin_q, plan.im.vmax_q) == (math.floor(lo * 2 ** n + 0.5),
                                                        math.floor(hi * 2 ** n + 0.5))


def test_degrees_to_raw_equals_to_fixed():
    fmt = joint_plans(n=12)[0].ipm.y
    rng = np.random.default_rng(3)
    ties = (rng.integers(-2 ** 20, 2 ** 20, 500) + 0.5) / 2 ** 12     # exact half LSBs
    values = np.concatenate([rng.uniform(-300, 300, 2000), ties, [-256.0, 255.99999,
                            -256.0001, 256.0, 1e9, -1e9, 0.0, -0.0, 2 ** -13, -2 ** -13]])
    expected = to_fixed(values, fmt).tolist()
    got = [degrees_to_raw(float(v), lo=fmt.min_int, hi=fmt.max_int, scale=2.0 ** 12)
           for v in values]
    assert got == expected
    assert degrees_to_raw(math.inf, lo=-5, hi=5, scale=1.0) == 5
    assert degrees_to_raw(-math.inf, lo=-5, hi=5, scale=1.0) == -5
    with pytest.raises(ValueError, match="finite"):
        degrees_to_raw(math.nan, lo=-5, hi=5, scale=1.0)


@pytest.mark.parametrize("n", [12, 16])
def test_memo_equals_golden_evaluate(n):
    plan = joint_plans(n=n)[0].tsfim
    memo = MemoTSFIM(plan=plan, block=64)
    rng = np.random.default_rng(n)
    lo, hi = -(1 << n), (1 << n) - 1
    x0 = np.concatenate([rng.integers(lo, hi + 1, 300), [lo, hi, lo, hi, 0]])
    x1 = np.concatenate([rng.integers(-200, 200, 150), rng.integers(lo, hi + 1, 150),
                         [lo, hi, hi, lo, 0]])
    got = [memo(int(a), int(b)) for a, b in zip(x0, x1)]
    assert got == evaluate_pair(plan, x0, x1, divider="binary32").tolist()
    assert memo.evaluated == memo.blocks * 64
    with pytest.raises(ValueError, match="x0, x1 must be in"):
        memo(hi + 1, 0)
    with pytest.raises(ValueError, match="power of two"):
        MemoTSFIM(plan=plan, block=48)


@pytest.fixture(scope="module")
def early():
    """N = 12 and 16 together, the first 0.02 s (large errors, saturated X1)."""
    loop = ClosedLoop(resolutions=(12, 16))
    return loop, loop.run(SHORT)


@pytest.fixture(scope="module")
def settling():
    """N = 12 and 16 from 0.1 s to 0.11 s (X1 of joints 2, 3 unsaturated, ED of a few LSBs)."""
    loop = ClosedLoop(resolutions=(12, 16))
    loop.run(10_000, record=False)
    registers = loop.registers
    return loop, registers, loop.run(SHORT // 2)


def check_against_run3(loop, traj, registers=None):
    for a, plans in enumerate(loop.plans):
        ysp, y = sensed_raw(traj, a, plans)
        states = None
        if registers is not None:
            states = [fuzzypi.FuzzyPIState(e, r) for e, r in registers[a]]
        out = fuzzypi.run3(plans, ysp, y, states=states)
        assert np.array_equal(out["r"], traj.r_raw[:, a, :])
        assert np.array_equal(traj.torque_nm[:, a, :], out["r"] * 2.0 ** -plans[0].n)
        yield out


def test_fast_loop_controllers_equal_the_golden_model_from_rest(early):
    loop, traj = early
    outs = list(check_against_run3(loop, traj))
    # the stretch must exercise both saturated and unsaturated X0, and the torque limits
    x0 = outs[1]["x0"]
    assert (np.abs(x0) < 2 ** 16 - 1).any() and (np.abs(x0) >= 2 ** 16 - 1).any()
    assert (np.abs(outs[1]["r"]) == loop.plans[1][0].im.vmax_q).any()


def test_fast_loop_controllers_equal_the_golden_model_while_settling(settling):
    loop, registers, traj = settling
    outs = list(check_against_run3(loop, traj, registers))
    for out, n in zip(outs, loop.resolutions):
        x1 = out["x1"]
        assert (np.abs(x1[:, 1:]) < (1 << n) - 1).all()     # joints 2, 3: X1 unsaturated
        assert len(set(out["x0"].ravel().tolist())) > 3


def test_run_equals_sample_by_sample_steps():
    fused = ClosedLoop(resolutions=(12, 16))
    traj = fused.run(300)
    stepped = ClosedLoop(resolutions=(12, 16))
    rs = [stepped.step() for _ in range(300)]
    assert np.array_equal(np.array(rs), traj.r_raw)
    assert np.array_equal(stepped.theta_deg, fused.theta_deg)
    assert stepped.registers == fused.registers


def test_loop_is_deterministic_and_resets(early):
    _, traj = early
    again = ClosedLoop(resolutions=(12, 16))
    first = again.run(SHORT)
    assert np.array_equal(first.theta_deg, traj.theta_deg)
    assert np.array_equal(first.r_raw, traj.r_raw)
    again.reset()
    assert again.sample == 0 and again.registers == (((0, 0),) * 3,) * 2
    second = again.run(SHORT)
    assert np.array_equal(second.theta_deg, traj.theta_deg)
    assert np.array_equal(second.r_raw, traj.r_raw)


def test_an_arm_does_not_depend_on_the_batch(early):
    _, traj = early
    alone = ClosedLoop(resolutions=(16,)).run(SHORT)
    assert np.array_equal(alone.theta_deg[:, 0], traj.theta_deg[:, 1])
    assert np.array_equal(alone.r_raw[:, 0], traj.r_raw[:, 1])


def test_torque_of_sample_n_acts_over_step_n_to_n_plus_1():
    loop = GoldenLoop(n=14)
    arm = OmniArm(batch=1)
    assert loop.latency == 0
    for _ in range(50):
        ysp, y = loop.sensor()
        lsb = 2.0 ** -14
        # y(n) is theta(n) of the plant rounded to [sM.N]
        fmt = loop.plans[0].ipm.y
        assert list(y) == to_fixed(sensor_degrees(arm.theta[0]), fmt).tolist()
        assert list(ysp) == to_fixed(np.array(SETPOINTS_DEG)[:, 0], fmt).tolist()
        r = loop.control(ysp, y)
        loop.apply(r)
        arm.step(np.array([r]) * lsb)
        assert np.array_equal(loop.theta_deg, sensor_degrees(arm.theta[0]))


def test_golden_loop_accepts_an_external_torque_and_checks_its_use():
    loop = GoldenLoop(n=12)
    ysp, y = loop.sensor()
    with pytest.raises(RuntimeError, match="before apply"):
        loop.apply((0, 0, 0))
    r = loop.control(ysp, y)
    with pytest.raises(RuntimeError, match="already called"):
        loop.control(ysp, y)
    vmax = loop.plans[1].im.vmax_q
    with pytest.raises(ValueError, match=r"r\[0\]\[1\] must be in"):
        loop.apply((0, vmax + 1, 0))
    loop.apply((0, 0, 0))                 # a torque other than the golden one is applied as is
    assert loop.sample == 1
    # no torque: only gravity moves the arm, and only joint 2 (g3 = p9 sin θ3 = 0 at θ3 = 0)
    assert np.array_equal(loop.theta_deg[[0, 2]], [0.0, 0.0]) and loop.theta_deg[1] != 0.0
    assert r != (0, 0, 0)
    with pytest.raises(ValueError, match="ysp and y must be raw"):
        loop.control((0, 0, 0), (0, 1 << 30, 0))


def test_golden_loop_controller_equals_run3_on_a_synthetic_stream():
    # near equilibrium: small errors (X1 unsaturated), differences of a few LSBs
    loop = GoldenLoop(n=16)
    plans = loop.plans
    rng = np.random.default_rng(7)
    ysp = np.tile(to_fixed(np.array([10.0, 20.0, -30.0]), plans[0].ipm.y), (400, 1))
    y = ysp - np.cumsum(rng.integers(-40, 41, (400, 3)), axis=0)
    rs = []
    for i in range(400):
        r = loop.control(ysp[i].tolist(), y[i].tolist())
        loop.apply(r)
        rs.append(r)
    assert np.array_equal(np.array(rs), fuzzypi.run3(plans, ysp, y)["r"])


def test_float_and_fixed_loops_agree_at_high_n(early):
    _, traj = early
    fl = FloatLoop().run(SHORT)
    # the 2^-16-degree sensor and 2^-16 N·m torque steps move the fixed loop away from the
    # float64 one by far less than 0.01 degree over 0.02 s
    assert np.abs(fl.theta_deg[:, 0] - traj.theta_deg[:, 1]).max() < 0.01
    assert np.abs(fl.theta_deg[:, 0] - traj.theta_deg[:, 0]).max() < 0.1
    assert fl.r_raw is None and fl.labels == ("float64",)


def test_float_loop_controller_is_the_float_fuzzy_pi():
    # the compiled float64 controller against golden.general.reference.FloatFuzzyPI on the
    # angles the loop recorded: the same operations in the same order, so the same bits
    from golden.general.reference import FloatFuzzyPI

    loop = FloatLoop()
    samples = 10_000                        # 0.1 s: every joint leaves its torque limit
    traj = loop.run(samples)
    ref = FloatFuzzyPI(system=loop.systems)
    sp = np.array(SETPOINTS_DEG).T[np.arange(samples) // 200_000]
    out = ref.run(sp, traj.theta_deg[:, 0, :])
    assert np.array_equal(traj.torque_nm[:, 0, :], out["r"])
    # the stretch sees torques inside the limits and unsaturated x0 on every joint
    inside = np.abs(out["r"]) < np.array(TORQUE_LIMITS_NM)[:, 1]
    assert inside.any(axis=0).all() and (np.abs(out["x0"]) < 1).any(axis=0).all()
    assert loop.registers == tuple(zip(out["e"][-1].tolist(), out["r"][-1].tolist()))
    more = loop.run(10)                     # the run goes on from the same state
    out = ref.run(np.tile(sp[-1], (10, 1)), more.theta_deg[:, 0, :])
    assert np.array_equal(more.torque_nm[:, 0, :], out["r"])


def test_pairwise_sum_is_numpys_order():
    from golden.loop_kernels import pairwise_sum

    rng = np.random.default_rng(11)
    for n in list(range(40)) + [49, 63, 64, 65, 127, 128, 129, 200, 256, 300]:
        a = rng.normal(size=n + 3) * np.exp(rng.normal(size=n + 3) * 8)
        assert pairwise_sum(a, 3, n) == np.add.reduce(a[3:])
    # an order that shows: left to right this is 1, in numpy's eight partial sums 0
    a = np.array([1e16, 1.0, -1e16, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert sum(a.tolist()) == 1.0 and pairwise_sum(a, 0, 8) == np.add.reduce(a) == 0.0


def test_segment_metrics_by_hand():
    sp = np.array([[10.0, 0.0, 0.0], [5.0, 5.0, -5.0], [1.0, 2.0, 3.0]])
    per, window = 4, 2
    th = np.zeros((10, 3))      # segment 2 holds only 2 samples
    # joint 1: rises to 11 (overshoot 1), ends at 10.5; then falls to -0.25 (overshoot 0.25)
    th[:4, 0] = [2.0, 11.0, 9.0, 10.5]
    th[4:8, 0] = [5.0, -0.25, 0.5, 0.0]
    th[8:, 0] = [0.0, 1.0]        # set point unchanged: largest excursion either way
    # joint 2: unchanged set point in segment 1; never passes it in segment 0
    th[:4, 1] = [1.0, 3.0, 4.0, 4.5]
    th[4:8, 1] = [5.5, 4.0, 5.0, 5.0]
    th[8:, 1] = [0.0, -6.0]
    # joint 3: steps up every segment
    th[:4, 2] = [0.5, 1.0, 1.0, 1.0]
    th[4:8, 2] = [2.5, 2.0, 2.0, 2.0]
    th[8:, 2] = [3.0, 3.0]
    m = segment_metrics(th, setpoints_deg=sp, per_segment=per, window=window)
    assert m["final_error_deg"] == [[-0.5, 0.0, -1.0], [0.5, 0.0, 1.0], [0.0, 0.0, 0.0]]
    assert m["rms_error_deg"][0] == pytest.approx([math.sqrt((1 + 0.25) / 2),
                                                   math.sqrt((0.25 + 0) / 2), math.sqrt(0.5)])
    assert m["rms_error_deg"][1] == pytest.approx([math.sqrt((1 + 0.25) / 2), 0.0,
                                                   math.sqrt((25 + 1) / 2)])
    assert m["overshoot_deg"] == [[1.0, 0.25, 1.0], [0.0, 1.0, 1.0], [0.0, 0.5, 0.0]]
    # a run that stops before a segment gives None there
    m = segment_metrics(th[:3], setpoints_deg=sp, per_segment=per, window=window)
    assert m["final_error_deg"][0] == [1.0, None, None]
    with pytest.raises(ValueError, match="theta_deg must have shape"):
        segment_metrics(th[:, :2], setpoints_deg=sp)
    with pytest.raises(ValueError, match="window must be in"):
        segment_metrics(th, setpoints_deg=sp, per_segment=4, window=5)


def test_simulate_shapes_and_errors():
    out = simulate(resolutions=(12,), float64=True, duration=0.001)["results"]
    assert sorted(out) == ["12", "float64"]
    for r in out.values():
        assert r["samples"] == 100
        for key in ("final_error_deg", "rms_error_deg", "overshoot_deg"):
            assert len(r[key]) == 3 and all(len(row) == 5 for row in r[key])
            assert all(row[0] is not None and row[1:] == [None] * 4 for row in r[key])
        assert r["wall_time_s"] > 0
    assert out["12"]["tsfim_evaluated"] > 0 and "tsfim_evaluated" not in out["float64"]
    with pytest.raises(ValueError, match="duration must be in"):
        simulate(duration=11)
    with pytest.raises(ValueError, match="whole number of samples"):
        simulate(duration=1.5e-5)
    with pytest.raises(ValueError, match="N must be in"):
        simulate(resolutions=(3,))
    with pytest.raises(ValueError, match="must not repeat"):
        simulate(resolutions=(12, 12))
    with pytest.raises(ValueError, match="nothing to run"):
        simulate(resolutions=())


def robot_args(argv):
    from golden.robot import add_robot_parser

    parser = argparse.ArgumentParser()
    add_robot_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["robot"] + argv)


def test_robot_command_json(capsys):
    from golden.robot import main_robot

    args = robot_args(["--n", "12", "14", "16", "--duration", "0.001", "--float", "--json"])
    assert main_robot(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert sorted(data) == ["12", "14", "16", "float64"]
    # 1 ms after the start the arm has barely moved: error = set point - angle ~ set point
    for j in range(3):
        assert data["14"]["final_error_deg"][j][0] == pytest.approx(SETPOINTS_DEG[j][0], abs=1)
    assert data["12"]["wall_time_s"] == data["16"]["wall_time_s"]      # one shared loop


def test_robot_command_rejects_bad_parameters():
    from golden.cli import CLIError
    from golden.robot import main_robot

    with pytest.raises(CLIError, match="N must be in"):
        main_robot(robot_args(["--n", "30", "--duration", "0.001"]))
    with pytest.raises(CLIError, match="duration"):
        main_robot(robot_args(["--duration", "20"]))
    with pytest.raises(CLIError, match="do not go together"):
        main_robot(robot_args(["--json", "--report"]))


def test_robot_report_files(tmp_path, capsys):
    from golden.robot import PLOT_FILES, main_robot

    args = robot_args(["--n", "12", "16", "--duration", "0.002", "--report",
                       "--out-dir", str(tmp_path)])
    assert main_robot(args) == 0            # a short run has no acceptance verdict
    text = (tmp_path / "robot.md").read_text()
    assert "| N = 16 | θ3 |" in text and "Wall time" in text and "Python" in text
    for name in PLOT_FILES:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in text


def test_loop_bench_compares_the_generated_controllers():
    """tb.loop's check: the generated three-joint top states the golden loop's systems and
    IPM/IM formats; a top with the joints' limits swapped is refused, naming the joint."""
    from hdl_gen.generate import build
    from tb.loop.cocotb_loop import check_same_controllers

    meta = json.loads(json.dumps(build("fuzzypi3", "oneshot", n=12, t=10).meta))
    plans = GoldenLoop(n=12, t=10).plans
    check_same_controllers(meta, plans)
    with pytest.raises(AssertionError, match="joint 0"):
        check_same_controllers(meta, (plans[1], plans[2], plans[0]))
