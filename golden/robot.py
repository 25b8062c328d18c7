"""``python -m golden robot``: the closed-loop validation of docs/spec.md §6 (paper §6.2) and its report.

- ``robot --n 12 14 16 [--duration 10] [--float] --json``: one JSON object keyed by resolution
  (``"12"``, ``"14"``, ``"16"``, and ``"float64"`` with ``--float``), each holding
  ``final_error_deg``, ``rms_error_deg`` and ``overshoot_deg`` (3 × 5 lists, joint × segment,
  see :func:`golden.metrics.segment_metrics`), the wall and CPU time of the loop that ran it
  and the number of samples.
- ``robot --report [--float] [--out-dir DIR]``: writes ``DIR/robot.md`` with those tables and
  the plots ``robot_theta1.png``, ``robot_theta2.png``, ``robot_theta3.png`` (the angles
  against their set points, paper Figs 16-18) and ``robot_torque.png``; exits with status 1 when
  a full 10-s run misses its acceptance limit (:data:`ACCEPTANCE_DEG`).

Without ``--json`` or ``--report`` it prints a short table.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

__all__ = ["ACCEPTANCE_DEG", "SPEC_EXPECTED_DEG", "PLOT_FILES", "add_robot_parser",
           "main_robot", "acceptance", "process_times", "write_report", "plot_trajectories"]

#: Acceptance limit on |final error| at the end of every segment, every joint (degrees).
ACCEPTANCE_DEG = {"float64": 0.01, "12": 0.3, "14": 0.01, "16": 0.01}
#: What docs/spec.md §6 reports for an independent float64 model of this loop (degrees).
SPEC_EXPECTED_DEG = {"float64": 0.004, "16": 0.003, "12": 0.2}
#: The PNG files of the report.
PLOT_FILES = ("robot_theta1.png", "robot_theta2.png", "robot_theta3.png", "robot_torque.png")

_METRICS = (("final_error_deg", "Final error (set point − angle) at the last sample of each "
                                "segment, degrees"),
            ("rms_error_deg", "RMS error over the last 0.5 s of each segment, degrees"),
            ("overshoot_deg", "Overshoot past the new set point in the direction of the step, "
                              "degrees (unchanged set point: largest excursion either way)"))
_FULL_SAMPLES = 1_000_000


def add_robot_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``robot`` command to the ``subparsers`` of ``python -m golden``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The new sub-parser (its ``func`` default is :func:`main_robot`).
    """
    p = subparsers.add_parser(
        "robot", help="closed loop of docs/spec.md §6: three Fuzzy-PI controllers drive the arm",
        description="Closed-loop validation (docs/spec.md §6, paper §6.2): three Fuzzy-PI "
                    "controllers (Kp = 2000, Ki = 0.1) drive the Omni-class arm for 10 s at "
                    "t_s = 1e-5 s; errors per joint and segment.")
    p.add_argument("--n", type=int, nargs="+", default=[12, 14, 16], metavar="N",
                   help="fractional bits N of the fixed-point controllers, run together "
                        "(default 12 14 16)")
    p.add_argument("--t", type=int, default=10, help="fractional bits T (default 10)")
    p.add_argument("--duration", type=float, default=10.0, metavar="S",
                   help="simulated seconds from t = 0, at most 10 (default 10)")
    p.add_argument("--float", dest="float64", action="store_true",
                   help="also run the float64 controller (its own loop, timed separately)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--report", action="store_true",
                   help="write robot.md and the robot_*.png plots into --out-dir")
    p.add_argument("--out-dir", default="reports", metavar="DIR",
                   help="directory of the --report files (default: reports)")
    p.set_defaults(func=main_robot)
    return p


