"""Set points and torque limits of the closed-loop validation (docs/spec.md §6, paper §6.2).

The run lasts 10 s at t_s = 1e-5 s (1,000,000 samples). The set point of every joint holds for
2 s (200,000 samples), then jumps; sample ``n`` is taken at time ``n·t_s`` and belongs to
segment ``n // 200000``. Set points are in degrees, like the sensor (the controller rounds both
to its [sM.N] format).
"""

from __future__ import annotations

import math
import operator

import numpy as np

from .plant import SAMPLE_PERIOD
from .validate import check_int

__all__ = [
    "SETPOINTS_DEG",
    "SEGMENT_SECONDS",
    "SEGMENTS",
    "DURATION_SECONDS",
    "TORQUE_LIMITS_NM",
    "VMIN_NM",
    "VMAX_NM",
    "joint_specs",
    "samples_per_segment",
    "total_samples",
    "segment_index",
    "segment_range",
    "setpoint_deg",
]

#: Set points (degrees), one row per joint, one column per 2-s segment (docs/spec.md §6).
SETPOINTS_DEG = (
    (90.0, 0.0, 45.0, -45.0, 90.0),
    (45.0, 45.0, 0.0, 22.5, 45.0),
    (45.0, 22.5, 0.0, 22.5, 45.0),
)
#: Length of one set-point segment (s).
SEGMENT_SECONDS = 2.0
#: Number of segments of the run.
SEGMENTS = 5
#: Length of the run (s).
DURATION_SECONDS = SEGMENT_SECONDS * SEGMENTS
#: Torque limits (vmin, vmax) of each joint (N·m), the clamps of the integration module.
TORQUE_LIMITS_NM = ((-0.20, 0.20), (-0.35, 0.35), (-0.20, 0.20))
#: Lower torque limit of each joint (N·m).
VMIN_NM = tuple(lo for lo, _ in TORQUE_LIMITS_NM)
#: Upper torque limit of each joint (N·m).
VMAX_NM = tuple(hi for _, hi in TORQUE_LIMITS_NM)


def joint_specs(base):
    """The three joint controllers of the scenario: ``base`` with each joint's torque limits.

    ``base`` is a :class:`golden.spec.V1Controller`; joint ``j`` gets ``vmin, vmax =
    TORQUE_LIMITS_NM[j]``, everything else from ``base``. This is what ``fuzzypi3`` generates
    from one spec.
    """
    return tuple(base.replace(vmin=lo, vmax=hi) for lo, hi in TORQUE_LIMITS_NM)


_SETPOINTS = np.array(SETPOINTS_DEG).T          # (segment, joint)


def samples_per_segment(*, ts: float = SAMPLE_PERIOD) -> int:
    """Samples in one 2-s segment at sample period ``ts``.

    Parameters
    ----------
    ts : float
        Sample period (s); 2 s must be a whole number of periods (to 1e-9 relative).

    Returns
    -------
    int
        200,000 at the default t_s = 1e-5 s.
    """
    if isinstance(ts, bool) or not isinstance(ts, (int, float)):
        raise TypeError(f"ts must be a real number, not {ts!r}")
    if not (math.isfinite(ts) and ts > 0):
        raise ValueError(f"ts must be finite and > 0, not {ts!r}")
    count = round(SEGMENT_SECONDS / ts)
    if count < 1 or abs(count * ts - SEGMENT_SECONDS) > 1e-9 * SEGMENT_SECONDS:
        raise ValueError(f"ts must divide {SEGMENT_SECONDS} s into a whole number of "
                         f"samples, not {ts!r}")
    return count


def total_samples(*, ts: float = SAMPLE_PERIOD) -> int:
    """Samples in the whole 10-s run (1,000,000 at t_s = 1e-5 s)."""
    return SEGMENTS * samples_per_segment(ts=ts)


def _samples(n, ts):
    per = samples_per_segment(ts=ts)
    if isinstance(n, (bool, np.bool_)):
        raise TypeError(f"n must be an integer or an integer array, not {n!r}")
    array = np.asarray(n)
    if array.dtype.kind not in "iu":
        try:
            array = np.asarray(operator.index(n))
        except TypeError:
            raise TypeError(f"n must be an integer or an integer array, not {n!r}") from None
    last = SEGMENTS * per - 1
    if array.size and (array.min() < 0 or array.max() > last):
        raise ValueError(f"n must lie in [0, {last}] (the {DURATION_SECONDS:g}-s run), "
                         f"not {array.min()}..{array.max()}")
    return array, per


def segment_index(n, *, ts: float = SAMPLE_PERIOD):
    """Segment (0..4) of sample ``n`` (an int, or an array of sample indices
    0 <= n < 5·samples_per_segment(ts) at sample period ``ts``): an int or an array of them."""
    array, per = _samples(n, ts)
    index = array // per
    return int(index) if index.ndim == 0 else index


def setpoint_deg(n, *, ts: float = SAMPLE_PERIOD) -> np.ndarray:
    """Set points ysp(n) of the three joints at sample ``n`` (degrees).

    Parameters
    ----------
    n : int or array_like of int
        Sample indices, 0 <= n < 5·samples_per_segment(ts).
    ts : float
        Sample period (s).

    Returns
    -------
    numpy.ndarray, shape (3,) for a scalar ``n``, else n.shape + (3,)
    """
    array, per = _samples(n, ts)
    return _SETPOINTS[array // per]


def segment_range(segment: int, *, ts: float = SAMPLE_PERIOD) -> range:
    """Samples of one segment: ``range(segment·P, (segment + 1)·P)``, P = samples per segment.

    Parameters
    ----------
    segment : int
        Segment, 0..4.
    ts : float
        Sample period (s).

    Returns
    -------
    range
    """
    segment = check_int("segment", segment, 0, SEGMENTS - 1)
    per = samples_per_segment(ts=ts)
    return range(segment * per, (segment + 1) * per)
