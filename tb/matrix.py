"""Which configurations the TS-FIM bench (:mod:`tb.cocotb_tsfimm`) runs, how many samples on
each simulator, and how one configuration is generated, built and run (:func:`run`).

A configuration is the paper's controller at some N and T (``spec`` None) or a system read
from a file (``spec``: a v1 or v2 TOML spec, a ``.fis`` or a ``.fll`` file, at its own N and
T), with an architecture, a simulator and generator options (divider, ``--rules active``, cuts
placed by ``--fmax``/``--target``).

===============================  ==========================================================
selection                        configurations
===============================  ==========================================================
default, CI (:func:`ci`)         the paper's controller at (N, T) in :data:`CI_PAIRS` x
                                 {oneshot, pipeline}, N = 8 on Icarus and N = 16 on
                                 Verilator (Icarus: :data:`GRID_STEP`),
                                 :data:`ACTIVE_CI`, :data:`DEEP_CI` (``TB_DEEP=0`` leaves it
                                 out); the systems of :data:`SYSTEM_CI` (v2 examples, several
                                 inputs and outputs, both t-norms, smooth MFs, an imported
                                 ``.fis`` and ``.fll``, both dividers)
default, ``slow`` (:func:`slow`) the paper's controller at N in {8, 10, 12, 14, 16} x T in
                                 {4, 6, 8, 10} x both x both; every file of
                                 :func:`system_files` x both x both with
                                 :data:`FULL_SYSTEM_SAMPLES` (``TB_DEEP_FULL=1``: also both
                                 dividers on both simulators at 50, 100 and 150 MHz for both
                                 targets)
``TB_N``, ``TB_T``, ``TB_RULES``  the paper's controller only, on the cross of the values
                                 given (comma-separated; unset axes keep the CI values),
                                 ``TB_RULES`` the rule sets (``all``, ``active``)
``TB_SPECS=a.toml,b.fis``        those files only, at their own N and T (or ``TB_N``/``TB_T``)
``TB_ARCH``, ``TB_SIM``          restrict the architecture and simulator axes of any of the
                                 above (alone: of the CI list)
===============================  ==========================================================

A selection given by the environment is all unmarked (no ``slow``). Icarus runs about 1,000
samples/s on the larger designs, Verilator tens of thousands: both get the fixed sets
(breakpoints, grid, corners, edge cases) and Verilator the longer random streams.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from pathlib import Path

from hdl_gen.variants import ARCHS

__all__ = ["REPO_ROOT", "CI_N", "CI_T", "CI_PAIRS", "FULL_N", "FULL_T", "ARCHS", "SIMS", "RULES", "SAMPLES",
           "GRID_STEP",
           "SYSTEM_SAMPLES", "FULL_SYSTEM_SAMPLES", "FIXTURES", "IMPORTED_DIR", "SYSTEM_CI",
           "Config", "env_list", "system_files", "selected", "ci", "slow", "DEEP_CI", "DEEP_SLOW",
           "deep_selected", "ACTIVE_CI", "samples", "run"]

REPO_ROOT = Path(__file__).resolve().parents[1]
CI_N = (8, 16)
CI_T = (4, 10)
#: The (N, T) of the paper's controller that CI runs without an environment selection (the
#: paper's two TS-FIMM tables); the rest of CI_N x CI_T and the full sweep are ``slow``.
CI_PAIRS = ((8, 4), (16, 10))
FULL_N = (8, 10, 12, 14, 16)
FULL_T = (4, 6, 8, 10)
SIMS = ("icarus", "verilator")
RULES = ("all", "active")

#: (random one-per-clock samples, samples of each shorter stream) per simulator: the paper's
#: controller.
SAMPLES = {"icarus": (1000, 500), "verilator": (20000, 3000)}
#: The MSE grid's stride per simulator in CI (``TB_GRID_STEP``): Icarus every third point of
#: each axis (1,156 of the paper's 10,000), Verilator the whole grid; outside CI (``full``)
#: the whole grid on both.
GRID_STEP = {"icarus": 3, "verilator": 1}
#: The same for a system read from a file, in CI.
SYSTEM_SAMPLES = {"icarus": (400, 250), "verilator": (3000, 1000)}
#: The same for a system read from a file outside CI (``slow``, ``python -m tb.simulate``,
#: ``reports/general.md``).
FULL_SYSTEM_SAMPLES = {"icarus": (3000, 1500), "verilator": (50000, 5000)}

#: Bench fixtures beside the examples: smooth MFs (tables) of every kind family.
FIXTURES = ("tb/data/smooth_2in.toml",)
#: The imported examples: MATLAB ``.fis`` and fuzzylite ``.fll`` files.
IMPORTED_DIR = "tests/data"


@dataclasses.dataclass(frozen=True)
class Config:
    """One TS-FIM configuration.

    Attributes
    ----------
    n, t : int or None
        Resolutions; None for a file's own.
    arch, sim : str
    divider : str or None
        ``binary32`` (the paper's default), ``fixed``, or None for a file's default.
    fmax, target : optional
        Cuts placed for ``fmax`` MHz on ``target``.
    rules : str
        ``all`` or ``active``.
    spec : str or None
        None for the paper's controller, else a file (from the repository root or absolute).
    """

    n: int | None
    t: int | None
    arch: str
    sim: str
    divider: str | None = "binary32"
    fmax: float | None = None
    target: str | None = None
    rules: str = "all"
    spec: str | None = None

    @property
    def spec_path(self) -> Path | None:
        """The absolute path of :attr:`spec` (None for the paper's controller)."""
        if self.spec is None:
            return None
        p = Path(self.spec)
        return p if p.is_absolute() else REPO_ROOT / p

    @property
    def options(self) -> dict:
        """Generator keywords other than arch, n, t and spec (empty for the paper's)."""
        kw = {}
        if self.divider is not None and (self.spec is not None or self.divider != "binary32"):
            kw["divider"] = self.divider
        if self.fmax is not None:
            kw.update(fmax=self.fmax, target=self.target)
        if self.rules != "all":
            kw["rules"] = self.rules
        return kw

    @property
    def tag(self) -> str:
        """Build-directory tag of the options (empty for the paper's)."""
        parts = []
        if self.fmax is not None:
            parts.append(f"f{self.fmax:g}{self.target}")
        if self.divider is not None and (self.spec is not None or self.divider != "binary32"):
            parts.append(self.divider)
        if self.rules != "all":
            parts.append(self.rules)
        return "_".join(parts)

    @property
    def system(self) -> str:
        """What the system is called in ids: the file's stem (a ``.fis``/``.fll`` with its
        suffix), ``""`` for the paper's controller."""
        if self.spec is None:
            return ""
        p = Path(self.spec)
        return p.stem if p.suffix == ".toml" else p.name

    @property
    def id(self) -> str:
        parts = [self.sim, self.arch]
        if self.spec is not None:
            parts.append(self.system)
        if self.n is not None:
            parts.append(f"n{self.n}")
        if self.t is not None:
            parts.append(f"t{self.t}")
        if self.tag:
            parts.append(self.tag)
        return "-".join(parts)


def env_list(name: str, default, cast=str) -> tuple:
    """Comma-separated values of an environment variable, or ``default``."""
    raw = os.environ.get(name, "").strip()
    if not raw:
        return tuple(default)
    try:
        return tuple(cast(v.strip()) for v in raw.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{name} must be a comma-separated list, not {raw!r}") from None


def _file(spec, arch, sim, divider=None) -> Config:
    return Config(None, None, arch, sim, divider, spec=spec)


#: The active-rule TS-FIMM in CI: both variants on both simulators, the last one with the
#: fixed divider and its cuts placed for 100 MHz on ECP5.
ACTIVE_CI = (Config(8, 4, "oneshot", "icarus", rules="active"),
             Config(16, 10, "pipeline", "verilator", rules="active"),
             Config(16, 10, "oneshot", "verilator", rules="active"),
             Config(8, 4, "pipeline", "verilator", "fixed", 100.0, "ecp5", rules="active"))

#: The deep-pipeline CI subset: N = 8, cuts placed for 100 MHz on ECP5, the fixed divider on
#: Icarus (``TB_DEEP=0`` skips it; ``TB_DEEP_FULL=1`` runs both dividers on both simulators
#: at 50, 100 and 150 MHz for both targets). The binary32 divider placed so is :data:`DEEP_SLOW`
#: (``slow``; in CI the placed Fuzzy-PI of tb/test_fuzzypi.py has it).
DEEP_CI = (Config(8, 4, "pipeline", "icarus", "fixed", 100.0, "ecp5"),)
DEEP_SLOW = (Config(8, 4, "pipeline", "verilator", "binary32", 100.0, "ecp5"),)

#: The systems read from files in CI: every v2 example of docs/general.md that shows a feature
#: (one input, three inputs and a sparse rule list, two outputs, the product t-norm), the
#: smooth-MF fixture, an imported ``.fis`` (two inputs) and ``.fll`` (three inputs, smooth MFs,
#: wtsum); Icarus for most (one-shot and pipelined alternating), each architecture once on
#: Verilator, the binary32 divider twice.
SYSTEM_CI = (_file("specs/approx_1in.toml", "oneshot", "icarus"),
             _file("specs/sparse_3in.toml", "pipeline", "icarus"),
             _file("specs/two_outputs.toml", "oneshot", "icarus"),
             _file("specs/prod_tnorm.toml", "pipeline", "icarus"),
             _file("tb/data/smooth_2in.toml", "oneshot", "icarus"),
             _file("specs/prod_tnorm.toml", "pipeline", "icarus", "binary32"),
             _file("specs/two_outputs.toml", "oneshot", "icarus", "binary32"),
             _file("tests/data/ctl_2in1out.fis", "pipeline", "icarus"),
             _file("specs/sparse_3in.toml", "oneshot", "verilator"),
             _file("specs/two_outputs.toml", "pipeline", "verilator"),
             _file("tests/data/imp_smooth3.fll", "oneshot", "verilator"))


def system_files() -> list:
    """Every system file the bench knows, repository-relative: the TOML specs of ``specs/``
    (v1 and v2), the fixtures, the ``.fis`` and ``.fll`` files of :data:`IMPORTED_DIR`."""
    specs = sorted(f"specs/{p.name}" for p in (REPO_ROOT / "specs").glob("*.toml"))
    imported = sorted(f"{IMPORTED_DIR}/{p.name}" for ext in ("fis", "fll")
                      for p in (REPO_ROOT / IMPORTED_DIR).glob(f"*.{ext}"))
    return specs + list(FIXTURES) + imported


def _check_axes(archs, sims, rules=()):
    for a in archs:
        if a not in ARCHS:
            raise ValueError(f"TB_ARCH must name {', '.join(ARCHS)}, not {a!r}")
    for s in sims:
        if s not in SIMS:
            raise ValueError(f"TB_SIM must name {', '.join(SIMS)}, not {s!r}")
    for r in rules:
        if r not in RULES:
            raise ValueError(f"TB_RULES must name {', '.join(RULES)}, not {r!r}")


def _given(*names) -> bool:
    return any(os.environ.get(v, "").strip() for v in names)


def _paper(ns, ts, archs, sims, rules=("all",)) -> list:
    return [Config(n, t, a, s, rules=r) for r in rules for s in sims for a in archs
            for n in ns for t in ts]


def selected() -> list:
    """The configurations an environment selection names, or the CI list when none is given
    (see the module docstring)."""
    archs = env_list("TB_ARCH", ARCHS)
    sims = env_list("TB_SIM", SIMS)
    rules = env_list("TB_RULES", ())
    _check_axes(archs, sims, rules)
    specs = env_list("TB_SPECS", ())
    if specs:
        ns, ts = env_list("TB_N", (None,), int), env_list("TB_T", (None,), int)
        return [Config(n, t, a, s, None, spec=str(Path(p).resolve())) for s in sims
                for a in archs for p in specs for n in ns for t in ts]
    if _given("TB_N", "TB_T", "TB_RULES"):
        ns, ts = env_list("TB_N", CI_N, int), env_list("TB_T", CI_T, int)
        return _paper(ns, ts, archs, sims, rules or ("all",))
    # (16, 10) on Verilator only: Icarus takes ~10x longer per sample; (8, 4) on Icarus only
    # (Verilator runs N = 8 in the deep and active configurations)
    out = [c for c in _paper(CI_N, CI_T, archs, sims) if (c.n, c.t) in CI_PAIRS
           and (c.sim == "icarus") == (c.n == 8)]
    out += list(ACTIVE_CI) + deep_selected()
    out += [c for c in SYSTEM_CI if (REPO_ROOT / c.spec).exists()]
    return [c for c in out if c.arch in archs and c.sim in sims]


def ci() -> list:
    """The configurations ``pytest -m "not slow"`` runs (:func:`selected`)."""
    return selected()


def slow() -> list:
    """The configurations marked ``slow``: empty when the environment names a selection, else
    the paper's full sweep and every system file on both architectures and simulators, less
    what :func:`ci` runs."""
    if _given("TB_N", "TB_T", "TB_RULES", "TB_SPECS", "TB_ARCH", "TB_SIM"):
        return []
    done = set(ci())
    out = _paper(FULL_N, FULL_T, ARCHS, SIMS)
    out += [_file(p, a, s) for p in system_files() for s in SIMS for a in ARCHS]
    if os.environ.get("TB_DEEP", "1").strip() not in ("0", "no", "false"):
        out += list(DEEP_SLOW)
    if os.environ.get("TB_DEEP_FULL", "0").strip() in ("1", "yes", "true"):
        out += deep_selected()
    return [c for c in dict.fromkeys(out) if c not in done]


def deep_selected(n=None, t=None) -> list:
    """The deep-pipeline configurations selected by the environment (see :data:`DEEP_CI`)."""
    if os.environ.get("TB_DEEP", "1").strip() in ("0", "no", "false"):
        return []
    if os.environ.get("TB_DEEP_FULL", "0").strip() in ("1", "yes", "true"):
        ns = env_list("TB_N", (8, 16), int)
        ts = env_list("TB_T", (10,), int)
        return [Config(nn, tt, "pipeline", sim, div, f, tg) for sim in SIMS for nn in ns
                for tt in ts for div in ("binary32", "fixed") for tg in ("ecp5", "xc6v")
                for f in (50.0, 100.0, 150.0)]
    return [dataclasses.replace(c, n=n or c.n, t=t or c.t) for c in DEEP_CI]


def samples(cfg: Config, *, full: bool = False) -> tuple:
    """(random, short) samples of ``cfg``: ``TB_RANDOM`` / ``TB_SHORT`` when set, else
    :data:`SAMPLES` for the paper's controller and :data:`SYSTEM_SAMPLES` (``full``:
    :data:`FULL_SYSTEM_SAMPLES`) for a system read from a file.

    Parameters
    ----------
    cfg : Config
    full : bool
        The counts of a run outside CI.
    """
    table = SAMPLES if cfg.spec is None else FULL_SYSTEM_SAMPLES if full else SYSTEM_SAMPLES
    rand, short = table[cfg.sim]
    return (int(os.environ.get("TB_RANDOM", "") or rand),
            int(os.environ.get("TB_SHORT", "") or short))


def _source(cfg: Config):
    """What the generator takes as ``spec``: None, a TOML path, or the imported system of a
    ``.fis``/``.fll`` file as ``--fis``/``--fll`` give it."""
    path = cfg.spec_path
    if path is None:
        return None
    from golden.general.importers import load_imported
    from tb.tsfim_golden import IMPORTED

    kind = IMPORTED.get(path.suffix.lower())
    if kind is None:
        return str(path)
    return load_imported(path, kind, n=cfg.n, t=cfg.t, snap=True)


def run(cfg: Config, *, full: bool = False, seed=None, random_samples=None, short=None):
    """Generate the module ``python -m hdl_gen generate`` writes for ``cfg``, build it for
    ``cfg.sim`` once in ``tb/sim_build/tsfimm_<arch>[_n<N>_t<T>]_<sim>[_<system>][_<tag>]/``
    and run every test of :mod:`tb.cocotb_tsfimm`; returns ``(design, handle, result)`` (the
    result not checked: the caller asserts).

    Parameters
    ----------
    cfg : Config
    full : bool
        The sample counts of a run outside CI (:func:`samples`).
    seed, random_samples, short : int, optional
        Override ``TB_SEED`` and the sample counts.
    """
    from golden.spec import SpecWarning
    from tb.launch import SIM_BUILD, build, config_name, generate, run as run_module
    from tb.launch import waves_requested

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        design = generate("tsfimm", arch=cfg.arch, n=cfg.n, t=cfg.t, spec=_source(cfg),
                          **cfg.options)
    params = design.meta["parameters"]
    if cfg.spec is None:
        spec_tag = params["spec"]
        tag = "_".join(x for x in ("" if spec_tag == "paper" else f"s{spec_tag}", cfg.tag) if x)
    else:
        tag = "_".join(x for x in (cfg.system.replace(".", "_"), cfg.tag) if x)
    build_dir = SIM_BUILD / config_name("tsfimm", sim=cfg.sim, arch=cfg.arch, n=cfg.n, t=cfg.t,
                                        tag=tag, waves=waves_requested())
    handle = build(design, sim=cfg.sim, build_dir=build_dir)
    rand, sh = samples(cfg, full=full)
    default_seed = 20260 + 100 * params["n"] + params["t"] if cfg.spec is None else 2026
    env = {"TB_DESIGN": "tsfimm", "TB_ARCH": cfg.arch, "TB_N": params["n"], "TB_T": params["t"],
           "TB_SPEC": str(cfg.spec_path) if cfg.spec is not None else "",
           "TB_SEED": seed if seed is not None else (os.environ.get("TB_SEED", "")
                                                     or default_seed),
           "TB_RANDOM": random_samples or rand, "TB_SHORT": short or sh,
           "TB_GRID_STEP": os.environ.get("TB_GRID_STEP", "")
           or (1 if full else GRID_STEP[cfg.sim])}
    result = run_module(handle, test_module="tb.cocotb_tsfimm", env=env, check=False,
                        quiet=True)
    return design, handle, result