def acceptance(results: dict) -> dict:
    """Worst |final error| of each run against its limit (:data:`ACCEPTANCE_DEG`).

    Returns
    -------
    dict
        label -> ``{"worst_deg", "limit_deg" (None when there is none), "pass"}``
        (``pass`` is None when there is no limit or the run stopped before 10 s).
    """
    out = {}
    for label, r in results.items():
        values = [abs(v) for row in r["final_error_deg"] for v in row if v is not None]
        worst = max(values) if values else None
        limit = ACCEPTANCE_DEG.get(label)
        full = r["samples"] >= _FULL_SAMPLES
        ok = None if (limit is None or worst is None or not full) else bool(worst <= limit)
        out[label] = {"worst_deg": worst, "limit_deg": limit, "pass": ok}
    return out


def _order(labels):
    fixed = sorted((l for l in labels if l != "float64"), key=int)
    return fixed + (["float64"] if "float64" in labels else [])


def _label_text(label):
    return "float64" if label == "float64" else f"N = {label}"


def _fmt(v, digits=5, signed=True):
    return "—" if v is None else f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}"


def _environment() -> str:
    from .machine import machine

    try:
        load = "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        load = "load average unknown"
    import numba

    return f"{machine()}, numba {numba.__version__}; {load} when the report was written"


def process_times() -> dict:
    """Wall time since this process started (None where /proc does not tell) and its CPU time
    (user + system, this process only), in seconds."""
    cpu = sum(os.times()[:2])
    try:
        with open("/proc/self/stat") as fh:
            start = int(fh.read().rpartition(")")[2].split()[19]) / os.sysconf("SC_CLK_TCK")
        with open("/proc/uptime") as fh:
            wall = float(fh.read().split()[0]) - start
    except (OSError, ValueError, IndexError):
        wall = None
    return {"wall_s": wall, "cpu_s": cpu}


def _command_row(command) -> list:
    """The wall-time table's row of the whole command (none without ``command``)."""
    if command is None:
        return []
    wall = "—" if command["wall_s"] is None else f"{command['wall_s']:.1f}"
    return [f"| the whole command up to here: start of Python, imports, numba compilation, "
            f"both loops, metrics | — | {wall} | {command['cpu_s']:.1f} | — |"]


