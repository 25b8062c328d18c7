"""One point of an exploration, as one Dask task: generate, check, MSE, synthesise.

:func:`run_point` elaborates the point for each target as ``python -m synth --target T`` does,
computes the key of each target (the SHA of the Verilog, the target, the worker's tool
versions, the flow settings and the check backend) and returns at once when every key is among
the ``done`` ones (a resumed sweep). Otherwise it runs, once per distinct Verilog, the short
bit-exact check (:mod:`synth.explore.check`) and the MSE against float64
(:func:`golden.mse.mse_point`) and, when the check passed, ``synth.cli.run_one`` for each target
still to do. Every failure is caught and returned as a row with its ``error``; the task itself
does not raise, so one point never stops a sweep.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import socket
import time

__all__ = ["TARGETS", "Settings", "tool_versions", "point_key", "run_point", "error_rows",
           "unified"]

#: Synthesis targets.
TARGETS = ("xc6v", "ecp5")

_ERROR_CHARS = 400


class Settings(dict):
    """Flow settings that every point of a sweep shares (part of the key)::

        check, check_samples, check_sim, seed, timeout_s, ecp5_freq, ecp5_seed, router
    """

    DEFAULTS = {"check": "auto", "check_samples": None, "check_sim": "icarus", "seed": 1,
                "timeout_s": 3600.0, "ecp5_freq": 25.0, "ecp5_seed": 1, "router": "router2"}

    def __init__(self, **kw):
        bad = sorted(set(kw) - set(self.DEFAULTS))
        if bad:
            raise TypeError(f"unknown setting {bad[0]!r}")
        super().__init__({**self.DEFAULTS, **kw})

    def freq(self, point) -> float:
        """ECP5 target clock of ``point``: its ``fmax`` generator option when it has one (a
        design pipelined for a clock is placed and routed for that clock), else ``ecp5_freq``."""
        return float(point.get("fmax") or self["ecp5_freq"])

    def flow(self, target, point) -> dict:
        """The settings that change the synthesis result of ``point`` on ``target``."""
        if target == "ecp5":
            return {"freq": self.freq(point), "seed": self["ecp5_seed"],
                    "router": self["router"]}
        return {"timing": True}


def tool_versions(target) -> dict:
    """Versions of the tools of ``target`` on this machine (cached per process)."""
    from synth import tools

    if target == "xc6v":
        return {"yosys": tools.yosys_version()}
    return {"yosys": tools.yosys_version(), "nextpnr-ecp5": tools.nextpnr_ecp5_version()}


def point_key(verilog_sha, target, versions, flow, check) -> str:
    """16 hex digits of the SHA-256 of everything a result depends on."""
    text = json.dumps({"verilog_sha": verilog_sha, "target": target, "tools": versions,
                       "flow": flow, "check": check}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _one_line(stage, exc) -> str:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    return f"{stage}: {type(exc).__name__}: {msg}"[:_ERROR_CHARS]


def _base_row(point, target):
    from .grid import label, option_column

    row = {"point": label(point), "target": target}
    for dest, value in point.items():
        row[option_column(dest)] = value
    return row


def error_rows(point, targets, error, **extra) -> list:
    """One row per target of ``point`` holding ``error`` (and ``extra`` cells)."""
    return [{**_base_row(point, t), **extra, "error": error} for t in targets]


def unified(row) -> dict:
    """``fmax_mhz``, ``lut``, ``dsp`` of a row from its target's own columns."""
    if row.get("target") == "ecp5":
        return {"fmax_mhz": row.get("fmax_ecp5_mhz"), "lut": row.get("ecp5_lut4"),
                "dsp": row.get("ecp5_mult18")}
    return {"fmax_mhz": row.get("v6_estimate_mhz"), "lut": row.get("NLUT"),
            "dsp": row.get("NMULT")}


def _mse(source, point):
    """MSE of the golden model at the point's N, T and spec; options that ``mse_point``
    names in its signature are passed to it."""
    from golden.mse import mse_point, spec_for

    spec = spec_for(int(source.config["N"]), int(source.config["T"]), point.get("spec"))
    accepted = inspect.signature(mse_point).parameters
    extra = {k: v for k, v in point.items()
             if k in accepted and k not in ("spec", "n", "t", "points")}
    r = mse_point(spec, **extra)
    return {"mse": r["mse"], "ideal_mse": r["ideal_mse"]}


def _synth_argv(point, target, settings, workdir):
    from .grid import argv

    # the point's own bit-exact check ran on its RTL (synth.explore.check); the netlist check
    # of python -m synth (a Verilator build of the mapped netlist per point) is left to it
    out = ["--target", target, *argv(point), "--workdir", workdir,
           "--timeout", str(settings["timeout_s"]), "--netlist-check", "0"]
    if target == "ecp5":
        out += ["--freq", str(settings.freq(point)), "--seed", str(settings["ecp5_seed"]),
                "--router", settings["router"]]
    return out


