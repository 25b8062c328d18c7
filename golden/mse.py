"""The MSE test of paper §6.1 (docs/spec.md §4) and the control-surface figure (paper Figs 13-14).

Z = 10000 points, a 100 x 100 grid of ``linspace(-1, 1, 100)`` for x0 and x1. The hardware (the
bit-exact golden model) sees the points rounded half up to ``[sV.N]`` and saturated at
``1 - 2^-N``; the reference is the float64 TS-FIM on the exact points; ``MSE = mean((v_ref -
vd)^2)``. The accuracy target is the *ideal quantiser* (exact TS-FIM on the quantised inputs,
rounded once to ``[sV.N]``): golden MSE / ideal MSE <= 1.05 (``RATIO_LIMIT``). The figures are
those of :func:`golden.general.mse.mse_system` (the one MSE computation, for every system) on
this grid; :func:`mse_point` is its row of the paper's table.

:func:`write_reports` writes ``mse.md``, ``mse.csv`` and ``surface_n8_t4.png`` for the paper's
sweep N in {8, 10, 12, 14, 16} x T in {4, 6, 8, 10}, with the paper's figures read at run time
from ``paper_mse.csv`` (directory ``$PAPER_DIR``, default ``golden/data/``, the paper's tables kept
in the package).
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np

from .general.convert import load_controller
from .general.model import evaluate_pair
from .general.mse import RATIO_LIMIT, mse_system
from .quantise import to_fixed

__all__ = ["GRID_POINTS", "TABLE_N", "TABLE_T", "RATIO_LIMIT", "RANDOM_PASS_RATE", "CSV_COLUMNS",
           "grid", "PAPER_DATA", "paper_dir", "read_paper_mse", "spec_for", "mse_point",
           "mse_table", "random_specs", "random_report", "write_reports", "plot_surface"]

#: Points per axis of the MSE grid (paper §6.1: 100 x 100 = 10000 points).
GRID_POINTS = 100
#: The paper's sweep (Table 5).
TABLE_N = (8, 10, 12, 14, 16)
TABLE_T = (4, 6, 8, 10)
#: Acceptance over random specs (``golden.general.random_system.random_grid_system``): this
#: share within RATIO_LIMIT.
RANDOM_PASS_RATE = 0.95
#: Columns of ``mse.csv``.
CSV_COLUMNS = ("N", "T", "golden_mse", "ideal_mse", "ratio", "paper_mse", "points",
               "differ_from_ideal", "max_lsb_from_ideal", "pass")

#: The paper's tables, package data of ``golden`` (``golden/data/README.md``).
PAPER_DATA = Path(__file__).resolve().parent / "data"


def grid(points: int = GRID_POINTS):
    """The exact grid points ``(x0, x1)``, each of shape (points, points), x0 along axis 0."""
    g = np.linspace(-1.0, 1.0, points)
    return np.meshgrid(g, g, indexing="ij")


def paper_dir() -> Path:
    """Directory of the paper's CSV tables: ``$PAPER_DIR`` or :data:`PAPER_DATA`."""
    env = os.environ.get("PAPER_DIR")
    return Path(env) if env else PAPER_DATA


def read_paper_mse(directory=None) -> dict:
    """The paper's MSE per N from ``paper_mse.csv`` (columns ``N``, ``MSE_vs_float64``)."""
    path = Path(directory if directory is not None else paper_dir()) / "paper_mse.csv"
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"paper_mse.csv not found at {path}; set PAPER_DIR to the "
                                f"directory holding the paper's tables") from None
    rows = list(csv.DictReader(io.StringIO(text)))
    if not rows or not {"N", "MSE_vs_float64"} <= set(rows[0]):
        raise ValueError(f"{path}: expected columns N, MSE_vs_float64")
    return {int(r["N"]): float(r["MSE_vs_float64"]) for r in rows}


def spec_for(n: int, t: int, spec_file=None):
    """The system of the paper's controller at (n, t), or of the controller of ``spec_file``
    (:func:`golden.general.convert.load_controller`) at (n, t)."""
    return load_controller(spec_file, n=n, t=t).system


