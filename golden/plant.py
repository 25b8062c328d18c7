"""The 3-DOF Phantom Omni-class arm driven by the closed-loop validation (docs/spec.md §6, paper §6.2).

The model is the PHANToM 1.5 of Cavusoglu & Feygin (UC Berkeley, 2001), scaled to the
Omni. Joint 1 turns the arm about the vertical axis, joint 2 lifts the upper arm, joint 3 the
forearm (through the parallelogram link "df")::

    M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) + f(θ̇) = τ

Which lengths enter the lumped parameters
------------------------------------------
The formulas of p1..p9 are evaluated with the **Omni** values throughout: ``l1 = l2 = 0.135``,
``l3 = 0.025``, ``l5 = -0.0368·s`` and ``l6 = 0.0527·s`` with ``s = 0.135 / 0.215`` (the
ratio of the two upper-arm lengths), masses ``× 0.25``, inertias ``× 0.25·s²`` (mass scale
times length scale squared). The PHANToM 1.5 lengths (0.215, 0.170, 0.0325, −0.0368, 0.0527)
are only the source of ``l5`` and ``l6``; ``l1``, ``l2`` and ``l3`` are replaced by the Omni's
own lengths, not scaled. ``l5`` (negative: behind the shoulder) and ``l6`` are the offsets of the
centres of mass of the bodies "be" and "df" from their joint axes, so the counterweights of
those bodies appear with them in ``p8`` and ``p9``.

Integration
-----------
Semi-implicit (symplectic) Euler with step ``ts``, the torque held over the step, radians::

    θ̈ = M(θ)⁻¹ (τ − C(θ, θ̇) θ̇ − g(θ) − f(θ̇))
    θ̇ ← θ̇ + ts·θ̈
    θ ← θ + ts·θ̇

starting at rest at θ = 0. Because ``M12 = M13 = 0`` the mass matrix is block diagonal (the
scalar ``M11`` and a 2 × 2 block), so it is inverted in closed form.

The mechanism behind p1..p7: with the arm plane turned by θ1, ρ the distance from the
vertical axis and h the height above the shoulder, the point mass ma (forearm centre) sits at
ρ = l1·cosθ2 + ½l2·sinθ3, h = l1·sinθ2 − ½l2·cosθ3 and mc at ρ = ½l1·cosθ2 + l3·sinθ3,
h = ½l1·sinθ2 − l3·cosθ3; the bodies be and c turn by θ2, a and df by θ3 (their inertias
only), the base by θ1. θ2 > 0 lifts the elbow; θ3 = 0 has the forearm hanging straight down.
The unit tests rebuild M, g and (through the Christoffel symbols) C from this mechanism.

The reference functions take angles θ and velocities θ̇ (rad, rad/s) and torques τ (N·m) as
arrays of shape (..., 3), and ``p``, the :class:`LumpedParameters` (default: the Omni of
docs/spec.md §6); they return arrays of the leading shape.

Two implementations of the same equations live here: readable reference functions written
term by term from docs/spec.md §6 (:func:`mass_matrix`, :func:`coriolis_matrix`, ...), the oracle of
the tests, and one compiled step of one arm (:func:`arm_acceleration`, :func:`step_arm`),
which the batched integrator :class:`OmniArm` and the closed loops of
:mod:`golden.closed_loop` drive. An arm integrated in a batch follows exactly (bit for bit) the
trajectory it follows alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import NamedTuple

import numpy as np
from numba import njit

from .validate import check_int

__all__ = [
    "GRAVITY",
    "SAMPLE_PERIOD",
    "OMNI_LENGTH_SCALE",
    "ArmParameters",
    "PHANTOM_1_5",
    "OMNI",
    "omni_parameters",
    "LumpedParameters",
    "lumped_parameters",
    "mass_matrix",
    "coriolis_matrix",
    "gravity_torque",
    "friction_torque",
    "forward_dynamics",
    "potential_energy",
    "kinetic_energy",
    "sensor_degrees",
    "arm_constants",
    "arm_acceleration",
    "step_arm",
    "OmniArm",
]

#: Acceleration of gravity of the model (m/s²).
GRAVITY = 9.81
#: Plant integration step and controller sample period t_s (s).
SAMPLE_PERIOD = 1e-5
#: Length scale from the PHANToM 1.5 to the Omni, s = 0.135 / 0.215.
OMNI_LENGTH_SCALE = 0.135 / 0.215

# Viscous and smoothed-Coulomb friction of every joint: f = b·θ̇ + fc·tanh(k·θ̇).
_FRICTION_VISCOUS = 5e-4
_FRICTION_COULOMB = 0.01
_FRICTION_SHARPNESS = 10.0

_MASSES = ("ma", "mc", "mbe", "mdf")
_INERTIAS = ("Iaxx", "Iayy", "Iazz", "Icxx", "Icyy", "Iczz", "Ibexx", "Ibeyy", "Ibezz",
             "Idfxx", "Idfyy", "Idfzz", "Ibaseyy")
_POSITIVE_LENGTHS = ("l1", "l2")


@dataclass(frozen=True, kw_only=True)
class ArmParameters:
    """Physical parameters of the Cavusoglu–Feygin three-joint arm (SI units).

    Bodies: "a" the forearm, "c" the link from the elbow to joint 3, "be" the upper arm with
    its counterweight, "df" the parallelogram link driving joint 3, "base" the turret.

    Attributes
    ----------
    ma, mc, mbe, mdf : float
        Masses (kg), positive.
    Iaxx, Iayy, Iazz, Icxx, Icyy, Iczz, Ibexx, Ibeyy, Ibezz, Idfxx, Idfyy, Idfzz, Ibaseyy : float
        Principal moments of inertia about the bodies' centres of mass (kg·m²), non-negative.
    l1, l2 : float
        Upper-arm and forearm lengths (m), positive.
    l3 : float
        Length of link c (m), non-negative.
    l5, l6 : float
        Centre-of-mass offsets of bodies be and df along their links (m), any sign.
    """

    ma: float
    mc: float
    mbe: float
    mdf: float
    Iaxx: float
    Iayy: float
    Iazz: float
    Icxx: float
    Icyy: float
    Iczz: float
    Ibexx: float
    Ibeyy: float
    Ibezz: float
    Idfxx: float
    Idfyy: float
    Idfzz: float
    Ibaseyy: float
    l1: float
    l2: float
    l3: float
    l5: float
    l6: float

    def __post_init__(self):
        for field in fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"{field.name} must be a real number, not {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{field.name} must be finite, not {value!r}")
            object.__setattr__(self, field.name, float(value))
        for name in _MASSES + _POSITIVE_LENGTHS:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, not {getattr(self, name)!r}")
        for name in _INERTIAS + ("l3",):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0, not {getattr(self, name)!r}")


#: The PHANToM 1.5 of Cavusoglu & Feygin, as listed in docs/spec.md §6 (before scaling).
PHANTOM_1_5 = ArmParameters(
    ma=0.0202, mc=0.0249, mbe=0.2359, mdf=0.1906,
    Iaxx=0.4864e-4, Iayy=0.001843e-4, Iazz=0.4864e-4,
    Icxx=0.959e-4, Icyy=0.959e-4, Iczz=0.0051e-4,
    Ibexx=11.09e-4, Ibeyy=10.06e-4, Ibezz=0.591e-4,
    Idfxx=7.11e-4, Idfyy=0.629e-4, Idfzz=6.246e-4,
    Ibaseyy=11.87e-4,
    l1=0.215, l2=0.170, l3=0.0325, l5=-0.0368, l6=0.0527,
)


def omni_parameters(source: ArmParameters = PHANTOM_1_5, *, l1: float = 0.135,
                    l2: float = 0.135, l3: float = 0.025, mass_scale: float = 0.25,
                    length_scale: float = OMNI_LENGTH_SCALE) -> ArmParameters:
    """Scale a PHANToM 1.5 model to the Omni (docs/spec.md §6).

    Masses are multiplied by ``mass_scale``, inertias by ``mass_scale·length_scale²``,
    the centre-of-mass offsets ``l5`` and ``l6`` by ``length_scale``; ``l1``, ``l2`` and
    ``l3`` are replaced by the given Omni lengths.

    Parameters
    ----------
    source : ArmParameters
        The model to scale (default: :data:`PHANTOM_1_5`).
    l1, l2, l3 : float
        Omni link lengths (m).
    mass_scale : float
        Mass ratio, > 0.
    length_scale : float
        Length ratio for the centre-of-mass offsets and the inertias, > 0.

    Returns
    -------
    ArmParameters
    """
    if not isinstance(source, ArmParameters):
        raise TypeError(f"source must be an ArmParameters, not {source!r}")
    for name, value in (("mass_scale", mass_scale), ("length_scale", length_scale)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"{name} must be a real number, not {value!r}")
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be finite and > 0, not {value!r}")
    inertia_scale = mass_scale * length_scale ** 2
    changes = {name: getattr(source, name) * mass_scale for name in _MASSES}
    changes.update({name: getattr(source, name) * inertia_scale for name in _INERTIAS})
    changes.update(l1=l1, l2=l2, l3=l3,
                   l5=source.l5 * length_scale, l6=source.l6 * length_scale)
    return replace(source, **changes)


#: The Omni-class arm of docs/spec.md §6.
OMNI = omni_parameters()


class LumpedParameters(NamedTuple):
    """The lumped parameters p1..p9 of the dynamic model (kg·m², and N·m for p8, p9)."""

    p1: float
    p2: float
    p3: float
    p4: float
    p5: float
    p6: float
    p7: float
    p8: float
    p9: float


def lumped_parameters(params: ArmParameters = OMNI, *,
                      gravity: float = GRAVITY) -> LumpedParameters:
    """Lumped parameters p1..p9 of docs/spec.md §6 from the physical parameters.

    Parameters
    ----------
    params : ArmParameters
        Physical parameters (default: the Omni of docs/spec.md §6).
    gravity : float
        Acceleration of gravity (m/s²), >= 0 (0 switches gravity off).

    Returns
    -------
    LumpedParameters
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, not {params!r}")
    if isinstance(gravity, bool) or not isinstance(gravity, (int, float)):
        raise TypeError(f"gravity must be a real number, not {gravity!r}")
    if not (math.isfinite(gravity) and gravity >= 0):
        raise ValueError(f"gravity must be finite and >= 0, not {gravity!r}")
    q = params
    l1, l2, l3, l5, l6 = q.l1, q.l2, q.l3, q.l5, q.l6
    ma, mc, mbe, mdf = q.ma, q.mc, q.mbe, q.mdf
    p1 = (4 * q.Iayy + 4 * q.Iazz + 8 * q.Ibaseyy + 4 * q.Ibeyy + 4 * q.Ibezz + 4 * q.Icyy
          + 4 * q.Iczz + 4 * q.Idfyy + 4 * q.Idfzz + 4 * l1 ** 2 * ma + l2 ** 2 * ma
          + l1 ** 2 * mc + 4 * l3 ** 2 * mc) / 8
    p2 = (4 * q.Ibeyy - 4 * q.Ibezz + 4 * q.Icyy - 4 * q.Iczz + l1 ** 2 * (4 * ma + mc)) / 8
    p3 = (4 * q.Iayy - 4 * q.Iazz + 4 * q.Idfyy - 4 * q.Idfzz - l2 ** 2 * ma
          - 4 * l3 ** 2 * mc) / 8
    p4 = l1 * (l2 * ma + l3 * mc)
    p5 = (4 * (q.Ibexx + q.Icxx + l1 ** 2 * ma) + l1 ** 2 * mc) / 4
    p6 = p4 / 2
    p7 = (4 * q.Iaxx + 4 * q.Idfxx + l2 ** 2 * ma + 4 * l3 ** 2 * mc) / 4
    p8 = gravity * (2 * l1 * ma + 2 * l5 * mbe + l1 * mc) / 2
    p9 = gravity * (l2 * ma + 2 * l3 * mc - 2 * l6 * mdf) / 2
    return LumpedParameters(float(p1), float(p2), float(p3), float(p4), float(p5),
                            float(p6), float(p7), float(p8), float(p9))


