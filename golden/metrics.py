"""Error metrics of a closed-loop run per joint and set-point segment (docs/spec.md §6, paper §6.2)."""

from __future__ import annotations

import numpy as np

from .plant import SAMPLE_PERIOD
from .scenario import RMS_WINDOW_SECONDS
from .setpoints import SETPOINTS_DEG, samples_per_segment
from .validate import check_int

__all__ = ["segment_metrics"]


def segment_metrics(theta_deg, *, setpoints_deg=SETPOINTS_DEG, per_segment: int | None = None,
                    window: int | None = None, initial_deg=(0.0, 0.0, 0.0)) -> dict:
    """Error metrics per joint and segment of a run that starts at sample 0.

    The error is **set point minus angle** (the sign of the controller's e = ysp - y), in
    degrees, on the plant angle θ(n) (before the sensor's rounding) against the exact set point.

    - ``final_error_deg``: the error at the last sample of the segment.
    - ``rms_error_deg``: the root mean square of the error over the last ``window`` samples of
      the segment (0.5 s).
    - ``overshoot_deg``: the largest excursion past the segment's set point in the direction of
      its step, max(0, max_n s·(θ(n) − sp)) with s = sign(sp − previous set point) (the
      previous set point of segment 0 is the initial angle); 0 when the angle never passes the
      set point. Where the set point does not change (s = 0) there is no direction, and the
      value is the largest excursion either way, max_n |θ(n) − sp|.

    A segment the run does not reach gives None; a segment it reaches in part is measured on
    the samples it has (its last sample, its last ``window`` samples).

    Parameters
    ----------
    theta_deg : array_like, shape (samples, 3)
        θ(n) in degrees from sample 0.
    setpoints_deg : array_like, shape (3, segments)
        Set points, one row per joint (default :data:`golden.setpoints.SETPOINTS_DEG`).
    per_segment : int, optional
        Samples per segment (default: 2 s at t_s = 1e-5 s).
    window : int, optional
        Samples of the RMS window (default: 0.5 s at t_s = 1e-5 s).
    initial_deg : sequence of 3 float
        Angle at the start of the run, the "previous set point" of segment 0.

    Returns
    -------
    dict
        ``final_error_deg``, ``rms_error_deg``, ``overshoot_deg``: lists of 3 lists (joints)
        of one float (or None) per segment.
    """
    th = np.asarray(theta_deg, dtype=np.float64)
    if th.ndim != 2 or th.shape[1] != 3:
        raise ValueError(f"theta_deg must have shape (samples, 3), not {th.shape}")
    sp = np.asarray(setpoints_deg, dtype=np.float64)
    if sp.ndim != 2 or sp.shape[0] != 3:
        raise ValueError(f"setpoints_deg must have shape (3, segments), not {sp.shape}")
    if per_segment is None:
        per_segment = samples_per_segment()
    per_segment = check_int("per_segment", per_segment, 1, 1 << 40)
    if window is None:
        window = round(RMS_WINDOW_SECONDS / SAMPLE_PERIOD)
    window = check_int("window", window, 1, per_segment)
    init = np.asarray(initial_deg, dtype=np.float64)
    if init.shape != (3,):
        raise ValueError(f"initial_deg must hold 3 angles, not shape {init.shape}")
    segments = sp.shape[1]
    final = [[None] * segments for _ in range(3)]
    rms = [[None] * segments for _ in range(3)]
    over = [[None] * segments for _ in range(3)]
    for k in range(segments):
        part = th[k * per_segment:(k + 1) * per_segment]
        if part.shape[0] == 0:
            continue
        for j in range(3):
            err = sp[j, k] - part[:, j]
            final[j][k] = float(err[-1])
            tail = err[-window:]
            rms[j][k] = float(np.sqrt(np.mean(tail * tail)))
            prev = init[j] if k == 0 else sp[j, k - 1]
            s = np.sign(sp[j, k] - prev)
            past = -err                           # θ - sp
            if s == 0:
                over[j][k] = float(np.max(np.abs(past)))
            else:
                over[j][k] = float(max(0.0, np.max(s * past)))
    return {"final_error_deg": final, "rms_error_deg": rms, "overshoot_deg": over}