def _md_text(results: dict, t_bits: int, plots: bool, command: dict | None = None) -> str:
    from .setpoints import SETPOINTS_DEG, TORQUE_LIMITS_NM

    labels = _order(results)
    acc = acceptance(results)
    samples = max(r["samples"] for r in results.values())
    segments = len(SETPOINTS_DEG[0])
    seg_heads = " | ".join(f"{2 * k}–{2 * k + 2} s" for k in range(segments))
    lines = [
        "# Closed loop: three Fuzzy-PI controllers drive the Omni-class arm (paper §6.2, "
        "docs/spec.md §6)",
        "",
        f"The paper's controller (docs/spec.md §3, T = {t_bits}) on each joint, Kp = 2000, Ki = 0.1, "
        "torque limits " + ", ".join(f"±{hi:g}" for _, hi in TORQUE_LIMITS_NM)
        + " N·m (joints 1, 2, 3); the plant of `golden/plant.py`; t_s = 1e-5 s, "
        f"{samples} samples ({samples * 1e-5:g} s), at rest at θ = 0 at t = 0.",
        "",
        "Timing of sample n: y(n) = θ(n)·180/π rounded half up to [sM.N] (saturated), the "
        "set point rounded the same way; r(n) = FuzzyPI(ysp(n), y(n)) is applied as the "
        "joint torque r(n)·2^-N N·m over the step n → n+1 (sample-level model of "
        "`docs/numerics.md`, no pipeline delay; the RTL in the loop drives one sample per "
        "plant step and applies its r(n) the same way). The float64 controller (the "
        "arithmetic of `golden.general.reference.FloatFuzzyPI`, per sample) sees θ(n)·180/π and the "
        "exact set points, unquantised.",
        "",
        "Set points (degrees):",
        "",
        "| joint | " + seg_heads + " |",
        "|---|" + "---|" * segments,
    ]
    for j, row in enumerate(SETPOINTS_DEG):
        lines.append(f"| θ{j + 1} | " + " | ".join(f"{v:g}" for v in row) + " |")
    lines += [
        "",
        "## Acceptance",
        "",
        "Worst |final error| over every joint and segment, against the project's limit; "
        "docs/spec.md §6 quotes an independent float64 model of this loop.",
        "",
        "| controller | worst final error (°) | limit (°) | independent model of docs/spec.md §6 (°) "
        "| pass |",
        "|---|---|---|---|---|",
    ]
    for label in labels:
        a = acc[label]
        spec = SPEC_EXPECTED_DEG.get(label)
        verdict = {True: "yes", False: "NO", None: "—"}[a["pass"]]
        worst = "—" if a["worst_deg"] is None else f"{a['worst_deg']:.5f}"
        lines.append(f"| {_label_text(label)} | {worst} | "
                     f"{'—' if a['limit_deg'] is None else a['limit_deg']} | "
                     f"{'—' if spec is None else ('about ' if label == '12' else '') + str(spec)} | "
                     f"{verdict} |")
    for key, title in _METRICS:
        lines += ["", f"## {title}", "", "| controller | joint | " + seg_heads + " |",
                  "|---|---|" + "---|" * segments]
        for label in labels:
            for j, row in enumerate(results[label][key]):
                lines.append(f"| {_label_text(label)} | θ{j + 1} | "
                             + " | ".join(_fmt(v, signed=key == "final_error_deg")
                                          for v in row) + " |")
    lines += ["", "## Wall time", "",
              "| loop | samples | wall (s) | CPU (s) | golden TS-FIM evaluations |",
              "|---|---|---|---|---|"]
    seen = set()
    for label in labels:
        r = results[label]
        if r["loop"] in seen:
            continue
        seen.add(r["loop"])
        same = [results[l].get("tsfim_evaluated") for l in labels
                if results[l]["loop"] == r["loop"]]
        evals = None if None in same else sum(same)
        lines.append(f"| {r['loop']} | {r['samples']} | {r['wall_time_s']:.1f} | "
                     f"{r['cpu_time_s']:.1f} | {'—' if evals is None else evals} |")
    lines += _command_row(command)
    lines += [
        "",
        "Each loop is one plain loop over the samples of one arm, compiled by numba when the "
        "command starts (no cache: every run is cold, compilation included in the first "
        "loop's time); the fixed-point resolutions run one arm after the other in one "
        "`ClosedLoop.run`, with the IPM and IM of `golden.fuzzypi` and the TS-FIM memoised "
        "on (X0, X1), every table entry computed by `golden.general.model.evaluate` (the last "
        "column counts those evaluations). Acceptance of the speed: `python -m golden robot "
        "--n 12 14 16 --float --duration 10` in at most 30 s wall time, cold. CPU time is "
        "this process only; on a busy machine it is the better figure.",
        "",
    ]
    lines += _lsb_kick_text(labels)
    if plots:
        lines += ["## Plots", "",
                  "Angles against their set points, and the error on a symmetric log scale "
                  "(linear within ±0.001°; paper Figs 16–18): [θ1](robot_theta1.png), [θ2](robot_theta2.png), "
                  "[θ3](robot_theta3.png). Torques, one column per controller (1-ms bins: "
                  "mean line, min–max band; the band shows the sample-to-sample chatter of "
                  "the torque, which the 1-ms mean hides): [robot_torque.png](robot_torque.png).",
                  "",
                  "![θ1](robot_theta1.png)", "", "![θ2](robot_theta2.png)", "",
                  "![θ3](robot_theta3.png)", "", "![torques](robot_torque.png)", ""]
    lines += [f"Produced by `python -m golden robot --report` on {_environment()}.", ""]
    return "\n".join(lines)


