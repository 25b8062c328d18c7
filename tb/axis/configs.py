"""Configurations of the AXI4-Stream benches and one run of them (for pytest and the report).

=========================  ===============================================================
selection                  configurations
=========================  ===============================================================
:data:`CI_CONFIGS`         TS-FIMM-P N = 8, T = 4, Fuzzy-PI-P N = 8, T = 10 and the
                           three-joint channel core (TID) on Icarus; the two-output general
                           system ``specs/two_outputs.toml`` pipelined with ``--divider
                           binary32`` on Verilator
:data:`SLOW_CONFIGS`       tsfimm (T = 4) and fuzzypi (T = 10), both variants, N in {8, 16};
                           fuzzypi3 (the three joints on one core, TID the channel) pipeline
                           N = 8; a TS-FIMM with every cut (latency 8); on both simulators;
                           the 3-input ``specs/sparse_3in.toml`` one-shot on Verilator
=========================  ===============================================================
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from tb.launch import SIM_BUILD, build, config_name, generate, run

#: The repository (spec files of the configurations are relative to it).
REPO_ROOT = Path(__file__).resolve().parents[2]

__all__ = ["COCOTB_TESTS", "SAMPLES", "REPO_ROOT", "AxisConfig", "GENERAL_CONFIGS", "CI_CONFIGS",
           "SLOW_CONFIGS", "build_dir_of", "run_config", "check_streams"]

#: cocotb tests in tb.axis.cocotb_axis.
COCOTB_TESTS = 6
#: (long random stream, each shorter stream) samples per simulator.
SAMPLES = {"icarus": (1500, 400), "verilator": (8000, 1500)}

_ALL_CUTS = ("in", "mfm", "om", "wm", "sum", "fp2f", "div", "out")


@dataclasses.dataclass(frozen=True)
class AxisConfig:
    """One design configuration on one simulator; ``spec`` a spec file (a v2 one: a general
    system at its own N and T, ``n``, ``t`` None), ``divider`` the generator's option."""

    design: str
    arch: str
    n: int | None
    t: int | None
    sim: str
    stages: tuple | None = None
    spec: str | None = None
    divider: str | None = None

    @property
    def id(self) -> str:
        cut = "" if self.stages is None else "-allcuts"
        res = "" if self.n is None else f"-n{self.n}-t{self.t}"
        spec = "" if self.spec is None else f"-{os.path.splitext(os.path.basename(self.spec))[0]}"
        div = "" if self.divider is None else f"-{self.divider}"
        return f"{self.sim}-{self.design}-{self.arch}{cut}{res}{spec}{div}"


#: General systems (spec v2): k = 3 inputs, and two outputs with the binary32 divider.
GENERAL_CONFIGS = [AxisConfig("tsfimm", "oneshot", None, None, "verilator",
                              spec="specs/sparse_3in.toml"),
                   AxisConfig("tsfimm", "pipeline", None, None, "verilator",
                              spec="specs/two_outputs.toml", divider="binary32")]

CI_CONFIGS = [AxisConfig("tsfimm", "pipeline", 8, 4, "icarus"),
              AxisConfig("fuzzypi3", "pipeline", 8, 10, "icarus"),
              AxisConfig("fuzzypi", "pipeline", 8, 10, "icarus")] + GENERAL_CONFIGS[1:]

SLOW_CONFIGS = [c for c in (
    [AxisConfig(d, a, n, t, s) for s in ("icarus", "verilator") for d, t in
     (("tsfimm", 4), ("fuzzypi", 10)) for a in ("oneshot", "pipeline") for n in (8, 16)]
    + [AxisConfig("fuzzypi3", "pipeline", 8, 10, s) for s in ("icarus", "verilator")]
    + [AxisConfig("tsfimm", "pipeline", 8, 4, s, _ALL_CUTS) for s in ("icarus", "verilator")]
    + GENERAL_CONFIGS[:1])
    if c not in CI_CONFIGS]


def build_dir_of(cfg: AxisConfig):
    """The build directory of a configuration (``tb/sim_build/axis_<design>_...``)."""
    tag = "" if cfg.stages is None else "allcuts"
    if cfg.spec is not None:
        tag = "_".join(x for x in (tag, os.path.splitext(os.path.basename(cfg.spec))[0],
                                   cfg.divider or "") if x)
    return SIM_BUILD / config_name(f"axis_{cfg.design}", sim=cfg.sim, arch=cfg.arch,
                                   n=cfg.n, t=cfg.t, tag=tag)


def run_config(cfg: AxisConfig):
    """Generate, build and run the six benches; return ``(design, handle, result, streams)``."""
    import warnings

    from golden.spec import SpecWarning

    spec = None if cfg.spec is None else str(REPO_ROOT / cfg.spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        design = generate(cfg.design, arch=cfg.arch, n=cfg.n, t=cfg.t, stages=cfg.stages,
                          interface="axis", spec=spec, divider=cfg.divider)
    build_dir = build_dir_of(cfg)
    handle = build(design, sim=cfg.sim, build_dir=build_dir)
    long_, short = SAMPLES[cfg.sim]
    n, t = (design.meta["parameters"][k] for k in ("n", "t"))
    env = {"TB_DESIGN": cfg.design, "TB_ARCH": cfg.arch, "TB_N": n, "TB_T": t,
           "TB_SPEC": spec or "",
           "TB_SEED": os.environ.get("TB_SEED", "") or 31000 + 100 * n + t,
           "TB_RANDOM": os.environ.get("TB_RANDOM", "") or long_,
           "TB_SHORT": os.environ.get("TB_SHORT", "") or short}
    result = run(handle, test_module="tb.axis.cocotb_axis", env=env)
    streams = {s["stream"]: s for s in result.summaries}
    return design, handle, result, streams


def check_streams(result, streams) -> None:
    """Every test ran and recorded its stream; 0 mismatches; sent == accepted == received
    (received + lost at the resets == accepted for the reset test); frames kept."""
    assert len(result.tests) == COCOTB_TESTS, result.tests
    assert len(streams) == COCOTB_TESTS, sorted(streams)
    for name, s in streams.items():
        assert s["mismatches"] == 0 and s["checked_valid"] > 0, s
        assert s["sent"] == s["accepted"], s
        # a channel top: the samples of absent channels (tags >= C) give no result
        absent = s.get("absent", 0)
        if name == "reset_mid_stream":
            assert s["received"] + s["lost_at_reset"] + absent == s["accepted"], s
        else:
            assert s["accepted"] == s["received"] + absent and s["frames_match"], s
            assert s["extra_beats"] == 0, s
