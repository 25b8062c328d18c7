"""The closed-loop scenario of docs/spec.md §6 (paper §6.2): the controllers' gains and their plans.

One Fuzzy-PI controller per joint, the paper's controller of docs/spec.md §3 with Kp = 2000, Ki = 0.1,
ymax = 180 and the per-joint torque limits of :data:`golden.setpoints.TORQUE_LIMITS_NM`; the set
points and the 2-s segments are in :mod:`golden.setpoints`, the arm in :mod:`golden.plant`.
"""

from __future__ import annotations

import dataclasses
import functools

from . import setpoints
from .general.convert import load_controller
from .general.plan import make_system_plan

__all__ = ["KP", "KI", "T_BITS", "RMS_WINDOW_SECONDS", "joint_systems", "joint_plans"]

#: Proportional gain of every joint (docs/spec.md §6).
KP = 2000.0
#: Integral gain of every joint (docs/spec.md §6).
KI = 0.1
#: Fractional bits T of the MF constants (the paper's Fuzzy-PI configurations; the paper's
#: controller is exact from T = 2, so T does not change the loop).
T_BITS = 10
#: Length of the window at the end of each segment over which the RMS error is taken (s).
RMS_WINDOW_SECONDS = 0.5


def joint_systems(*, n: int, t: int = T_BITS) -> tuple:
    """The three controllers of docs/spec.md §6 at resolution (n, t), as systems: the paper's
    controller whose ``fuzzypi`` table holds Kp = 2000, Ki = 0.1, ymax = 180 and the torque
    limits of joint 1, 2, 3 (:data:`golden.setpoints.TORQUE_LIMITS_NM`).

    Parameters
    ----------
    n : int
        Fractional bits N, 4..20.
    t : int
        Fractional bits T of the MF constants, 2..12.
    """
    base = load_controller(None, n=n, t=t).system
    pi = {**base.fuzzypi, "kp": KP, "ki": KI, "ymax": 180.0}
    return tuple(dataclasses.replace(base, fuzzypi={**pi, "vmin": lo, "vmax": hi})
                 for lo, hi in setpoints.TORQUE_LIMITS_NM)


@functools.lru_cache(maxsize=32)
def joint_plans(*, n: int, t: int = T_BITS) -> tuple:
    """The Fuzzy-PI plan of each system of :func:`joint_systems`
    (:func:`golden.general.plan.make_system_plan`; tuple of 3 GeneralControllerPlan)."""
    return tuple(make_system_plan(s) for s in joint_systems(n=n, t=t))
