"""pytest launcher of the AXI4-Stream benches (:mod:`tb.axis.cocotb_axis`).

Each configuration: generate ``--interface axis`` Verilog with ``hdl_gen.generate.build``, build
it once in ``tb/sim_build/axis_<design>_.../``, run the six cocotbext-axi tests in one simulator
process and check, from the counts each stream records, that something was compared, sent ==
accepted == received and there was no mismatch.

=========================  ===============================================================
selection                  configurations
=========================  ===============================================================
CI (not slow)              TS-FIMM-P N = 8, T = 4 on Icarus; Fuzzy-PI-P N = 8, T = 10 on
                           Verilator
``-m slow``                tsfimm, fuzzypi (both variants, N in {8, 16}), fuzzypi3
                           pipeline N = 8, and a TS-FIMM with every cut (latency 8), on
                           both simulators
=========================  ===============================================================

``TB_SEED``, ``TB_RANDOM``, ``TB_SHORT`` override the seed and sample counts.
"""

import dataclasses
import os

import pytest

from tb.launch import SIM_BUILD, build, config_name, generate, run

__all__ = ["COCOTB_TESTS", "AxisConfig", "CI_CONFIGS", "SLOW_CONFIGS", "test_axis"]

#: cocotb tests in tb.axis.cocotb_axis.
COCOTB_TESTS = 6
#: (long random stream, each shorter stream) samples per simulator.
SAMPLES = {"icarus": (1500, 400), "verilator": (8000, 1500)}


@dataclasses.dataclass(frozen=True)
class AxisConfig:
    design: str
    arch: str
    n: int
    t: int
    sim: str
    stages: tuple | None = None

    @property
    def id(self) -> str:
        cut = "" if self.stages is None else "-" + "_".join(self.stages)
        return f"{self.sim}-{self.design}-{self.arch}{cut}-n{self.n}-t{self.t}"


CI_CONFIGS = [AxisConfig("tsfimm", "pipeline", 8, 4, "icarus"),
              AxisConfig("fuzzypi", "pipeline", 8, 10, "verilator")]

_ALL_CUTS = ("in", "mfm", "om", "wm", "sum", "fp2f", "div", "out")
SLOW_CONFIGS = [c for c in (
    [AxisConfig(d, a, n, t, s) for s in ("icarus", "verilator") for d, t in
     (("tsfimm", 4), ("fuzzypi", 10)) for a in ("oneshot", "pipeline") for n in (8, 16)]
    + [AxisConfig("fuzzypi3", "pipeline", 8, 10, s) for s in ("icarus", "verilator")]
    + [AxisConfig("tsfimm", "pipeline", 8, 4, s, _ALL_CUTS) for s in ("icarus", "verilator")])
    if c not in CI_CONFIGS]


def _params():
    return ([pytest.param(c, id=c.id) for c in CI_CONFIGS]
            + [pytest.param(c, id=c.id, marks=pytest.mark.slow) for c in SLOW_CONFIGS])


@pytest.mark.parametrize("cfg", _params())
def test_axis(cfg):
    design = generate(cfg.design, arch=cfg.arch, n=cfg.n, t=cfg.t, stages=cfg.stages,
                      interface="axis")
    tag = "" if cfg.stages is None else "all_cuts"
    build_dir = SIM_BUILD / config_name(f"axis_{cfg.design}", sim=cfg.sim, arch=cfg.arch,
                                        n=cfg.n, t=cfg.t, tag=tag)
    handle = build(design, sim=cfg.sim, build_dir=build_dir)
    long_, short = SAMPLES[cfg.sim]
    env = {"TB_DESIGN": cfg.design, "TB_ARCH": cfg.arch, "TB_N": cfg.n, "TB_T": cfg.t,
           "TB_SPEC": "",
           "TB_SEED": os.environ.get("TB_SEED", "") or 31000 + 100 * cfg.n + cfg.t,
           "TB_RANDOM": os.environ.get("TB_RANDOM", "") or long_,
           "TB_SHORT": os.environ.get("TB_SHORT", "") or short}
    result = run(handle, test_module="tb.axis.cocotb_axis", env=env)
    assert len(result.tests) == COCOTB_TESTS
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == COCOTB_TESTS
    for s in streams.values():
        assert s["mismatches"] == 0 and s["checked_valid"] > 0, s
        assert s["sent"] == s["accepted"], s
    for name, s in streams.items():
        if name != "reset_mid_stream":
            assert s["accepted"] == s["received"] and s["frames_match"], s
        else:
            assert s["received"] + s["lost_at_reset"] == s["accepted"], s
    print(f"{cfg.id}: " + ", ".join(
        f"{k} {s['sent']} sent / {s['received']} received" for k, s in streams.items())
        + f"; build {handle['build_seconds']:.1f} s, run {result.seconds:.1f} s")
