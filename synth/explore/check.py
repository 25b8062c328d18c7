"""The short bit-exact check of one point: the generated Verilog against the golden model.

Two backends, one interface (:func:`run_check` returns the counts or raises
:class:`CheckFailed`):

``cocotb``
    the cocotb benches of ``tb/`` through :mod:`tb.launch` (build once in the point's work
    directory, run a subset of the streams with short sample counts). Every output of every
    cycle is compared with ``==``; the mismatches and the samples compared come from the
    benches' summaries.
``bulk``
    the Verilator bulk harness ``python -m tb.bulk`` (every generator option, ``--verilog FILE
    --top NAME`` to check the very text that is synthesised, ``--samples K --seed S --jobs 0
    --json``:
    one line ``{"samples", "cycles", "mismatches", "first_mismatch", ...}``), run with the
    ``tb`` package this process imports (:func:`tb_root`: a checkout or the installed package)
    and built in the point's work directory (``TB_SIM_BUILD``).

``auto`` takes ``bulk`` when ``tb.bulk`` can be run, else ``cocotb``; ``none`` skips the check
(the row says so in its ``check`` column).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["BACKENDS", "SIMULATORS", "COCOTB_STREAMS", "DEFAULT_SAMPLES", "CheckFailed", "bulk_available",
           "tb_root", "resolve_backend", "run_check"]

#: Accepted values of ``--check``.
BACKENDS = ("auto", "bulk", "cocotb", "none")
#: Simulators of the cocotb backend (Icarus: no C++ build, the short streams run in seconds).
SIMULATORS = ("icarus", "verilator")

#: cocotb module and the streams the short check runs, per design (None: every test). The
#: TS-FIMM's 10,000-point MSE grid stream is left out: the MSE column comes from the golden
#: model, and every other stream kind (latency, breakpoints, corners, one-per-clock, gaps,
#: resets) is kept.
COCOTB_STREAMS = {
    "tsfimm": ("tb.cocotb_tsfimm", "single_sample_latency,breakpoints,saturation_corners,"
                                   "random_one_per_clock,random_valid_gaps,reset_mid_stream"),
    "fuzzypi": ("tb.fuzzypi.cocotb_fuzzypi", None),
}


class CheckFailed(RuntimeError):
    """The Verilog differs from the golden model, or the check could not run."""


_NO_TB = ("the bit-exact check needs the package's tb/ (install tsfuzzy-hdl with pip, or run "
          "from a checkout) or --check none")


def bulk_available() -> bool:
    """True when ``python -m tb.bulk`` can run here (``tb/bulk/__main__.py`` importable)."""
    try:
        return importlib.util.find_spec("tb.bulk.__main__") is not None
    except (ImportError, ValueError):
        return False


def tb_root() -> Path:
    """The folder holding the ``tb`` package this process imports (a checkout, or the
    installation's ``site-packages``): found through the package, never the working directory.

    Raises
    ------
    CheckFailed
        ``tb`` cannot be imported here.
    """
    try:
        spec = importlib.util.find_spec("tb")
    except (ImportError, ValueError) as exc:
        raise CheckFailed(_NO_TB + f": {exc}") from None
    if spec is None or not spec.submodule_search_locations:
        raise CheckFailed(_NO_TB + ": No module named 'tb'")
    return Path(list(spec.submodule_search_locations)[0]).resolve().parent


def _tb_path_env() -> dict:
    """``PYTHONPATH`` for a child Python that must import the same ``tb`` (and generator and
    golden model) as this process: :func:`tb_root` first unless it is a site folder, which the
    child searches anyway (and must not move ahead of the standard library)."""
    import site

    root = tb_root()
    sites = {Path(p).resolve() for p in [*site.getsitepackages(), site.getusersitepackages()]}
    if root in sites:
        return {}
    rest = os.environ.get("PYTHONPATH", "")
    return {"PYTHONPATH": os.pathsep.join(p for p in (str(root), rest) if p)}


def resolve_backend(backend: str) -> str:
    """The backend ``auto`` stands for here; other names unchanged."""
    if backend not in BACKENDS:
        raise ValueError(f"check must be one of {', '.join(BACKENDS)}, not {backend!r}")
    if backend == "auto":
        return "bulk" if bulk_available() else "cocotb"
    return backend


def _cocotb(source, point, *, samples, seed, workdir, sim):
    design = source.config.get("design")
    if design not in COCOTB_STREAMS:
        raise CheckFailed(f"no cocotb bench for design {design!r}")
    try:
        from tb.launch import Design, SimulationFailed, build, put_verilator_on_path, run
    except ImportError as exc:
        raise CheckFailed(f"{_NO_TB}: {exc}") from None
    if sim == "verilator":
        put_verilator_on_path()
    module, streams = COCOTB_STREAMS[design]
    spec = point.get("spec")
    env = {"TB_DESIGN": design, "TB_ARCH": source.config.get("arch") or "",
           "TB_N": source.config["N"], "TB_T": source.config["T"],
           "TB_SPEC": os.path.abspath(spec) if spec else "", "TB_SEED": seed,
           "TB_RANDOM": samples, "TB_SHORT": max(samples // 2, 200)}
    handle = build(Design(name=source.top, verilog=source.verilog, meta=source.meta), sim=sim,
                   build_dir=Path(workdir) / f"sim_{sim}")
    try:
        result = run(handle, test_module=module, env=env, testcase=streams, quiet=True)
    except SimulationFailed as exc:
        raise CheckFailed(str(exc).splitlines()[0] if str(exc) else "simulation failed") \
            from None
    checked = result.total("checked_valid")
    mismatches = result.total("mismatches")
    if checked <= 0:
        raise CheckFailed(f"{source.top}: the cocotb streams compared no sample")
    if mismatches:
        raise CheckFailed(f"{source.top}: {mismatches} mismatches in {checked} samples")
    return {"check": f"cocotb-{sim}", "check_samples": checked, "check_mismatches": 0}


def _bulk(source, point, *, samples, seed, workdir):
    from .grid import argv as point_argv

    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    vfile = workdir / f"{source.top}.v"
    vfile.write_text(source.verilog)
    gen = point_argv(point)
    if source.config.get("target") and "--target" not in gen:   # the device of an fmax point
        gen += ["--target", str(source.config["target"])]
    # --jobs 0: the golden model in this process (the worker already is one of the parallel
    # jobs); -P: the working directory (anywhere on a cluster worker) is not searched for tb/
    cmd = [sys.executable, "-P", "-m", "tb.bulk", *gen, "--verilog", str(vfile),
           "--top", source.top, "--latency", str(source.meta["latency"]),
           "--samples", str(samples), "--seed", str(seed), "--jobs", "0",
           "--json"]
    # the library is built in the point's work directory, not in the installation
    env = {**os.environ, **_tb_path_env(), "TB_SIM_BUILD": str(workdir / "sim_build")}
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    try:
        out = json.loads(lines[-1])
    except (IndexError, json.JSONDecodeError):
        tail = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        raise CheckFailed(f"tb.bulk gave no JSON result: {tail}") from None
    if out.get("mismatches"):
        raise CheckFailed(f"{source.top}: {out['mismatches']} mismatches in {out.get('samples')} "
                          f"samples, first: {out.get('first_mismatch')}")
    if proc.returncode != 0 or not out.get("samples"):
        raise CheckFailed(f"tb.bulk exited with {proc.returncode} after {out.get('samples')} "
                          "samples")
    return {"check": "bulk", "check_samples": int(out["samples"]), "check_mismatches": 0}


#: Random samples of the short check when none are given: the bulk harness streams 10^5 in
#: about a second once built; a cocotb stream takes seconds per few hundred.
DEFAULT_SAMPLES = {"bulk": 100_000, "cocotb": 300, "none": 0}


def run_check(source, point, *, backend="auto", samples=None, seed=1, workdir, sim="icarus"):
    """Check ``source`` (a :class:`synth.source.Source` of ``point``) bit for bit.

    Returns
    -------
    dict
        ``check`` (backend used), ``check_samples`` (valid outputs compared),
        ``check_mismatches`` (0), ``check_s`` (wall time).

    Raises
    ------
    CheckFailed
        A mismatch, no sample compared, or the check could not run.
    """
    if sim not in SIMULATORS:
        raise ValueError(f"sim must be one of {', '.join(SIMULATORS)}, not {sim!r}")
    t0 = time.monotonic()
    name = resolve_backend(backend)
    samples = DEFAULT_SAMPLES[name] if samples is None else samples
    if name == "none":
        out = {"check": "none", "check_samples": 0, "check_mismatches": None}
    elif name == "bulk":
        out = _bulk(source, point, samples=samples, seed=seed, workdir=workdir)
    else:
        out = _cocotb(source, point, samples=samples, seed=seed, workdir=workdir, sim=sim)
    out["check_s"] = round(time.monotonic() - t0, 1)
    return out
