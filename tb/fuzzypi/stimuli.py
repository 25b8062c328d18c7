"""Set-point and sensor streams for the Fuzzy-PI benches, as raw ``[sM.N]`` integers.

Every function returns two equal-length int64 arrays ``(ysp, y)`` within the range of
``plan.ipm.y``; the benches wrap them in a :class:`tb.harness.Stimulus` and add ``in_valid``
gaps (:func:`tb.stimuli.gappy_valid`) or resets (:func:`tb.stimuli.reset_pattern`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["HELD_PATTERN", "uniform", "tracking", "held_errors", "x_saturation"]


def _clip(plan, a):
    y = plan.ipm.y
    return np.clip(np.asarray(a, dtype=np.int64), y.min_int, y.max_int)


def uniform(plan, rng, count: int) -> tuple:
    """``count`` samples with ysp and y uniform over the whole ``[sM.N]`` range."""
    y = plan.ipm.y
    return (rng.integers(y.min_int, y.max_int + 1, count, dtype=np.int64),
            rng.integers(y.min_int, y.max_int + 1, count, dtype=np.int64))


def tracking(plan, rng, count: int, *, segment: int = 60) -> tuple:
    """Set-point steps with a sensor that follows them.

    Every ``segment`` samples the set point jumps to a new angle (degrees, on the ``[sM.N]``
    grid); y moves a random fraction of the way towards it each sample, plus a few LSB of noise.
    The steps saturate x0 = Kp·ed and, while the error is large, x1 = Ki·e, both ways; near the
    set point both leave saturation (small e, ed of a few LSB).
    """
    n = plan.n
    one = 1 << n                                   # one degree
    ymax = plan.ipm.y.max_int
    angles = np.array([90, 0, 45, -45, 22.5, -90, 170, -170, 5, -5])
    ysp = np.empty(count, dtype=np.int64)
    y = np.empty(count, dtype=np.int64)
    pos = 0
    for i in range(count):
        if i % segment == 0:
            a = angles[(i // segment) % len(angles)] if rng.random() < 0.7 else \
                rng.uniform(-170, 170)
            target = int(round(a * one))
            rate = rng.uniform(0.05, 0.4)
        pos += int((target - pos) * rate) + int(rng.integers(-3, 4))
        pos = max(-ymax, min(ymax, pos))
        ysp[i] = target
        y[i] = pos
    return _clip(plan, ysp), _clip(plan, y)


#: Sign and size of the error of successive runs in :func:`held_errors`: large errors pin the
#: accumulator at a limit, a medium error of the same sign that follows makes it leave the
#: limit (ed has the other sign), small ones barely move it.
HELD_PATTERN = ((1, "large"), (1, "medium"), (-1, "large"), (-1, "medium"), (1, "small"),
                (-1, "small"), (1, "large"), (-1, "large"), (-1, "medium"), (1, "medium"))


def held_errors(plan, rng, count: int, *, run: int = 40) -> tuple:
    """Runs of ``run`` samples with a constant error, sign and size from :data:`HELD_PATTERN`.

    With ed = 0 inside a run, x1 = Ki·e holds and the accumulator walks to vmax (e > 0) or vmin
    (e < 0) and sits there; the step into the next run (ed != 0) makes it jump or leave the
    limit. Sizes: small, 1 to 63 LSB; medium, 3 to 7 degrees (x1 between about 0.3 and 0.7 with
    Ki = 0.1); large, 12 to 40 degrees (x1 saturated).
    """
    n = plan.n
    y = plan.ipm.y
    sizes = {"small": (1, 64), "medium": (3 << n, 7 << n), "large": (12 << n, 40 << n)}
    ysp = np.empty(count, dtype=np.int64)
    yv = np.empty(count, dtype=np.int64)
    for k, start in enumerate(range(0, count, run)):
        stop = min(start + run, count)
        sign, size = HELD_PATTERN[k % len(HELD_PATTERN)]
        level = int(rng.integers(y.min_int // 2, y.max_int // 2))
        ysp[start:stop] = level + sign * int(rng.integers(*sizes[size]))
        yv[start:stop] = level
    return _clip(plan, ysp), _clip(plan, yv)


def x_saturation(plan) -> tuple:
    """Short steps that drive x0 and x1 to each saturation bound and back to 0.

    Pairs of samples: (0 error, then a full-scale error), both signs, each held for a few
    samples so that x1 saturates while ed returns to 0.
    """
    y = plan.ipm.y
    big = y.max_int // 2
    pattern = [0, 0, big, big, big, 0, 0, -big, -big, -big, 0, 0, 1, -1, 0]
    ysp = np.array(pattern, dtype=np.int64)
    return _clip(plan, ysp), np.zeros(len(ysp), dtype=np.int64)
