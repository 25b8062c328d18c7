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
                           unset: ``all`` on the axes above plus :data:`ACTIVE_CI`
=========================  ===============================================================

Icarus runs about 1,000 samples/s on the larger designs, Verilator tens of thousands: Icarus
gets the fixed sets (breakpoints, grid, corners) and a few thousand random samples, Verilator
streams the long random run.
"""

from __future__ import annotations

import dataclasses
import os

from hdl_gen.variants import ARCHS

__all__ = ["CI_N", "CI_T", "FULL_N", "FULL_T", "ARCHS", "SIMS", "RULES", "SAMPLES", "Config",
           "selected", "env_list", "DEEP_CI", "deep_selected", "ACTIVE_CI"]

CI_N = (8, 16)
CI_T = (4, 10)
FULL_N = (8, 10, 12, 14, 16)
FULL_T = (4, 6, 8, 10)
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
    divider: str = "binary32"
    fmax: float | None = None
    target: str | None = None
    rules: str = "all"

    @property
    def options(self) -> dict:
        """Generator keywords of the deep-pipeline options (empty for the paper's)."""
        kw = {}
        if self.divider != "binary32":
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
        if self.divider != "binary32":
            parts.append(self.divider)
        if self.rules != "all":
            parts.append(self.rules)
        return "_".join(parts)

    @property
    def id(self) -> str:
        base = f"{self.sim}-{self.arch}-n{self.n}-t{self.t}"
        return f"{base}-{self.tag}" if self.tag else base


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
        return [Config(n, t, a, s, rules=r) for r in rules for s in sims for a in archs
                for n in ns for t in ts]
    return ([Config(n, t, a, s) for s in sims for a in archs for n in ns for t in ts]
            + [c for c in ACTIVE_CI if c.sim in sims and c.arch in archs])


#: The active-rule TS-FIMM in CI when ``TB_RULES`` is unset: both variants on both simulators,
#: the last one with the fixed divider and its cuts placed for 100 MHz on ECP5.
ACTIVE_CI = (Config(8, 4, "oneshot", "icarus", rules="active"),
             Config(16, 10, "pipeline", "icarus", rules="active"),
             Config(16, 10, "oneshot", "verilator", rules="active"),
             Config(8, 4, "pipeline", "verilator", "fixed", 100.0, "ecp5", rules="active"))


#: The deep-pipeline CI subset: N = 8, cuts placed for 100 MHz on ECP5, each divider on one
#: simulator (``TB_DEEP=0`` skips it; ``TB_DEEP_FULL=1`` runs both dividers on both simulators
#: at 50, 100 and 150 MHz for both targets).
DEEP_CI = (Config(8, 4, "pipeline", "verilator", "binary32", 100.0, "ecp5"),
           Config(8, 4, "pipeline", "icarus", "fixed", 100.0, "ecp5"))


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