def _lsb_kick_text(labels) -> list:
    """Why the coarse resolutions chatter: the TS-FIM output for one sensor LSB of ED."""
    from .fuzzypi import gain_sat
    from .general.model import evaluate_pair
    from .scenario import joint_plans

    fixed = [l for l in labels if l != "float64"]
    if not fixed:
        return []
    parts = []
    for label in fixed:
        plan = joint_plans(n=int(label))[0]
        n = plan.n
        x0 = gain_sat(plan.ipm.kp_q, 1, n)         # X0 of ED = 1 LSB
        vd = int(evaluate_pair(plan.tsfim, x0, 0, divider="binary32"))
        parts.append(f"N = {n}: X0 = {x0 * 2.0 ** -n:.4g}, VD = {vd * 2.0 ** -n:.4g} N·m")
    return ["## Why the torque chatters at coarse N", "",
            "A change of the sensor by one LSB (2^-N degree) between two samples is ED = 1 LSB, "
            "so X0 = sat(2000·2^-N) and the TS-FIM adds VD(X0, X1 ≈ 0) to the accumulator in "
            "that one sample (golden model): " + "; ".join(parts) + ". At N = 12 this step is "
            "larger than the ±0.2 N·m limits of joints 1 and 3, so near the set point the "
            "torque swings between its limits whenever the angle crosses a sensor LSB "
            "(the bands of the torque plot). These kicks, not the slow integral push of X1, "
            "then set the accumulator, which is the likely reason why the N = 12 error stops "
            "falling a fraction of a degree from the set point (the flat N = 12 curves of the "
            "error panels); the finer resolutions keep converging like float64.", ""]


def plot_trajectories(trajectories: dict, out_dir, *, ts: float = 1e-5, bin_samples: int = 100):
    """Write the four PNGs of :data:`PLOT_FILES` into ``out_dir``.

    Parameters
    ----------
    trajectories : dict
        label -> :class:`golden.closed_loop.Trajectory` (as ``simulate(keep=True)`` returns).
    out_dir : path
        Directory.
    ts : float
        Sample period (s).
    bin_samples : int
        Samples per plotted point (angles: one sample per bin; torques: min, mean and max).

    Returns
    -------
    list of pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .setpoints import SEGMENT_SECONDS, SETPOINTS_DEG

    out = Path(out_dir)
    labels = _order(trajectories)
    colours = {"12": "tab:red", "14": "tab:orange", "16": "tab:blue", "float64": "black"}
    paths = []

    def series(label, what, j):
        traj = trajectories[label]
        data = getattr(traj, what)[:, traj.labels.index(label), j]
        return data

    for j in range(3):
        fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(11, 7), sharex=True,
                                         gridspec_kw={"height_ratios": (3, 2)})
        samples = 0
        for label in labels[::-1]:         # float64 first, N = 12 on top
            th = series(label, "theta_deg", j)
            samples = max(samples, th.shape[0])
            idx = np.arange(0, th.shape[0], bin_samples)
            t = idx * ts
            ax.plot(t, th[idx], color=colours.get(label), lw=1.0, label=_label_text(label))
            sp = np.asarray(SETPOINTS_DEG[j])[np.minimum(idx // round(SEGMENT_SECONDS / ts),
                                                         len(SETPOINTS_DEG[j]) - 1)]
            ax_err.plot(t, sp - th[idx], color=colours.get(label), lw=0.8,
                        label=_label_text(label))
        edges = np.arange(len(SETPOINTS_DEG[j]) + 1) * SEGMENT_SECONDS
        ax.step(edges, list(SETPOINTS_DEG[j]) + [SETPOINTS_DEG[j][-1]], where="post",
                color="0.5", ls="--", lw=1.0, label="set point")
        ax.set_xlim(0, samples * ts)
        ax.set_ylabel(f"θ{j + 1} (degrees)")
        ax.set_title(f"Joint {j + 1}: angle against its set point")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
        ax_err.set_yscale("symlog", linthresh=1e-3)
        ax_err.set_ylabel("set point − θ (degrees)")
        ax_err.set_xlabel("t (s)")
        ax_err.grid(alpha=0.3)
        fig.tight_layout()
        path = out / PLOT_FILES[j]
        fig.savefig(path, dpi=90, metadata={"Software": None})
        plt.close(fig)
        paths.append(path)

    fig, axes = plt.subplots(3, len(labels), figsize=(4 * len(labels) + 2, 8), sharex=True,
                             sharey="row", squeeze=False)
    for c, label in enumerate(labels):
        for j in range(3):
            ax = axes[j][c]
            tau = series(label, "torque_nm", j)
            bins = tau.shape[0] // bin_samples
            if bins:
                b = tau[:bins * bin_samples].reshape(bins, bin_samples)
                t = (np.arange(bins) + 0.5) * bin_samples * ts
                ax.fill_between(t, b.min(axis=1), b.max(axis=1), color=colours.get(label),
                                alpha=0.3, lw=0)
                ax.plot(t, b.mean(axis=1), color="black" if label != "float64" else "0.3",
                        lw=0.6)
            ax.grid(alpha=0.3)
            if c == 0:
                ax.set_ylabel(f"τ{j + 1} (N·m)")
            if j == 0:
                ax.set_title(_label_text(label))
            if j == 2:
                ax.set_xlabel("t (s)")
    fig.suptitle("Joint torques r(n), 1-ms bins: mean (line) and min–max (band)")
    fig.tight_layout()
    path = out / PLOT_FILES[3]
    fig.savefig(path, dpi=90, metadata={"Software": None})
    plt.close(fig)
    paths.append(path)
    return paths


def write_report(out_dir, results: dict, trajectories: dict | None, *, t_bits: int,
                 ts: float = 1e-5, command: dict | None = None) -> Path:
    """Write ``robot.md`` (and the plots when ``trajectories`` is given) into ``out_dir``;
    ``command``: :func:`process_times` at the end of the loops, for the wall-time table."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if trajectories is not None:
        plot_trajectories(trajectories, out, ts=ts)
    path = out / "robot.md"
    path.write_text(_md_text(results, t_bits, trajectories is not None, command))
    return path


