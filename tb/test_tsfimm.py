"""pytest launcher of the TS-FIMM benches (:mod:`tb.cocotb_tsfimm`).

One pytest test per configuration (:mod:`tb.matrix`): generate the Verilog with
``hdl_gen.generate.build``, build it once in ``tb/sim_build/<config>/``, run every cocotb test of
the configuration in one simulator process. ``TB_SPEC`` names a TOML spec instead of the
paper's controller, ``TB_SEED`` the seed, ``TB_RANDOM``/``TB_SHORT`` the sample counts,
``WAVES=1`` records an FST waveform, ``TB_RULES`` selects the rule sets (:mod:`tb.matrix`; the
active-rule machine is checked against the same dense golden model).
"""

import os

import pytest

from tb import matrix
from tb.launch import SIM_BUILD, build, config_name, generate, run, waves_requested

__all__ = ["COCOTB_TESTS", "test_tsfimm"]

COCOTB_TESTS = 7


@pytest.mark.parametrize("cfg", matrix.selected(), ids=lambda c: c.id)
def test_tsfimm(cfg):
    spec = os.environ.get("TB_SPEC", "") or None
    rules = {} if cfg.rules == "all" else {"rules": cfg.rules}
    design = generate("tsfimm", arch=cfg.arch, n=cfg.n, t=cfg.t, spec=spec, **rules)
    spec_tag = design.meta["parameters"]["spec"]
    tag = "_".join(([] if spec_tag == "paper" else [f"s{spec_tag}"])
                   + ([] if cfg.rules == "all" else [cfg.rules]))
    build_dir = SIM_BUILD / config_name("tsfimm", sim=cfg.sim, arch=cfg.arch, n=cfg.n, t=cfg.t,
                                        tag=tag, waves=waves_requested())
    handle = build(design, sim=cfg.sim, build_dir=build_dir)
    random_samples, short = matrix.SAMPLES[cfg.sim]
    env = {"TB_DESIGN": "tsfimm", "TB_ARCH": cfg.arch, "TB_N": cfg.n, "TB_T": cfg.t,
           "TB_SPEC": os.path.abspath(spec) if spec else "",
           "TB_SEED": os.environ.get("TB_SEED", "") or 20260 + 100 * cfg.n + cfg.t,
           "TB_RANDOM": os.environ.get("TB_RANDOM", "") or random_samples,
           "TB_SHORT": os.environ.get("TB_SHORT", "") or short}
    result = run(handle, test_module="tb.cocotb_tsfimm", env=env)
    assert len(result.tests) == COCOTB_TESTS
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == COCOTB_TESTS
    assert all(s["mismatches"] == 0 and s["checked_valid"] > 0 for s in streams.values())
    print(f"{cfg.id}: {result.total('checked_valid')} valid outputs checked over "
          f"{result.total('cycles')} cycles, build {handle['build_seconds']:.1f} s, "
          f"run {result.seconds:.1f} s")
