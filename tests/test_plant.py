"""Tests of the Omni-class arm (golden.plant) and the run's set points (golden.setpoints).

The physics checks rebuild the arm from first principles: point masses and rigid bodies whose
kinetic and potential energies are written here from the mechanism, independently of the lumped
parameters p1..p9 of docs/spec.md §6. The inertia matrix, the gravity torque and, through the
Christoffel symbols, the Coriolis matrix of golden.plant must all follow from them.
"""

import math

import numpy as np
import pytest

from golden import plant, setpoints
from golden.plant import OMNI, OmniArm

S = 0.135 / 0.215

# -- the docs/spec.md §6 numbers, typed from it ------------------------------------------------

PHANTOM_VALUES = dict(
    ma=0.0202, mc=0.0249, mbe=0.2359, mdf=0.1906,
    Iaxx=0.4864e-4, Iazz=0.4864e-4, Iayy=0.001843e-4, Icxx=0.959e-4, Icyy=0.959e-4,
    Iczz=0.0051e-4, Ibexx=11.09e-4, Ibeyy=10.06e-4, Ibezz=0.591e-4, Idfxx=7.11e-4,
    Idfyy=0.629e-4, Idfzz=6.246e-4, Ibaseyy=11.87e-4,
)


def test_omni_parameters_follow_spec_scaling():
    for name, value in PHANTOM_VALUES.items():
        scale = 0.25 if name.startswith("m") else 0.25 * S ** 2
        assert getattr(OMNI, name) == pytest.approx(value * scale, rel=1e-15), name
    assert OMNI.l1 == 0.135 and OMNI.l2 == 0.135 and OMNI.l3 == 0.025
    assert OMNI.l5 == pytest.approx(-0.0368 * S, rel=1e-15)
    assert OMNI.l6 == pytest.approx(0.0527 * S, rel=1e-15)
    # The unscaled model keeps the PHANToM 1.5 lengths.
    p15 = plant.PHANTOM_1_5
    assert (p15.l1, p15.l2, p15.l3, p15.l5, p15.l6) == (0.215, 0.170, 0.0325, -0.0368, 0.0527)


def test_lumped_parameters_scale_linearly_with_mass():
    # Every p is linear in the masses and inertias together.
    base = plant.lumped_parameters(OMNI)
    doubled = plant.omni_parameters(mass_scale=0.5, length_scale=S)
    assert np.allclose(plant.lumped_parameters(doubled), 2 * np.array(base), rtol=1e-14)


def test_gravity_off_gives_zero_gravity_terms():
    p = plant.lumped_parameters(OMNI, gravity=0.0)
    assert p.p8 == 0.0 and p.p9 == 0.0


# -- an independent mechanism ----------------------------------------------------------------
# Joint 1 turns the arm plane about the vertical; in that plane, ρ is the distance from the
# vertical axis and h the height above the shoulder. θ2 lifts the upper arm (length l1), θ3
# swings the forearm (hanging straight down at θ3 = 0).

def _points(theta, q=OMNI):
    """(ρ, h) of the point masses ma (forearm centre) and mc (link c centre)."""
    t2, t3 = theta[..., 1], theta[..., 2]
    rho_a = q.l1 * np.cos(t2) + 0.5 * q.l2 * np.sin(t3)
    h_a = q.l1 * np.sin(t2) - 0.5 * q.l2 * np.cos(t3)
    rho_c = 0.5 * q.l1 * np.cos(t2) + q.l3 * np.sin(t3)
    h_c = 0.5 * q.l1 * np.sin(t2) - q.l3 * np.cos(t3)
    return (rho_a, h_a), (rho_c, h_c)


