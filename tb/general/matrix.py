"""Which general designs the cocotb bench runs, and how many samples on each simulator.

=============================  ==========================================================
selection                      configurations
=============================  ==========================================================
default (CI)                   every spec of :data:`CI_SPECS` on Icarus, one-shot and
                               pipelined alternating from spec to spec, and
                               :data:`VERILATOR_CI` (each architecture once) on Verilator,
                               and :data:`BINARY32_CI` (``--divider binary32``) on Icarus,
                               :data:`SAMPLES` samples: 9 designs
``TB_GENERAL_FULL=1``          every v2 file in ``specs/`` and the fixtures x {oneshot, pipeline} x
                               {icarus, verilator}, with :data:`FULL_SAMPLES`
``TB_GENERAL_SPECS``           comma-separated spec files instead of the examples
``TB_ARCH``, ``TB_SIM``        restrict the architecture and simulator axes (any of these
                               three: the full cross of what is selected)
=============================  ==========================================================

Each design runs at its spec's own N and T (the module ``python -m hdl_gen generate --spec``
writes).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from hdl_gen.variants import ARCHS
from tb.matrix import SIMS, env_list

__all__ = ["REPO_ROOT", "SPEC_DIR", "FIXTURES", "CI_SPECS", "VERILATOR_CI", "BINARY32_CI",
           "SAMPLES", "FULL_SAMPLES", "Config", "v2_specs", "full", "selected", "samples"]

REPO_ROOT = Path(__file__).resolve().parents[2]
SPEC_DIR = REPO_ROOT / "specs"
#: Bench fixtures beside the examples: smooth MFs (tables) of every kind family.
FIXTURES = ("tb/general/data/smooth_2in.toml",)
#: What CI runs: the v2 examples of docs/general.md (each feature of a general system once at least)
#: and the smooth-MF fixture; paths from the repository root.
CI_SPECS = ("specs/approx_1in.toml", "specs/sparse_3in.toml", "specs/two_outputs.toml",
            "specs/prod_tnorm.toml") + FIXTURES
#: The Verilator share of CI (each architecture once; Icarus runs every spec of CI_SPECS).
VERILATOR_CI = (("specs/sparse_3in.toml", "oneshot"), ("specs/two_outputs.toml", "pipeline"))
#: The binary32-divider share of CI (Icarus; the other configurations use the default fixed).
BINARY32_CI = (("specs/prod_tnorm.toml", "pipeline"), ("specs/two_outputs.toml", "oneshot"))
#: (random one-per-clock samples, samples of each shorter stream) per simulator, CI.
SAMPLES = {"icarus": (400, 250), "verilator": (3000, 1000)}
#: The same for ``TB_GENERAL_FULL=1``.
FULL_SAMPLES = {"icarus": (3000, 1500), "verilator": (50000, 5000)}


@dataclasses.dataclass(frozen=True)
class Config:
    """One general design: spec file, architecture, simulator, divider."""

    spec: Path
    arch: str
    sim: str
    divider: str | None = None

    @property
    def id(self) -> str:
        return f"{self.sim}-{self.arch}-{self.spec.stem}" + \
            ("-binary32" if self.divider == "binary32" else "")


def v2_specs() -> list:
    """Every spec file in ``specs/`` with ``version = 2``, sorted, then the fixtures."""
    from golden.general.spec_toml import is_v2

    return (sorted(p for p in SPEC_DIR.glob("*.toml") if is_v2(p))
            + [REPO_ROOT / f for f in FIXTURES])


def full() -> bool:
    return os.environ.get("TB_GENERAL_FULL", "0").strip().lower() in ("1", "yes", "true")


def selected() -> list:
    """The configurations selected by the environment (see the module docstring)."""
    given = env_list("TB_GENERAL_SPECS", ())
    if given:
        specs = [Path(s).resolve() for s in given]
    elif full():
        specs = v2_specs()
    else:
        specs = [REPO_ROOT / s for s in CI_SPECS if (REPO_ROOT / s).exists()]
    archs = env_list("TB_ARCH", ARCHS)
    sims = env_list("TB_SIM", SIMS)
    for a in archs:
        if a not in ARCHS:
            raise ValueError(f"TB_ARCH must name {', '.join(ARCHS)}, not {a!r}")
    for s in sims:
        if s not in SIMS:
            raise ValueError(f"TB_SIM must name {', '.join(SIMS)}, not {s!r}")
    cross = full() or given or any(os.environ.get(v, "").strip() for v in ("TB_ARCH", "TB_SIM"))
    if cross:
        return [Config(p, a, s) for s in sims for a in archs for p in specs]
    out = [Config(p, archs[j % len(archs)], "icarus") for j, p in enumerate(specs)]
    out += [Config(REPO_ROOT / p, a, "icarus", "binary32") for p, a in BINARY32_CI]
    return out + [Config(REPO_ROOT / p, a, "verilator") for p, a in VERILATOR_CI
                  if (REPO_ROOT / p).exists()]


def samples(sim: str) -> tuple:
    """(random, short) samples on ``sim``: ``TB_RANDOM`` / ``TB_SHORT`` when set."""
    rand, short = (FULL_SAMPLES if full() else SAMPLES)[sim]
    rand = int(os.environ.get("TB_RANDOM", "") or rand)
    short = int(os.environ.get("TB_SHORT", "") or short)
    return rand, short