def _synthesise(args, workdir, verilog_sha):
    from synth.cli import run_one
    from synth.results_csv import row_from_result

    result = run_one(args)
    if result["verilog_sha"] != verilog_sha:
        raise RuntimeError(f"the generator gave different Verilog for the synthesis run "
                           f"({result['verilog_sha']} != {verilog_sha}): not deterministic")
    with open(os.path.join(workdir, "result.json"), "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)
    return row_from_result(result, rules=result.get("rules"))


def _synth_args(point, target, settings, workdir):
    from synth.cli import build_parser

    return build_parser().parse_args(_synth_argv(point, target, settings, workdir))


def _source(point, args):
    """The Verilog ``python -m synth`` builds for ``args`` (its own ``_source`` where it has
    one, so that options it derives from the target are the same), else the generator's."""
    import synth.cli

    from .grid import build_kwargs

    if hasattr(synth.cli, "_source"):
        return synth.cli._source(args)
    from synth.source import from_generator

    return from_generator(**build_kwargs(point))


def run_point(point, *, targets, out, settings=None, done=()) -> dict:
    """Run one point; never raises.

    Parameters
    ----------
    point : dict
        ``{option dest: value}`` (:func:`synth.explore.grid.points`).
    targets : sequence of str
        ``xc6v`` and/or ``ecp5``.
    out : str
        Output directory of the sweep (work files in ``out/work/<point>/``).
    settings : Settings
    done : collection of (target, key)
        Results already in ``results.csv``; a target whose key is among them is skipped.

    Returns
    -------
    dict
        ``label``, ``status`` (``ran``, ``skipped`` or ``failed``), ``rows`` (new rows),
        ``worker``, ``wall_s``.
    """
    from synth.cli import verilog_sha as sha_of

    from .check import resolve_backend, run_check
    from .grid import label, slug

    t0 = time.monotonic()
    settings = Settings(**(settings or {}))
    worker = f"{socket.gethostname()}:{os.getpid()}"
    info = {"label": label(point), "worker": worker}

    def finish(status, rows):
        wall = round(time.monotonic() - t0, 1)
        for r in rows:
            r.setdefault("wall_s", wall)
            r.setdefault("worker", worker)
        return {**info, "status": status, "rows": rows, "wall_s": wall}

    work = os.path.join(os.path.abspath(out), "work", slug(point))
    sources, args = {}, {}
    try:
        for t in targets:       # one elaboration per target: the Verilog may depend on it
            args[t] = _synth_args(point, t, settings, os.path.join(work, t))
            sources[t] = _source(point, args[t])
    except SystemExit as exc:   # argparse of python -m synth refused a value
        return finish("failed", error_rows(point, targets, f"generate: bad option ({exc})"))
    except Exception as exc:    # a bad combination of options: recorded, the sweep goes on
        return finish("failed", error_rows(point, targets, _one_line("generate", exc)))
    shas = {t: sha_of(sources[t].verilog) for t in targets}
    try:
        backend = resolve_backend(settings["check"])
        keys = {t: point_key(shas[t], t, tool_versions(t), settings.flow(t, point), backend)
                for t in targets}
    except Exception as exc:
        return finish("failed", error_rows(point, targets, _one_line("tools", exc)))
    done = {tuple(d) for d in done}
    todo = [t for t in targets if (t, keys[t]) not in done]
    if not todo:
        return finish("skipped", [])
    verified = {}                # verilog sha -> (cells, error): check and MSE once per Verilog
    rows, failed = [], False
    for t in todo:
        src, sha = sources[t], shas[t]
        common = {"top": src.top, "verilog_sha": sha, "latency": src.meta.get("latency"),
                  "design": src.config.get("design"), "arch": src.config.get("arch"),
                  "N": src.config.get("N"), "T": src.config.get("T")}
        if sha not in verified:
            cells, error = {}, None
            try:
                cells.update(_mse(src, point))
            except Exception as exc:
                error = _one_line("mse", exc)
            if error is None:
                try:
                    cells.update(run_check(src, point, backend=backend,
                                           samples=settings["check_samples"],
                                           seed=settings["seed"],
                                           workdir=os.path.join(work, f"check_{sha}"),
                                           sim=settings["check_sim"]))
                except Exception as exc:   # a mismatch: the configuration is not synthesised
                    cells["check"] = backend
                    error = _one_line("check", exc)
            verified[sha] = (cells, error)
        cells, error = verified[sha]
        base = {**_base_row(point, t), **common, **cells, "key": keys[t],
                "tool_versions": "; ".join(f"{k} {v}" for k, v in
                                           sorted(tool_versions(t).items()))}
        if error is not None:
            rows.append({**base, "error": error})
            failed = True
            continue
        try:
            row = {**base, **_synthesise(args[t], os.path.join(work, t), sha)}
            row.update(unified(row))
            row["error"] = None
        except Exception as exc:
            row = {**base, "error": _one_line(f"synth {t}", exc)}
            failed = True
        rows.append(row)
    return finish("failed" if failed else "ran", rows)