def _kinetic_energy_mechanism(theta, theta_dot, q=OMNI, eps=1e-6):
    """Kinetic energy of the mechanism: point masses ma, mc, rigid bodies a, c, be, df, base."""
    w1, w2, w3 = theta_dot
    # Point masses: v² = ρ̇² + ḣ² + ρ²·θ̇1², ρ̇ and ḣ by central differences along θ̇.
    plus = _points(theta + eps * theta_dot, q)
    minus = _points(theta - eps * theta_dot, q)
    here = _points(theta, q)
    energy = 0.0
    for mass, (rp, hp), (rm, hm), (r0, _) in zip((q.ma, q.mc), plus, minus, here):
        rho_dot, h_dot = (rp - rm) / (2 * eps), (hp - hm) / (2 * eps)
        energy += 0.5 * mass * (rho_dot ** 2 + h_dot ** 2 + (r0 * w1) ** 2)

    # Rigid bodies turning by φ about their x axis (perpendicular to the arm plane) while the
    # plane turns by θ1: ω_body = (φ̇, θ̇1·cos φ, θ̇1·sin φ).
    def body(ixx, iyy, izz, phi, phi_dot):
        return 0.5 * (ixx * phi_dot ** 2 + (iyy * math.cos(phi) ** 2
                                            + izz * math.sin(phi) ** 2) * w1 ** 2)

    t2, t3 = theta[1], theta[2]
    energy += body(q.Ibexx, q.Ibeyy, q.Ibezz, t2, w2)
    energy += body(q.Icxx, q.Icyy, q.Iczz, t2, w2)
    energy += body(q.Iaxx, q.Iayy, q.Iazz, t3, w3)
    energy += body(q.Idfxx, q.Idfyy, q.Idfzz, t3, w3)
    energy += 0.5 * q.Ibaseyy * w1 ** 2
    return energy


def _potential_mechanism(theta, q=OMNI, g=9.81):
    """m·g·h summed over ma, mc, the be counterweight (l5 along the upper arm) and df (l6)."""
    (_, h_a), (_, h_c) = _points(theta, q)
    t2, t3 = theta[..., 1], theta[..., 2]
    return g * (q.ma * h_a + q.mc * h_c + q.mbe * q.l5 * np.sin(t2) + q.mdf * q.l6 * np.cos(t3))


def _grid(count=9):
    values = np.linspace(-math.pi, math.pi, count)
    t1, t2, t3 = np.meshgrid([0.3], values, values, indexing="ij")
    return np.stack([t1.ravel(), t2.ravel(), t3.ravel()], axis=-1)


def test_mass_matrix_is_the_kinetic_energy_of_the_mechanism():
    rng = np.random.default_rng(1)
    for theta in _grid():
        for _ in range(3):
            w = rng.uniform(-3, 3, 3)
            expected = _kinetic_energy_mechanism(theta, w)
            got = 0.5 * w @ plant.mass_matrix(theta) @ w
            assert got == pytest.approx(expected, rel=1e-7)
            assert plant.kinetic_energy(theta, w) == pytest.approx(got, rel=1e-13)


def test_gravity_is_the_gradient_of_the_mechanism_potential():
    h = 1e-6
    for theta in _grid():
        grad = [(_potential_mechanism(theta + h * e) - _potential_mechanism(theta - h * e))
                / (2 * h) for e in np.eye(3)]
        assert np.allclose(plant.gravity_torque(theta), grad, rtol=1e-6, atol=1e-9)
        # V of golden.plant differs from the mechanism's by a constant.
        assert (plant.potential_energy(theta) - _potential_mechanism(theta)
                == pytest.approx(plant.potential_energy(np.zeros(3))
                                 - _potential_mechanism(np.zeros(3)), abs=1e-12))


def test_mass_matrix_symmetric_positive_definite():
    values = np.linspace(-math.pi, math.pi, 37)
    t2, t3 = np.meshgrid(values, values, indexing="ij")
    theta = np.stack([np.zeros_like(t2), t2, t3], axis=-1).reshape(-1, 3)
    m = plant.mass_matrix(theta)
    assert np.array_equal(m, np.swapaxes(m, -1, -2))
    assert m[:, 0, 1].tolist() == m[:, 0, 2].tolist() == [0.0] * len(theta)
    assert np.linalg.eigvalsh(m).min() > 0