def _lumped(p):
    if p is None:
        return _OMNI_LUMPED
    if not isinstance(p, LumpedParameters):
        raise TypeError(f"p must be a LumpedParameters, not {p!r}")
    return p


def _angles(theta, name="theta"):
    theta = np.asarray(theta, dtype=np.float64)
    if theta.ndim < 1 or theta.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), not {theta.shape}")
    return theta


def mass_matrix(theta, p: LumpedParameters | None = None) -> np.ndarray:
    """Inertia matrix M(θ) of docs/spec.md §6, term by term; shape (..., 3, 3)."""
    p = _lumped(p)
    th = _angles(theta)
    t2, t3 = th[..., 1], th[..., 2]
    m = np.zeros(th.shape[:-1] + (3, 3))
    m[..., 0, 0] = (p.p1 + p.p2 * np.cos(2 * t2) + p.p3 * np.cos(2 * t3)
                    + p.p4 * np.cos(t2) * np.sin(t3))
    m[..., 1, 1] = p.p5
    m[..., 2, 2] = p.p7
    m[..., 1, 2] = m[..., 2, 1] = -p.p6 * np.sin(t2 - t3)
    return m


def coriolis_matrix(theta, theta_dot, p: LumpedParameters | None = None) -> np.ndarray:
    """Coriolis and centrifugal matrix C(θ, θ̇) of docs/spec.md §6, with the corrected sign of C32;
    shape (..., 3, 3)."""
    p = _lumped(p)
    th = _angles(theta)
    w = _angles(theta_dot, "theta_dot")
    t2, t3 = th[..., 1], th[..., 2]
    w1, w2, w3 = w[..., 0], w[..., 1], w[..., 2]
    a = -(p.p2 * np.sin(2 * t2) + 0.5 * p.p4 * np.sin(t2) * np.sin(t3))
    b = -p.p3 * np.sin(2 * t3) + 0.5 * p.p4 * np.cos(t2) * np.cos(t3)
    c = np.zeros(np.broadcast_shapes(th.shape, w.shape)[:-1] + (3, 3))
    c[..., 0, 0] = a * w2 + b * w3
    c[..., 0, 1] = a * w1
    c[..., 0, 2] = b * w1
    c[..., 1, 0] = -c[..., 0, 1]
    c[..., 2, 0] = -c[..., 0, 2]
    c[..., 1, 2] = p.p6 * np.cos(t2 - t3) * w3
    c[..., 2, 1] = -p.p6 * np.cos(t2 - t3) * w2
    return c


