"""Which configurations the TS-FIMM benches run, and how many samples on each simulator.

=========================  ===============================================================
selection                  configurations
=========================  ===============================================================
default (CI)               N in {8, 16} x T in {4, 10} x {oneshot, pipeline} x {icarus,
                           verilator}
``TB_FULL=1``              N in {8, 10, 12, 14, 16} x T in {4, 6, 8, 10} x both x both
``TB_N``, ``TB_T``,        restrict (or extend) each axis to the comma-separated values
``TB_ARCH``, ``TB_SIM``    given, e.g. ``TB_N=12 TB_T=6 TB_ARCH=pipeline TB_SIM=verilator``
``TB_RULES``               the rule sets (``all``, ``active``) crossed with the other axes;
                           unset: ``all`` on the axes above plus the active-rule subset
                           :data:`ACTIVE_CI` (both variants on both simulators)
=========================  ===============================================================

Icarus runs about 1,000 samples/s on the larger designs, Verilator tens of thousands: Icarus
gets the fixed sets (breakpoints, grid, corners) and a few thousand random samples, Verilator
streams the long random run.
"""

from __future__ import annotations

import dataclasses
import os

__all__ = ["CI_N", "CI_T", "FULL_N", "FULL_T", "ARCHS", "SIMS", "RULES", "SAMPLES",
           "ACTIVE_CI", "Config", "selected", "env_list"]

CI_N = (8, 16)
CI_T = (4, 10)
FULL_N = (8, 10, 12, 14, 16)
FULL_T = (4, 6, 8, 10)
ARCHS = ("oneshot", "pipeline")
SIMS = ("icarus", "verilator")
RULES = ("all", "active")

#: (random one-per-clock samples, samples of each shorter stream) per simulator.
SAMPLES = {"icarus": (2500, 1000), "verilator": (20000, 3000)}


@dataclasses.dataclass(frozen=True)
class Config:
    """One TS-FIMM configuration."""

    n: int
    t: int
    arch: str
    sim: str
    rules: str = "all"

    @property
    def id(self) -> str:
        tag = "" if self.rules == "all" else f"-{self.rules}"
        return f"{self.sim}-{self.arch}-n{self.n}-t{self.t}{tag}"


#: The active-rule TS-FIMM in CI when ``TB_RULES`` is unset: both variants on both simulators.
ACTIVE_CI = (Config(8, 4, "oneshot", "icarus", "active"),
             Config(16, 10, "pipeline", "icarus", "active"),
             Config(16, 10, "oneshot", "verilator", "active"),
             Config(8, 4, "pipeline", "verilator", "active"))


def env_list(name: str, default, cast=str) -> tuple:
    """Comma-separated values of an environment variable, or ``default``."""
    raw = os.environ.get(name, "").strip()
    if not raw:
        return tuple(default)
    try:
        return tuple(cast(v.strip()) for v in raw.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{name} must be a comma-separated list, not {raw!r}") from None


def selected() -> list:
    """The configurations selected by the environment (see the module docstring)."""
    full = os.environ.get("TB_FULL", "0").strip() in ("1", "yes", "true")
    ns = env_list("TB_N", FULL_N if full else CI_N, int)
    ts = env_list("TB_T", FULL_T if full else CI_T, int)
    archs = env_list("TB_ARCH", ARCHS)
    sims = env_list("TB_SIM", SIMS)
    for a in archs:
        if a not in ARCHS:
            raise ValueError(f"TB_ARCH must name {', '.join(ARCHS)}, not {a!r}")
    for s in sims:
        if s not in SIMS:
            raise ValueError(f"TB_SIM must name {', '.join(SIMS)}, not {s!r}")
    rules = env_list("TB_RULES", ())
    for r in rules:
        if r not in RULES:
            raise ValueError(f"TB_RULES must name {', '.join(RULES)}, not {r!r}")
    if rules:
        return [Config(n, t, a, s, r) for r in rules for s in sims for a in archs for n in ns
                for t in ts]
    return ([Config(n, t, a, s) for s in sims for a in archs for n in ns for t in ts]
            + [c for c in ACTIVE_CI if c.sim in sims and c.arch in archs])