def _christoffel_coriolis(theta, theta_dot, h=1e-6):
    """C_kj = Σ_i ½(∂M_kj/∂θ_i + ∂M_ki/∂θ_j − ∂M_ij/∂θ_k)·θ̇_i, by central differences."""
    dm = np.array([(plant.mass_matrix(theta + h * e) - plant.mass_matrix(theta - h * e))
                   / (2 * h) for e in np.eye(3)])          # dm[i] = ∂M/∂θ_i
    c = np.zeros((3, 3))
    for k in range(3):
        for j in range(3):
            c[k, j] = sum(0.5 * (dm[i][k, j] + dm[j][k, i] - dm[k][i, j]) * theta_dot[i]
                          for i in range(3))
    return c


def test_coriolis_matrix_equals_christoffel_symbols_of_mass_matrix():
    rng = np.random.default_rng(2)
    for theta in _grid(7):
        w = rng.uniform(-4, 4, 3)
        expected = _christoffel_coriolis(theta, w)
        assert np.allclose(plant.coriolis_matrix(theta, w), expected, rtol=1e-6, atol=1e-10)


def _skewness(c_matrix, theta, w, h=1e-6):
    """max |N + Nᵀ| / max |Ṁ| for N = Ṁ − 2C, Ṁ by central differences along θ̇."""
    m_dot = (plant.mass_matrix(theta + h * w) - plant.mass_matrix(theta - h * w)) / (2 * h)
    n = m_dot - 2 * c_matrix
    return np.abs(n + n.T).max() / np.abs(m_dot).max()


def test_mdot_minus_2c_is_skew_symmetric():
    rng = np.random.default_rng(3)
    for theta in rng.uniform(-math.pi, math.pi, (50, 3)):
        w = rng.uniform(-4, 4, 3)
        assert _skewness(plant.coriolis_matrix(theta, w), theta, w) < 1e-7


def test_skew_symmetry_check_catches_the_c32_sign_error():
    # The circulating form with +p6·cos(θ2 − θ3)·θ̇2 in C32 must fail the same check.
    rng = np.random.default_rng(4)
    p6 = plant.lumped_parameters().p6
    failures = 0
    for theta in rng.uniform(-math.pi, math.pi, (20, 3)):
        w = rng.uniform(-4, 4, 3)
        wrong = plant.coriolis_matrix(theta, w)
        wrong[2, 1] = -wrong[2, 1]
        assert wrong[2, 1] == pytest.approx(p6 * math.cos(theta[1] - theta[2]) * w[1])
        failures += _skewness(wrong, theta, w) > 1e-3
    assert failures == 20


# -- the integrator ---------------------------------------------------------------------------

def _random_state(rng, batch):
    return (rng.uniform(-math.pi, math.pi, (batch, 3)), rng.uniform(-5, 5, (batch, 3)),
            rng.uniform(-0.35, 0.35, (batch, 3)))


def test_acceleration_matches_general_solve():
    rng = np.random.default_rng(5)
    theta, w, tau = _random_state(rng, 64)
    arm = OmniArm(batch=64, theta=theta, theta_dot=w)
    expected = plant.forward_dynamics(theta, w, tau)
    assert np.allclose(arm.acceleration(tau), expected, rtol=1e-11, atol=1e-9)
    # Without friction.
    arm = OmniArm(batch=64, theta=theta, theta_dot=w, friction=False)
    expected = plant.forward_dynamics(theta, w, tau, friction=False)
    assert np.allclose(arm.acceleration(tau), expected, rtol=1e-11, atol=1e-9)


def test_step_is_semi_implicit_euler():
    # With ts = 1 the update reads directly: θ̇' = θ̇ + θ̈(θ, θ̇), θ' = θ + θ̇'.
    rng = np.random.default_rng(6)
    theta, w, tau = _random_state(rng, 8)
    arm = OmniArm(batch=8, ts=1.0, theta=theta, theta_dot=w)
    acc = plant.forward_dynamics(theta, w, tau)
    new_theta = arm.step(tau)
    assert np.allclose(arm.theta_dot, w + acc, rtol=1e-11, atol=1e-9)
    assert np.allclose(new_theta, theta + arm.theta_dot, rtol=0, atol=1e-12)
    assert np.array_equal(new_theta, arm.theta)
    assert arm.steps == 1 and arm.time == 1.0