def gravity_torque(theta, p: LumpedParameters | None = None) -> np.ndarray:
    """Gravity torque g(θ) = [0, p8·cos θ2, p9·sin θ3] (N·m); shape (..., 3)."""
    p = _lumped(p)
    th = _angles(theta)
    g = np.zeros(th.shape)
    g[..., 1] = p.p8 * np.cos(th[..., 1])
    g[..., 2] = p.p9 * np.sin(th[..., 2])
    return g


def friction_torque(theta_dot) -> np.ndarray:
    """Joint friction f_i = 5e-4·θ̇_i + 0.01·tanh(10·θ̇_i) (N·m); shape (..., 3)."""
    w = _angles(theta_dot, "theta_dot")
    return (_FRICTION_VISCOUS * w
            + _FRICTION_COULOMB * np.tanh(_FRICTION_SHARPNESS * w))


def forward_dynamics(theta, theta_dot, tau, p: LumpedParameters | None = None, *,
                     friction: bool = True) -> np.ndarray:
    """Joint accelerations θ̈ = M⁻¹ (τ − C θ̇ − g − f), by a general linear solve; shape (..., 3).

    ``friction=False`` leaves the joint friction out."""
    th = _angles(theta)
    w = _angles(theta_dot, "theta_dot")
    tau = _angles(tau, "tau")
    rhs = tau - np.einsum("...ij,...j->...i", coriolis_matrix(th, w, p), w) - gravity_torque(th, p)
    if friction:
        rhs = rhs - friction_torque(w)
    return np.linalg.solve(mass_matrix(th, p), rhs[..., None])[..., 0]


