"""pytest launcher of the Fuzzy-PI benches (:mod:`tb.fuzzypi`).

One pytest test per design and configuration: generate the Verilog with
``hdl_gen.generate.build``, build it once in ``tb/sim_build/<config>/``, run every cocotb test of
the configuration in one simulator process, and check that each stream compared samples with
zero mismatches.

=========================  ===============================================================
selection                  configurations
=========================  ===============================================================
default (CI)               ``fuzzypi``: T = 10 x {oneshot, pipeline}, N in {8, 16} on
                           Verilator, N = 8 on Icarus; ``fuzzypi3`` (the three joints on
                           one core, the channel bench): one-shot, N = 16 on Verilator,
                           N = 8 on Icarus
``TB_FULL=1``              N in {8, 10, 12, 14, 16} x T = 10 x both x both, both designs
``TB_N``, ``TB_T``,        restrict (or extend) each axis, as for the TS-FIMM benches (both
``TB_ARCH``, ``TB_SIM``    designs)
=========================  ===============================================================

``TB_SPEC`` names a TOML spec instead of the paper's controller (for ``fuzzypi3`` its
torque limits are replaced by those of each joint), ``TB_SEED`` the seed,
``TB_RANDOM``/``TB_SHORT`` the sample counts, ``WAVES=1`` records an FST waveform.

:func:`test_fuzzypi_general` runs the same benches on Fuzzy-PI controllers around general
systems (v2 specs, docs/fuzzypi.md "A general system") on Verilator: ``specs/pi_general.toml``
one-shot with the fixed divider and placed for 100 MHz on ECP5 with binary32, and
``specs/paper_v2.toml`` as ``fuzzypi3`` pipelined.
"""

import dataclasses
import os

import pytest

__all__ = ["COCOTB_TESTS", "STREAMS", "TEST_MODULES", "CI_N", "FULL_N", "CI_T", "FuzzyPIConfig",
           "selected", "test_fuzzypi", "GENERAL_CASES", "test_fuzzypi_general"]

from tb import matrix
from tb.launch import SIM_BUILD, build, config_name, generate, run

#: cocotb tests per design, and the streams they check (every stream is counted; the channel
#: bench's reset test checks one stream per segment between its resets).
COCOTB_TESTS = {"fuzzypi": 7, "fuzzypi3": 3}
STREAMS = {"fuzzypi": 7, "fuzzypi3": 5}
TEST_MODULES = {"fuzzypi": "tb.fuzzypi.cocotb_fuzzypi", "fuzzypi3": "tb.fuzzypi.cocotb_channels"}
#: Fuzzy-PI configurations: the paper's T = 10 (Tables 3 and 4). CI, per design and
#: simulator: fuzzypi at N = 8 on Icarus (about ten times slower per sample), both variants,
#: and the pipeline at N = 16 on Verilator; fuzzypi3 one-shot at N = 8 on Icarus
#: (TB_FULL=1 everything, TB_N the N given on both)
CI_N = {"fuzzypi": {"icarus": (8,), "verilator": (16,)},
        "fuzzypi3": {"icarus": (8,), "verilator": ()}}
FULL_N = (8, 10, 12, 14, 16)
CI_T = (10,)


@dataclasses.dataclass(frozen=True)
class FuzzyPIConfig:
    """One design (``fuzzypi`` or ``fuzzypi3``) in one :class:`tb.matrix.Config`."""

    design: str
    cfg: matrix.Config

    @property
    def id(self) -> str:
        return f"{self.design}-{self.cfg.id}"


def selected() -> list:
    """The configurations selected by the environment (see the module docstring)."""
    full = os.environ.get("TB_FULL", "0").strip() in ("1", "yes", "true")
    ns = {(d, s): matrix.env_list("TB_N", FULL_N if full else CI_N[d][s], int)
          for d in CI_N for s in matrix.SIMS}
    ts = matrix.env_list("TB_T", CI_T, int)
    archs = matrix.env_list("TB_ARCH", matrix.ARCHS)
    sims = matrix.env_list("TB_SIM", matrix.SIMS)
    for a in archs:
        if a not in matrix.ARCHS:
            raise ValueError(f"TB_ARCH must name {', '.join(matrix.ARCHS)}, not {a!r}")
    for s in sims:
        if s not in matrix.SIMS:
            raise ValueError(f"TB_SIM must name {', '.join(matrix.SIMS)}, not {s!r}")
    configs = [FuzzyPIConfig(d, matrix.Config(n, t, a, s)) for d in ("fuzzypi", "fuzzypi3")
               for s in sims for a in archs for n in ns[d, s] for t in ts
               # CI: the three joints one-shot only (the pipelined joint is fuzzypi's), and
               # Verilator the pipeline only (Icarus runs both variants)
               if full or "TB_ARCH" in os.environ
               or ((d == "fuzzypi" or a == "oneshot") and (s == "icarus" or a == "pipeline"))]
    # the deep pipeline on the one-joint top (T = 10): with TB_DEEP_FULL=1 (or TB_FULL=1)
    # all of tb.matrix's subset; in CI none (test_fuzzypi_general runs a Fuzzy-PI placed for
    # 100 MHz on ECP5 with the binary32 divider, the TS-FIMM bench the fixed one)
    deep = matrix.deep_selected(t=10)
    if not full and os.environ.get("TB_DEEP_FULL", "0").strip() not in ("1", "yes", "true"):
        deep = []
    return configs + [FuzzyPIConfig("fuzzypi", c) for c in deep]