def mse_point(spec, *, points: int = GRID_POINTS,
              divider: str = "binary32", rules: str = "all") -> dict:
    """The paper-table row of one controller: :func:`golden.general.mse.mse_system` (the one
    MSE computation) of its system on the ``points`` x ``points`` grid, output 0.

    ``spec`` is a :class:`~golden.general.system.FuzzySystem` of two inputs (a v1 file is read
    into its system by :func:`golden.general.convert.load_controller`). ``divider`` is the quotient of the golden model,
    ``"binary32"`` (default, the paper's) or ``"fixed"`` (:mod:`golden.quotient`); it is
    recorded in the result. ``rules="active"`` first checks the active-rule precondition
    (:func:`golden.general.active.active_violation`, ValueError when it fails): the active
    machine gives the same VD.

    Returns
    -------
    dict
        ``n``, ``t``, ``divider``, ``points``, ``mse`` (golden), ``ideal_mse``, ``ratio``
        (``mse / ideal_mse``; 1.0 when both are 0), ``differ_from_ideal`` (samples where VD
        differs from the ideal quantiser), ``max_lsb_from_ideal``, ``max_abs_error`` (golden
        vs float64), ``pass`` (the paper table's acceptance: ratio <= RATIO_LIMIT).
    """
    from .general.plan import make_general_plan
    from .general.system import FuzzySystem

    if isinstance(spec, FuzzySystem) and spec.k == 2:
        plan = make_general_plan(spec)
    else:
        raise TypeError(f"spec must be a two-input FuzzySystem, not {spec!r}")
    if rules not in ("all", "active"):
        raise ValueError(f"rules must be all or active, not {rules!r}")
    if rules == "active":
        from .general.active import active_violation

        why = active_violation(plan)
        if why:
            raise ValueError(why)
    r = mse_system(plan.system, plan=plan, total=points * points, divider=divider)
    o = r["outputs"][0]
    return {"n": r["n"], "t": r["t"], "divider": divider, "points": r["samples"],
            **{key: o[key] for key in ("mse", "ideal_mse", "ratio", "differ_from_ideal",
                                       "max_lsb_from_ideal", "max_abs_error")},
            "pass": bool(o["ratio"] <= RATIO_LIMIT)}


def mse_table(*, ns=TABLE_N, ts=TABLE_T, spec_file=None, paper=None) -> list:
    """One row per (N, T): the :func:`mse_point` figures and the paper's MSE for that N.

    ``paper`` is the mapping N -> MSE of :func:`read_paper_mse` (read when None).
    """
    if paper is None:
        paper = read_paper_mse()
    rows = []
    for n in ns:
        for t in ts:
            r = mse_point(spec_for(n, t, spec_file))
            r["paper_mse"] = paper.get(n)
            rows.append(r)
    return rows


def random_specs(seeds) -> list:
    """:func:`mse_point` of ``golden.general.random_system.random_grid_system(seed)`` for every
    seed, with the seed and the plan's guard bits (``mu_guard``, ``coef_guard``) in each row."""
    from .general.plan import make_general_plan
    from .general.random_system import random_grid_system

    rows = []
    for seed in seeds:
        system = random_grid_system(int(seed))
        gp = make_general_plan(system)
        r = mse_point(system)
        r.update(seed=int(seed), f0=len(system.inputs[0].mfs), f1=len(system.inputs[1].mfs),
                 mu_guard=gp.m - system.n, coef_guard=gp.cf - system.n)
        rows.append(r)
    return rows