def potential_energy(theta, p: LumpedParameters | None = None) -> np.ndarray:
    """Gravitational potential energy V(θ) = p8·sin θ2 − p9·cos θ3 (J), so that g = ∇V;
    shape (...)."""
    p = _lumped(p)
    th = _angles(theta)
    return p.p8 * np.sin(th[..., 1]) - p.p9 * np.cos(th[..., 2])


def kinetic_energy(theta, theta_dot, p: LumpedParameters | None = None) -> np.ndarray:
    """Kinetic energy ½ θ̇ᵀ M(θ) θ̇ (J); shape (...)."""
    w = _angles(theta_dot, "theta_dot")
    return 0.5 * np.einsum("...i,...ij,...j->...", w, mass_matrix(theta, p), w)


def sensor_degrees(theta) -> np.ndarray:
    """Joint angles as the sensor reports them, in degrees: θ·180/π (docs/spec.md §6).

    The controller then rounds this value to its [sM.N] format.

    Parameters
    ----------
    theta : array_like
        Joint angles (rad).

    Returns
    -------
    numpy.ndarray
        Same shape, degrees.
    """
    return np.asarray(theta, dtype=np.float64) * (180.0 / math.pi)


_OMNI_LUMPED = lumped_parameters(OMNI)


# The step of one arm, compiled (numba, no fastmath: IEEE operations in the order written, the
# libm sin, cos and tanh, so the compiled step gives the same bits as the same code
# interpreted; the tests check it). Constants of the step, one float64 vector:
_K_NAMES = ("p1", "p2", "p3", "p4", "p5", "p6", "p7", "p8", "p9", "half_p4", "p5p7",
            "viscous", "coulomb", "sharpness", "ts")