def test_arm_trajectory_does_not_depend_on_batch():
    # Bit for bit: each arm of a batch follows its trajectory alone, wherever it sits.
    rng = np.random.default_rng(7)
    batch, steps = 9, 200
    theta, w, _ = _random_state(rng, batch)
    torques = rng.uniform(-0.35, 0.35, (steps, batch, 3))
    together = OmniArm(batch=batch, theta=theta, theta_dot=w)
    order = rng.permutation(batch)
    shuffled = OmniArm(batch=batch, theta=theta[order], theta_dot=w[order])
    alone = [OmniArm(batch=1, theta=theta[i:i + 1], theta_dot=w[i:i + 1])
             for i in range(batch)]
    for tau in torques:
        got = together.step(tau)
        got_shuffled = shuffled.step(tau[order])
        single = np.concatenate([arm.step(tau[i:i + 1]) for i, arm in enumerate(alone)])
        assert np.array_equal(got, single)
        assert np.array_equal(got_shuffled, got[order])
    assert np.array_equal(together.theta_dot,
                          np.concatenate([arm.theta_dot for arm in alone]))


def test_compiled_step_equals_the_interpreted_step_bit_for_bit():
    # numba must not change the float64 arithmetic (no fused multiply-add, no reordering, the
    # same libm): the compiled step and the same Python code run by the interpreter agree
    rng = np.random.default_rng(8)
    theta, w, _ = _random_state(rng, 4)
    k = plant.arm_constants(ts=1e-3)
    fast = np.concatenate([theta, w], axis=1)
    slow = fast.copy()
    for _ in range(2000):
        tau = rng.uniform(-0.2, 0.2, (4, 3))
        for i in range(4):
            args = (fast[i, 1:].tolist() + tau[i].tolist())
            assert (plant.arm_acceleration(k, *args)
                    == plant.arm_acceleration.py_func(k, *args))
            plant.step_arm(k, fast[i], *tau[i].tolist())
            plant.step_arm.py_func(k, slow[i], *tau[i].tolist())
    assert np.array_equal(fast, slow)
    assert np.abs(fast - np.concatenate([theta, w], axis=1)).max() > 0.1     # it moved
    # OmniArm drives the same step
    arm = OmniArm(batch=1, ts=1e-3, theta=theta[:1], theta_dot=w[:1])
    x = np.concatenate([theta[0], w[0]])
    for tau in rng.uniform(-0.2, 0.2, (50, 3)):
        plant.step_arm.py_func(k, x, *tau.tolist())
        assert np.array_equal(arm.step(tau[None, :])[0], x[:3])


def test_starts_at_rest_at_zero():
    arm = OmniArm(batch=3)
    assert np.array_equal(arm.theta, np.zeros((3, 3)))
    assert np.array_equal(arm.theta_dot, np.zeros((3, 3)))
    assert (arm.steps, arm.time, arm.latency, arm.ts) == (0, 0.0, 1, 1e-5)


def _total_energy(theta, w):
    return plant.kinetic_energy(theta, w) + _potential_mechanism(theta)


def test_energy_is_conserved_without_friction():
    # Zero torque, no friction: the energy error of semi-implicit Euler is O(ts) and bounded,
    # so it halves with the step. A non-conservative model (e.g. the wrong sign of C32) leaves
    # an error that does not shrink with ts.
    rng = np.random.default_rng(9)
    theta = rng.uniform(-1.5, 1.5, (2, 3))
    w = rng.uniform(-3, 3, (2, 3))
    e0 = _total_energy(theta, w)
    zero = np.zeros((2, 3))
    worst = {}
    for ts in (2e-5, 1e-5):
        arm = OmniArm(batch=2, ts=ts, friction=False, theta=theta, theta_dot=w)
        steps = round(0.2 / ts)
        errors = []
        for k in range(steps):
            arm.step(zero)
            if k % 100 == 99:
                errors.append(np.abs(_total_energy(arm.theta, arm.theta_dot) - e0))
        worst[ts] = np.max(errors, axis=0)
        assert np.all(np.abs(arm.theta - theta) > 1e-3)        # it did move
    assert np.all(worst[1e-5] < 2e-3 * plant.kinetic_energy(theta, w).max())
    assert np.all((0.4 < worst[1e-5] / worst[2e-5]) & (worst[1e-5] / worst[2e-5] < 0.6))