def random_report(rows) -> str:
    """Markdown summary of :func:`random_specs` rows (``reports/accuracy.md``)."""
    seeds = [r["seed"] for r in rows]
    passed = sum(r["pass"] for r in rows)
    ratios = np.array([r["ratio"] for r in rows])
    worst = sorted(rows, key=lambda r: -r["ratio"])[:10]
    guarded = sum(1 for r in rows if r["mu_guard"] or r["coef_guard"])
    lines = [
        "# Accuracy of random specs against the ideal quantiser (docs/spec.md §4)",
        "",
        "Specs: `golden.general.random_system.random_grid_system(seed)` for seeds "
        f"{min(seeds)}–{max(seeds)} "
        f"({len(rows)} specs; F0, F1 in [2, 9], N in 4..20, T in 2..12, coefficients uniform in "
        "(-1, 1)). Each on the MSE grid of paper §6.1 (`golden.mse.mse_point`): golden MSE / "
        f"ideal-quantiser MSE <= {RATIO_LIMIT}. Width plan with the guard bits of "
        "docs/numerics.md (\"Guard bits\").",
        "",
        f"- within {RATIO_LIMIT}: **{passed} of {len(rows)} ({passed / len(rows):.1%})**, "
        f"target {RANDOM_PASS_RATE:.0%}",
        f"- ratio: median {np.median(ratios):.4f}, 99th percentile "
        f"{np.percentile(ratios, 99):.4f}, worst {ratios.max():.4f}",
        f"- specs with guard bits: {guarded} of {len(rows)}",
        "",
        "| seed | N | T | F0 | F1 | mu guard | coef guard | ratio | pass |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in worst:
        lines.append(f"| {r['seed']} | {r['n']} | {r['t']} | {r['f0']} | {r['f1']} | "
                     f"{r['mu_guard']} | {r['coef_guard']} | {r['ratio']:.4f} | "
                     f"{'yes' if r['pass'] else 'NO'} |")
    lines += ["", "(the ten worst ratios)", "",
              f"Produced by `python -m golden mse --random {len(rows)} --seed {min(seeds)} "
              f"--report FILE` on {_environment()}.", ""]
    return "\n".join(lines)


def _environment() -> str:
    import matplotlib

    from .machine import machine

    return f"{machine()}, matplotlib {matplotlib.__version__}"


def _csv_text(rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows:
        w.writerow([r["n"], r["t"], f"{r['mse']:.6e}", f"{r['ideal_mse']:.6e}",
                    f"{r['ratio']:.6f}",
                    "" if r["paper_mse"] is None else f"{r['paper_mse']:.3e}",
                    r["points"], r["differ_from_ideal"], r["max_lsb_from_ideal"],
                    int(r["pass"])])
    return buf.getvalue()


def _md_text(rows, spec_label) -> str:
    worst = max(rows, key=lambda r: r["ratio"])
    lines = [
        "# MSE of the TS-FIM against float64 (paper §6.1, docs/spec.md §4)",
        "",
        f"Controller: {spec_label}. Grid: {GRID_POINTS} x {GRID_POINTS} points of "
        f"`linspace(-1, 1, {GRID_POINTS})`; the golden model sees them rounded half up to "
        "[sV.N] (saturated at 1 - 2^-N); the reference is float64 on the exact points; "
        "MSE = mean((v_ref - vd)^2). The ideal quantiser is the exact TS-FIM on the quantised "
        "inputs, rounded once to [sV.N]. Acceptance: golden / ideal <= "
        f"{RATIO_LIMIT} at every (N, T).",
        "",
        "Golden = the bit-exact integer model (`golden.general.model`, `docs/numerics.md`), "
        "the model "
        "the generated hardware is checked against bit for bit. Paper = Table 5 of the paper (`paper_mse.csv`, one value per N: the paper "
        "reports no effect of T).",
        "",
        "| N | T | golden MSE | ideal-quantiser MSE | ratio | paper MSE | samples != ideal "
        "| max LSB from ideal | pass |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paper = "" if r["paper_mse"] is None else f"{r['paper_mse']:.2e}"
        lines.append(f"| {r['n']} | {r['t']} | {r['mse']:.4e} | {r['ideal_mse']:.4e} | "
                     f"{r['ratio']:.4f} | {paper} | {r['differ_from_ideal']} | "
                     f"{r['max_lsb_from_ideal']} | {'yes' if r['pass'] else 'NO'} |")
    lines += [
        "",
        f"Worst ratio: {worst['ratio']:.4f} at N = {worst['n']}, T = {worst['t']}; "
        f"{'all' if all(r['pass'] for r in rows) else 'NOT all'} points meet the target.",
        "",
        "The control surface at N = 8, T = 4 beside float64 (paper Figs 13-14), and their "
        "difference in LSBs: [surface_n8_t4.png](surface_n8_t4.png).",
        "",
        f"Produced by `python -m golden mse --table` on {_environment()}.",
        "",
    ]
    return "\n".join(lines)


def plot_surface(spec, path, *, points: int = GRID_POINTS) -> Path:
    """Write a PNG: the golden control surface of the two-input system ``spec`` beside the
    float64 one (paper Figs 13-14), and their difference in LSBs of ``[sV.N]``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .general.plan import make_general_plan
    from .general.reference import evaluate_float

    plan = make_general_plan(spec)
    x0, x1 = grid(points)
    vd = plan.outputs[0].scale.to_phys(
        evaluate_pair(plan, to_fixed(x0, plan.x), to_fixed(x1, plan.x), divider="binary32"),
        spec.n)
    v_ref = evaluate_float(spec, np.column_stack([x0.ravel(), x1.ravel()]))
    v_ref = v_ref[:, 0].reshape(x0.shape)
    fig = plt.figure(figsize=(15, 4.8))
    for i, (z, title) in enumerate(((vd, f"golden model, N = {spec.n}, T = {spec.t} "
                                         f"(V = {spec.n + 1})"),
                                    (v_ref, "float64 reference"))):
        ax = fig.add_subplot(1, 3, i + 1, projection="3d")
        ax.plot_surface(x0, x1, z, cmap="viridis", linewidth=0, antialiased=False)
        ax.set_xlabel("$x_0$")
        ax.set_ylabel("$x_1$")
        ax.set_zlabel("$v_d$")
        ax.set_title(title)
        ax.view_init(elev=30, azim=-135)
    ax = fig.add_subplot(1, 3, 3)
    err = (vd - v_ref) * 2.0 ** spec.n
    im = ax.imshow(err.T, origin="lower", extent=(-1, 1, -1, 1), cmap="coolwarm",
                   vmin=-np.abs(err).max(), vmax=np.abs(err).max())
    ax.set_xlabel("$x_0$")
    ax.set_ylabel("$x_1$")
    ax.set_title("golden - float64 (LSB)")
    fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)
    return path


def write_reports(out_dir="reports", *, spec_file=None, ns=TABLE_N, ts=TABLE_T) -> list:
    """Write ``mse.md``, ``mse.csv`` and ``surface_n8_t4.png`` into ``out_dir``; return the rows."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = mse_table(ns=ns, ts=ts, spec_file=spec_file)
    label = ("the paper's controller (docs/spec.md §3)" if spec_file is None
             else f"`{Path(spec_file).name}`")
    (out / "mse.csv").write_text(_csv_text(rows))
    (out / "mse.md").write_text(_md_text(rows, label))
    plot_surface(spec_for(8, 4, spec_file), out / "surface_n8_t4.png")
    return rows