def arm_constants(p: LumpedParameters | None = None, *, ts: float = SAMPLE_PERIOD,
                  friction: bool = True) -> np.ndarray:
    """The constant vector of :func:`arm_acceleration` and :func:`step_arm`.

    Parameters
    ----------
    p : LumpedParameters, optional
        Lumped parameters (default: the Omni of docs/spec.md §6).
    ts : float
        Integration step (s).
    friction : bool
        Include the joint friction.

    Returns
    -------
    numpy.ndarray of float64
        p1..p9, ½p4, p5·p7, the viscous and Coulomb friction factors (0 without friction),
        the tanh sharpness and ts.
    """
    p = _lumped(p)
    viscous = _FRICTION_VISCOUS if friction else 0.0
    coulomb = _FRICTION_COULOMB if friction else 0.0
    return np.array(tuple(p) + (0.5 * p.p4, p.p5 * p.p7, viscous, coulomb,
                                _FRICTION_SHARPNESS, float(ts)), dtype=np.float64)


@njit
def arm_acceleration(k, t2, t3, w1, w2, w3, u1, u2, u3):
    """θ̈ = M⁻¹ (τ − C θ̇ − g − f) of one arm; ``k`` from :func:`arm_constants`.

    M12 = M13 = 0, so M is block diagonal: 1/M11 and the adjugate of the 2 × 2 block. The
    term-by-term :func:`forward_dynamics` is the oracle of the tests.
    """
    p1, p2, p3, p4, p5, p6, p7, p8, p9 = k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8]
    half_p4, p5p7, viscous, coulomb, sharp = k[9], k[10], k[11], k[12], k[13]
    s2, c2, s3, c3 = math.sin(t2), math.cos(t2), math.sin(t3), math.cos(t3)
    # M11, M23 (M12 = M13 = 0, M22 = p5, M33 = p7)
    m11 = p1 + p2 * math.cos(2 * t2) + p3 * math.cos(2 * t3) + p4 * c2 * s3
    m23 = -p6 * math.sin(t2 - t3)
    # C θ̇ = (2θ̇1(aθ̇2 + bθ̇3), −aθ̇1² + dθ̇3², −bθ̇1² − dθ̇2²)
    a = -(p2 * math.sin(2 * t2) + half_p4 * s2 * s3)
    b = -p3 * math.sin(2 * t3) + half_p4 * c2 * c3
    d = p6 * math.cos(t2 - t3)
    # rhs = τ − C θ̇ − g − f,  f = 5e-4·θ̇ + 0.01·tanh(10·θ̇)
    r1 = (u1 - 2 * w1 * (a * w2 + b * w3)
          - (viscous * w1 + coulomb * math.tanh(sharp * w1)))
    r2 = (u2 - (d * w3 * w3 - a * w1 * w1) - p8 * c2
          - (viscous * w2 + coulomb * math.tanh(sharp * w2)))
    r3 = (u3 + (b * w1 * w1 + d * w2 * w2) - p9 * s3
          - (viscous * w3 + coulomb * math.tanh(sharp * w3)))
    # θ̈ = M⁻¹ rhs, the 2 × 2 block by its adjugate
    det = p5p7 - m23 * m23
    return r1 / m11, (p7 * r2 - m23 * r3) / det, (p5 * r3 - m23 * r2) / det