def test_energy_decreases_with_friction():
    rng = np.random.default_rng(10)
    theta = rng.uniform(-1.5, 1.5, (2, 3))
    w = rng.uniform(-3, 3, (2, 3))
    arm = OmniArm(batch=2, theta=theta, theta_dot=w)
    zero = np.zeros((2, 3))
    energies = [_total_energy(theta, w)]
    for _ in range(20):
        for _ in range(1000):
            arm.step(zero)
        energies.append(_total_energy(arm.theta, arm.theta_dot))
    energies = np.array(energies)
    assert np.all(np.diff(energies, axis=0) < 0)


def test_gravity_pulls_the_arm_downhill():
    # Zero torque, at rest at θ = 0: the be counterweight (mbe·|l5|) outweighs the upper arm's
    # load (l1·(ma + mc/2)), so the elbow rises (θ2 grows); the forearm then swings (θ3 moves)
    # through the coupling, joint 1 stays put, and the potential energy falls.
    q = OMNI
    assert q.mbe * abs(q.l5) > q.l1 * (q.ma + q.mc / 2)
    arm = OmniArm(batch=1)
    zero = np.zeros((1, 3))
    for _ in range(20000):                                     # 0.2 s
        theta = arm.step(zero)
    assert theta[0, 0] == 0.0
    assert theta[0, 1] > 1e-3
    assert theta[0, 2] > 0.0
    assert _potential_mechanism(theta[0]) < _potential_mechanism(np.zeros(3))


def test_gravity_restores_towards_the_stable_pose():
    # The minimum of the mechanism's potential energy is a stable pose: displaced from it,
    # the arm accelerates back; at the maximum the arm accelerates away.
    values = np.linspace(-math.pi, math.pi, 721)
    t2, t3 = np.meshgrid(values, values, indexing="ij")
    v = _potential_mechanism(np.stack([np.zeros_like(t2), t2, t3], axis=-1))
    i, j = np.unravel_index(np.argmin(v), v.shape)
    stable = np.array([0.0, values[i], values[j]])
    i, j = np.unravel_index(np.argmax(v), v.shape)
    unstable = np.array([0.0, values[i], values[j]])
    for pose, sign in ((stable, -1), (unstable, 1)):
        for joint in (1, 2):
            offset = np.zeros(3)
            offset[joint] = 0.05
            arm = OmniArm(batch=1, theta=pose + offset)
            acc = arm.acceleration(np.zeros((1, 3)))[0]
            assert sign * acc[joint] > 0, (pose, joint)


def test_free_joint1_spins_down_by_friction():
    arm = OmniArm(batch=1, theta_dot=[2.0, 0.0, 0.0])
    for _ in range(10000):
        arm.step(np.zeros((1, 3)))
    assert 0 < arm.theta_dot[0, 0] < 2.0


# -- a float64 PID closed loop over the whole schedule ------------------------------------------

def test_pid_loop_tracks_every_setpoint():
    # A plain PID in degrees, clamped to the torque limits of docs/spec.md §6, run over the 10-s schedule at
    # a 1e-4 s step: the arm must settle on every set point, joint by joint.
    ts = 1e-4
    kp = np.array([0.02, 0.02, 0.02])           # N·m per degree
    ki = np.array([0.05, 0.05, 0.05])           # N·m per degree·s
    kd = np.array([0.0008, 0.0008, 0.0008])     # N·m per degree/s
    vmin, vmax = np.array(setpoints.VMIN_NM), np.array(setpoints.VMAX_NM)
    arm = OmniArm(batch=1, ts=ts)
    per = setpoints.samples_per_segment(ts=ts)
    total = setpoints.total_samples(ts=ts)
    ysp = setpoints.setpoint_deg(np.arange(total), ts=ts)
    integral = np.zeros(3)
    y_prev = np.zeros(3)
    y = plant.sensor_degrees(arm.theta[0])
    final = []
    for n in range(total):
        e = ysp[n] - y
        integral = np.clip(integral + ki * e * ts, vmin, vmax)
        tau = np.clip(kp * e + integral - kd * (y - y_prev) / ts, vmin, vmax)
        y_prev = y
        y = plant.sensor_degrees(arm.step(tau[None, :])[0])
        if n % per == per - 1:
            final.append(ysp[n] - y)
    final = np.array(final)
    assert final.shape == (5, 3)
    assert np.abs(final).max() < 0.02, final