@pytest.mark.parametrize("fcfg", selected(), ids=lambda c: c.id)
def test_fuzzypi(fcfg):
    design_name, cfg = fcfg.design, fcfg.cfg
    spec = os.environ.get("TB_SPEC", "") or None
    design = generate(design_name, arch=cfg.arch, n=cfg.n, t=cfg.t, spec=spec, **cfg.options)
    spec_tag = design.meta["parameters"]["spec"]
    tag = "_".join(x for x in ("" if spec_tag == "paper" else f"s{spec_tag}", cfg.tag) if x)
    build_dir = SIM_BUILD / config_name(design_name, sim=cfg.sim, arch=cfg.arch, n=cfg.n,
                                        t=cfg.t, tag=tag)
    handle = build(design, sim=cfg.sim, build_dir=build_dir)
    random_samples, short = matrix.SAMPLES[cfg.sim]
    env = {"TB_DESIGN": design_name, "TB_ARCH": cfg.arch, "TB_N": cfg.n, "TB_T": cfg.t,
           "TB_SPEC": os.path.abspath(spec) if spec else "",
           "TB_SEED": os.environ.get("TB_SEED", "") or 31400 + 100 * cfg.n + cfg.t,
           "TB_RANDOM": os.environ.get("TB_RANDOM", "") or random_samples,
           "TB_SHORT": os.environ.get("TB_SHORT", "") or short}
    result = run(handle, test_module=TEST_MODULES[design_name], env=env)
    assert len(result.tests) == COCOTB_TESTS[design_name]
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == STREAMS[design_name]
    assert all(s["mismatches"] == 0 and s["checked_valid"] > 0 for s in streams.values())
    print(f"{fcfg.id}: {result.total('checked_valid')} valid outputs checked over "
          f"{result.total('cycles')} cycles, build {handle['build_seconds']:.1f} s, "
          f"run {result.seconds:.1f} s")


#: (design, v2 spec, arch, options) of :func:`test_fuzzypi_general`.
GENERAL_CASES = (
    ("fuzzypi", "specs/pi_general.toml", "oneshot", {"divider": "fixed"}),
    ("fuzzypi", "specs/pi_general.toml", "pipeline",
     {"divider": "binary32", "fmax": 100, "target": "ecp5"}),
    ("fuzzypi3", "specs/paper_v2.toml", "pipeline", {}),
)
#: The case CI runs (the most options at once); the others are ``slow``.
GENERAL_CI_CASE = 1


def _general_id(c):
    return f"{c[0]}-{c[1].split('/')[-1][:-5]}-{c[2]}" + "".join(f"-{v}" for v in c[3].values())


@pytest.mark.parametrize("case", [
    pytest.param(c, id=_general_id(c),
                 marks=() if j == GENERAL_CI_CASE else pytest.mark.slow)
    for j, c in enumerate(GENERAL_CASES)])
def test_fuzzypi_general(case):
    from pathlib import Path

    design_name, spec, arch, options = case
    spec = str(Path(__file__).resolve().parent.parent / spec)
    design = generate(design_name, arch=arch, spec=spec, **options)
    assert "system" in design.meta
    params = design.meta["parameters"]
    build_dir = SIM_BUILD / config_name(design.name, sim="verilator")
    handle = build(design, sim="verilator", build_dir=build_dir)
    random_samples, short = matrix.SAMPLES["verilator"]
    env = {"TB_DESIGN": design_name, "TB_ARCH": arch, "TB_N": params["n"],
           "TB_T": params["t"], "TB_SPEC": spec,
           "TB_SEED": os.environ.get("TB_SEED", "") or 31500 + params["n"],
           "TB_RANDOM": os.environ.get("TB_RANDOM", "") or random_samples // 2,
           "TB_SHORT": os.environ.get("TB_SHORT", "") or short // 2}
    result = run(handle, test_module=TEST_MODULES[design_name], env=env)
    assert len(result.tests) == COCOTB_TESTS[design_name]
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == STREAMS[design_name]
    assert all(s["mismatches"] == 0 and s["checked_valid"] > 0 for s in streams.values())