@njit
def step_arm(k, x, u1, u2, u3):
    """One step of one arm in place: ``x`` = (θ1, θ2, θ3, θ̇1, θ̇2, θ̇3), torque (u1, u2, u3).

    Semi-implicit Euler, θ̇ ← θ̇ + ts·θ̈ then θ ← θ + ts·θ̇, with ts = ``k[14]``.
    """
    a1, a2, a3 = arm_acceleration(k, x[1], x[2], x[3], x[4], x[5], u1, u2, u3)
    ts = k[14]
    x[3] += ts * a1
    x[4] += ts * a2
    x[5] += ts * a3
    x[0] += ts * x[3]
    x[1] += ts * x[4]
    x[2] += ts * x[5]


@njit
def _advance(k, state, tau, out, integrate):
    for i in range(state.shape[0]):
        x = state[i]
        if integrate:
            step_arm(k, x, tau[i, 0], tau[i, 1], tau[i, 2])
            out[i, 0], out[i, 1], out[i, 2] = x[0], x[1], x[2]
        else:
            out[i, 0], out[i, 1], out[i, 2] = arm_acceleration(
                k, x[1], x[2], x[3], x[4], x[5], tau[i, 0], tau[i, 1], tau[i, 2])


class OmniArm:
    """A batch of independent Omni-class arms integrated together (docs/spec.md §6).

    Equation (per arm): ``M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) + f(θ̇) = τ``, integrated by
    semi-implicit Euler, ``θ̇ ← θ̇ + ts·θ̈`` then ``θ ← θ + ts·θ̇``, torque held over the step.
    Paper §6.2. Latency: one call of :meth:`step` advances every arm by one sample period; the
    angles it returns are those the sensor reads at the next sample. Cost: a reciprocal of M11
    and a 2 × 2 adjugate per arm and step (M12 = M13 = 0, so M is block diagonal), no general
    solve; the arms are stepped one after the other by the compiled :func:`step_arm`, so an
    arm follows the same trajectory, bit for bit, whatever the batch it is integrated in.

    Parameters
    ----------
    batch : int
        Number of independent arms, >= 1.
    ts : float
        Integration step (s), > 0; default t_s = 1e-5.
    params : ArmParameters
        Physical parameters (default: the Omni of docs/spec.md §6).
    gravity : float
        Acceleration of gravity (m/s²), >= 0.
    friction : bool
        Include the joint friction (switch it off only for energy checks).
    theta : array_like, shape (batch, 3) or (3,), optional
        Initial angles (rad); default 0 (docs/spec.md §6 starts at rest at θ = 0).
    theta_dot : array_like, shape (batch, 3) or (3,), optional
        Initial velocities (rad/s); default 0.
    """

    def __init__(self, *, batch: int = 1, ts: float = SAMPLE_PERIOD,
                 params: ArmParameters = OMNI, gravity: float = GRAVITY,
                 friction: bool = True, theta=None, theta_dot=None):
        batch = check_int("batch", batch, 1)
        if isinstance(ts, bool) or not isinstance(ts, (int, float)):
            raise TypeError(f"ts must be a real number, not {ts!r}")
        if not (math.isfinite(ts) and ts > 0):
            raise ValueError(f"ts must be finite and > 0, not {ts!r}")
        if not isinstance(friction, bool):
            raise TypeError(f"friction must be a bool, not {friction!r}")
        self._batch = batch
        self._ts = float(ts)
        self._params = params
        self._lumped = lumped_parameters(params, gravity=gravity)
        self._gravity = float(gravity)
        self._friction = friction
        self._k = arm_constants(self._lumped, ts=self._ts, friction=friction)
        self._x = np.zeros((batch, 6))
        self._shape = (batch, 3)
        self._steps = 0
        self.reset(theta=theta, theta_dot=theta_dot)

    # -- read-only properties -------------------------------------------------------------

    @property
    def batch(self) -> int:
        """Number of arms integrated together."""
        return self._batch

    @property
    def ts(self) -> float:
        """Integration step (s)."""
        return self._ts

    @property
    def params(self) -> ArmParameters:
        """Physical parameters."""
        return self._params

    @property
    def lumped(self) -> LumpedParameters:
        """Lumped parameters p1..p9."""
        return self._lumped

    @property
    def gravity(self) -> float:
        """Acceleration of gravity (m/s²)."""
        return self._gravity

    @property
    def friction(self) -> bool:
        """Whether the joint friction is modelled."""
        return self._friction

    @property
    def latency(self) -> int:
        """Samples between a torque and the first sensor reading it affects: 1."""
        return 1

    @property
    def steps(self) -> int:
        """Steps taken since the last reset."""
        return self._steps

    @property
    def time(self) -> float:
        """Simulated time since the last reset (s)."""
        return self._steps * self._ts

    @property
    def theta(self) -> np.ndarray:
        """Joint angles (rad), a new array of shape (batch, 3)."""
        return self._x[:, :3].copy()

    @property
    def theta_dot(self) -> np.ndarray:
        """Joint velocities (rad/s), a new array of shape (batch, 3)."""
        return self._x[:, 3:].copy()

    # -- state and stepping -----------------------------------------------------------------

    def _state(self, value, name):
        if value is None:
            return np.zeros(self._shape)
        value = np.asarray(value, dtype=np.float64)
        if value.shape == (3,):
            value = np.broadcast_to(value, self._shape)
        if value.shape != self._shape:
            raise ValueError(f"{name} must have shape {self._shape} or (3,), "
                             f"not {value.shape}")
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} must be finite")
        return np.array(value)

    def reset(self, *, theta=None, theta_dot=None) -> None:
        """Put every arm back to the given state (default: at rest at θ = 0).

        Parameters
        ----------
        theta, theta_dot : array_like, shape (batch, 3) or (3,), optional
            Angles (rad) and velocities (rad/s).
        """
        self._x[:, :3] = self._state(theta, "theta")
        self._x[:, 3:] = self._state(theta_dot, "theta_dot")
        self._steps = 0

    def _torque(self, tau):
        tau = np.ascontiguousarray(tau, dtype=np.float64)
        if tau.shape != self._shape:
            raise ValueError(f"tau must have shape {self._shape}, not {tau.shape}")
        return tau

    def acceleration(self, tau) -> np.ndarray:
        """Joint accelerations θ̈ (rad/s², shape (batch, 3)) in the present state for the joint
        torques ``tau`` (N·m, shape (batch, 3), one row per arm)."""
        out = np.empty(self._shape)
        _advance(self._k, self._x, self._torque(tau), out, False)
        return out

    def step(self, tau) -> np.ndarray:
        """Advance every arm by one step ``ts`` with the torques ``tau`` (N·m, shape (batch, 3))
        held over the step; returns the new joint angles (rad, shape (batch, 3), a new array)."""
        theta = np.empty(self._shape)
        _advance(self._k, self._x, self._torque(tau), theta, True)
        self._steps += 1
        return theta