# -- sensor, set points, torque limits -----------------------------------------------------------

def test_sensor_degrees():
    assert plant.sensor_degrees(math.pi / 2) == pytest.approx(90.0, rel=1e-15)
    assert np.allclose(plant.sensor_degrees([[-math.pi, 0.0, math.pi / 4]]),
                       [[-180.0, 0.0, 45.0]], rtol=1e-15)


def test_setpoint_table_matches_spec():
    expected = [[90, 0, 45, -45, 90], [45, 45, 0, 22.5, 45], [45, 22.5, 0, 22.5, 45]]
    assert np.array_equal(np.array(setpoints.SETPOINTS_DEG), expected)
    assert setpoints.samples_per_segment() == 200_000
    assert setpoints.total_samples() == 1_000_000
    for segment in range(5):
        for n in (segment * 200_000, segment * 200_000 + 199_999):
            assert setpoints.segment_index(n) == segment
            assert np.array_equal(setpoints.setpoint_deg(n), [row[segment] for row in expected])
    n = np.array([[0, 199_999], [200_000, 999_999]])
    assert setpoints.setpoint_deg(n).shape == (2, 2, 3)
    assert setpoints.segment_index(n).tolist() == [[0, 0], [1, 4]]


def test_segment_range():
    assert setpoints.segment_range(0) == range(0, 200_000)
    assert setpoints.segment_range(4) == range(800_000, 1_000_000)
    assert setpoints.segment_range(1, ts=1e-4) == range(20_000, 40_000)
    with pytest.raises(ValueError, match=r"segment must be in \[0, 4\]"):
        setpoints.segment_range(5)
    with pytest.raises(TypeError, match="segment must be an integer"):
        setpoints.segment_range(1.0)


def test_torque_limits_match_spec():
    assert setpoints.TORQUE_LIMITS_NM == ((-0.20, 0.20), (-0.35, 0.35), (-0.20, 0.20))
    assert setpoints.VMIN_NM == (-0.20, -0.35, -0.20)
    assert setpoints.VMAX_NM == (0.20, 0.35, 0.20)


@pytest.mark.parametrize("n", [-1, 1_000_000, [0, 1_000_000]])
def test_setpoint_rejects_samples_outside_the_run(n):
    with pytest.raises(ValueError, match="n must lie in"):
        setpoints.setpoint_deg(n)


@pytest.mark.parametrize("n", [1.5, "3", True])
def test_setpoint_rejects_non_integers(n):
    with pytest.raises(TypeError, match="n must be an integer"):
        setpoints.setpoint_deg(n)


def test_setpoint_rejects_ts_that_does_not_divide_a_segment():
    with pytest.raises(ValueError, match="ts must divide"):
        setpoints.samples_per_segment(ts=3e-5)
    with pytest.raises(ValueError, match="ts must be finite and > 0"):
        setpoints.samples_per_segment(ts=0.0)


# -- parameter validation ----------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, error, match", [
    (dict(batch=0), ValueError, r"batch must be in \[1, inf\]"),
    (dict(batch=1.5), TypeError, "batch must be an integer >= 1"),
    (dict(batch=True), TypeError, "batch must be an integer >= 1"),
    (dict(ts=-1e-5), ValueError, "ts must be finite and > 0"),
    (dict(ts="1e-5"), TypeError, "ts must be a real number"),
    (dict(friction=1), TypeError, "friction must be a bool"),
    (dict(gravity=-9.81), ValueError, "gravity must be finite and >= 0"),
    (dict(batch=2, theta=np.zeros((3, 2))), ValueError, r"theta must have shape \(2, 3\)"),
    (dict(theta_dot=[math.nan, 0, 0]), ValueError, "theta_dot must be finite"),
])
def test_arm_rejects_bad_parameters(kwargs, error, match):
    with pytest.raises(error, match=match):
        OmniArm(**kwargs)


