"""The one MSE computation, for every system (``python -m golden mse`` of a v2 spec, ``--fis``,
``--fll``; each row of the paper's table, :func:`golden.mse.mse_point`): per output, the golden
model's MSE against the float64 reference next to the ideal quantiser's, and its largest and
RMS error in output LSBs at the rounded inputs.

The points: a grid of ``linspace(lo, hi, P)`` per input, P = ceil(10000^(1/k)) (at least 2),
about 10 000 points as in paper §6.1. The hardware sees them rounded to the ports (clamped,
``Scale.to_raw``); the reference (:func:`golden.general.reference.evaluate_float`) is the
float64 system at the exact points. The ideal quantiser
(:func:`golden.general.reference.ideal_quantiser`) is the value at the rounded inputs, rounded
once to the output's raw grid (exactly, for a piecewise-linear system). ``MSE = mean((ref - y)^2)`` in
the output's physical units. The error in LSBs is |y - float64 at the rounded inputs| / (s_y
2^-N). The goals (``pass``): golden / ideal <= :data:`RATIO_LIMIT` and, in LSBs, max <= 1
for a piecewise-linear system, RMS <= 1 and max <= 4 with smooth MFs (docs/numerics.md §4.2). The
reference uses the system as given (an imported file's exact breakpoints, when the plan has
them rounded).
"""

from __future__ import annotations

import math

import numpy as np

from .model import evaluate
from .plan import make_general_plan
from .reference import evaluate_float, ideal_quantiser
from .system import FuzzySystem

__all__ = ["GRID_TOTAL", "RATIO_LIMIT", "grid_points", "mse_system"]

#: Acceptance: golden MSE / ideal-quantiser MSE at most this (docs/spec.md §4).
RATIO_LIMIT = 1.05

#: About this many points in the grid (paper §6.1: 100 x 100).
GRID_TOTAL = 10_000


def grid_points(system: FuzzySystem, total: int = GRID_TOTAL):
    """(P, x): P points per input and the grid, float64 (P^k, k) in physical units."""
    k = system.k
    p = max(2, math.ceil(round(total ** (1.0 / k), 9)))
    axes = [np.linspace(i.lo, i.hi, p) for i in system.inputs]
    mesh = np.meshgrid(*axes, indexing="ij")
    return p, np.column_stack([m.ravel() for m in mesh])


def _on_output_grid(system: FuzzySystem, plan) -> FuzzySystem:
    """``system`` with its outputs' scales fixed to ``plan``'s, when they differ (a controller
    loaded into a retunable core, whose port scales are the core's: the ideal quantiser then
    rounds to the core's output grid, golden.general.tunable)."""
    import dataclasses

    from .scaling import output_scales

    want = tuple(op.scale for op in plan.outputs)
    if output_scales(system) == want:
        return system
    outs = tuple(dataclasses.replace(out, scale=sc.scale, center=sc.center)
                 for out, sc in zip(system.outputs, want))
    return dataclasses.replace(system, outputs=outs)


def mse_system(system: FuzzySystem, *, plan=None, total: int = GRID_TOTAL,
               divider: str = "fixed") -> dict:
    """Golden and ideal-quantiser MSE, and the error in LSBs, of every output on the grid.

    ``plan``: the system's plan (default ``make_general_plan(system)``; a retunable core's,
    ``golden.general.tunable.core_plan``, whose output scales are the core's: the ideal
    quantiser then rounds to that grid); ``divider``: the golden model's quotient of a
    ``wtaver`` system.
    Returns ``name``, ``n``, ``t``, ``k``, ``samples``, ``per_input`` (P), ``smooth``,
    ``limit`` (the goals, as text), ``pass`` (every output meets them) and ``outputs``: per
    output ``output`` (its name), ``lsb`` (physical), ``mse``, ``ideal_mse``, ``ratio`` (1.0
    when both are 0), ``max_lsb`` and ``rms_lsb`` (golden vs float64 at the rounded inputs, in
    LSBs), ``differ_from_ideal`` (samples where the raw output differs from the ideal
    quantiser's), ``max_lsb_from_ideal``, ``max_abs_error`` (golden vs float64 at the exact
    points, physical), ``pass``.
    """
    if not isinstance(system, FuzzySystem):
        raise TypeError(f"system must be a FuzzySystem, not {system!r}")
    plan = make_general_plan(system) if plan is None else plan
    smooth = any(not m.piecewise for i in system.inputs for m in i.mfs)
    n = system.n
    p, x = grid_points(system, total)
    raw = np.column_stack([ip.scale.to_raw(np.clip(x[:, j], inp.lo, inp.hi), n)
                           for j, (inp, ip) in enumerate(zip(system.inputs, plan.inputs))])
    xr = np.column_stack([ip.scale.to_phys(raw[:, j], n) for j, ip in enumerate(plan.inputs)])
    vd = evaluate(plan, raw, divider=divider)["vd"]
    ref = evaluate_float(system, x)
    ref_r = evaluate_float(system, xr)
    ideal_raw = ideal_quantiser(_on_output_grid(system, plan), raw)
    outs = []
    for o, op in enumerate(plan.outputs):
        sc = op.scale
        lsb = math.ldexp(sc.scale, -n)
        y = sc.to_phys(vd[:, o], n)
        vq = ideal_raw[:, o]
        yq = sc.to_phys(vq, n)
        mse = float(np.mean((ref[:, o] - y) ** 2))
        ideal = float(np.mean((ref[:, o] - yq) ** 2))
        ratio = mse / ideal if ideal > 0 else (1.0 if mse == 0 else float("inf"))
        diff = np.abs(vd[:, o] - vq)
        err = np.abs(y - ref_r[:, o]) / lsb
        mx, rms = float(np.max(err)), float(np.sqrt(np.mean(err ** 2)))
        good = (rms <= 1.0 and mx <= 4.0) if smooth else mx <= 1.0
        outs.append({"output": op.name, "lsb": lsb, "mse": mse, "ideal_mse": ideal,
                     "ratio": ratio, "max_lsb": mx, "rms_lsb": rms,
                     "differ_from_ideal": int(np.count_nonzero(diff)),
                     "max_lsb_from_ideal": int(diff.max()),
                     "max_abs_error": float(np.max(np.abs(ref[:, o] - y))),
                     "pass": bool(ratio <= RATIO_LIMIT and good)})
    limit = (f"ratio <= {RATIO_LIMIT}, "
             + ("RMS <= 1 and max <= 4 LSB" if smooth else "max <= 1 LSB"))
    return {"name": system.name, "n": n, "t": system.t, "k": system.k,
            "samples": int(x.shape[0]), "per_input": p, "smooth": smooth, "limit": limit,
            "outputs": outs, "pass": all(r["pass"] for r in outs)}