def _print_table(results, command):
    acc = acceptance(results)
    for label in _order(results):
        r = results[label]
        a = acc[label]
        print(f"{_label_text(label):9s}  worst |final error| {a['worst_deg']:.5f} deg  "
              f"(limit {a['limit_deg']}, pass {a['pass']})  loop wall {r['wall_time_s']:.1f} s, "
              f"CPU {r['cpu_time_s']:.1f} s")
        for j, row in enumerate(r["final_error_deg"]):
            print(f"    θ{j + 1} final error: " + "  ".join(_fmt(v) for v in row))
    wall = "unknown" if command["wall_s"] is None else f"{command['wall_s']:.1f} s"
    print(f"whole command up to the end of the loops (numba compilation included): wall "
          f"{wall}, CPU {command['cpu_s']:.1f} s")


def main_robot(args) -> int:
    """Run the ``robot`` command from parsed arguments (see :func:`add_robot_parser`).

    Returns
    -------
    int
        Exit status: 0, or 1 when ``--report`` was asked for and a full run misses its limit.
        Bad parameters raise ``golden.cli.CLIError`` (printed as one ``error:`` line, status 2).
    """
    from .closed_loop import simulate
    from .errors import CLIError

    if args.json and args.report:
        raise CLIError("--json and --report do not go together (the report goes to files)")
    try:
        run = simulate(resolutions=tuple(args.n), float64=args.float64,
                       duration=args.duration, t=args.t, keep=args.report)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc)) from None
    command = process_times()
    results = run["results"]
    if args.json:
        print(json.dumps(results, sort_keys=True))
        return 0
    if args.report:
        write_report(args.out_dir, results, run["trajectories"], t_bits=args.t,
                     command=command)
        print(f"wrote {args.out_dir}/robot.md and " + ", ".join(PLOT_FILES))
        _print_table(results, command)
        return 0 if all(a["pass"] is not False for a in acceptance(results).values()) else 1
    _print_table(results, command)
    return 0