def test_step_rejects_wrong_torque_shape():
    arm = OmniArm(batch=2)
    with pytest.raises(ValueError, match=r"tau must have shape \(2, 3\)"):
        arm.step(np.zeros((3, 2)))


def test_parameters_are_validated_and_read_only():
    values = dict(PHANTOM_VALUES, l1=0.2, l2=0.2, l3=0.03, l5=-0.03, l6=0.05)
    with pytest.raises(ValueError, match="ma must be > 0"):
        plant.ArmParameters(**dict(values, ma=0.0))
    with pytest.raises(ValueError, match="Iaxx must be >= 0"):
        plant.ArmParameters(**dict(values, Iaxx=-1e-6))
    with pytest.raises(TypeError, match="l1 must be a real number"):
        plant.ArmParameters(**dict(values, l1="0.2"))
    with pytest.raises(ValueError, match="mass_scale must be finite and > 0"):
        plant.omni_parameters(mass_scale=0.0)
    with pytest.raises(AttributeError):
        OMNI.ma = 1.0
    with pytest.raises(AttributeError):
        OmniArm().batch = 2


# -- the expected quality of docs/spec.md §6 with a float64 Fuzzy-PI -------------------------------

def _fuzzy_pi_float(x0, x1):
    """TS-FIM of the paper's controller (docs/spec.md §3) in float64, evaluated on its active rules.

    Seven MFs per input with centres −0.75..0.75 in steps of 0.25 (shoulders at the ends)
    form a partition of unity, so at most two MFs of each input are non-zero.
    """
    def active(x):
        if x <= -0.75:
            return [(-0.75, 1.0)]
        if x >= 0.75:
            return [(0.75, 1.0)]
        i = min(int(math.floor((x + 0.75) / 0.25)), 5)
        lo = -0.75 + 0.25 * i
        upper = (x - lo) / 0.25
        return [(lo, 1.0 - upper), (lo + 0.25, upper)]

    num = den = 0.0
    for c0, m0 in active(x0):
        for c1, m1 in active(x1):
            o = min(m0, m1)
            num += o * (x0 / 16 + x1 / 16 + (c0 + c1) / 2)
            den += o
    return num / den


@pytest.mark.slow
def test_float_fuzzy_pi_loop_meets_the_spec_quality():
    # docs/spec.md §6: a float64 controller ends every 2-s segment within 0.004° of the set point on
    # every joint. Kp = 2000, Ki = 0.1, degrees, torque limits of docs/spec.md §6, 10 s at 1e-5 s.
    kp, ki = 2000.0, 0.1
    vmin, vmax = setpoints.VMIN_NM, setpoints.VMAX_NM
    arm = OmniArm(batch=1)
    per = setpoints.samples_per_segment()
    table = [list(column) for column in zip(*setpoints.SETPOINTS_DEG)]
    e_prev, r, y = [0.0] * 3, [0.0] * 3, [0.0] * 3
    deg = 180.0 / math.pi
    final = []
    for n in range(setpoints.total_samples()):
        ysp = table[n // per]
        for j in range(3):
            e = ysp[j] - y[j]
            x0 = min(max(kp * (e - e_prev[j]), -1.0), 1.0)
            x1 = min(max(ki * e, -1.0), 1.0)
            e_prev[j] = e
            r[j] = min(max(_fuzzy_pi_float(x0, x1) + r[j], vmin[j]), vmax[j])
        theta = arm.step([r])[0]
        y = [theta[0] * deg, theta[1] * deg, theta[2] * deg]
        if n % per == per - 1:
            final.append([ysp[j] - y[j] for j in range(3)])
    final = np.array(final)
    assert final.shape == (5, 3)
    assert np.abs(final).max() < 0.004, final
