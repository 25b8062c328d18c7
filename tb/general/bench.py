"""Run the general-system cocotb bench on one spec file (used by ``tb/test_general.py``,
:mod:`tb.general.report` and ``python -m tb.simulate`` through the same module)."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

__all__ = ["TEST_MODULE", "run_general"]

#: The cocotb module of the general bench.
TEST_MODULE = "tb.general.cocotb_general"


def run_general(spec, *, arch, sim, seed=None, random_samples=None, short=None, tag="",
                divider=None):
    """Generate the module ``python -m hdl_gen generate --spec <spec> --arch <arch>
    [--divider <divider>]`` writes, build it for ``sim`` in
    ``tb/sim_build/general_<arch>_<sim>_<tag or spec stem>[_b32]/`` and run every test of
    :data:`TEST_MODULE`; returns ``(design, handle, result)`` (the result not checked: the
    caller asserts)."""
    from golden.spec import SpecWarning
    from tb.general import matrix
    from tb.launch import SIM_BUILD, build, config_name, generate, run, waves_requested

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        design = generate("tsfimm", arch=arch, spec=str(spec), divider=divider)
    tag = (tag or Path(spec).stem) + ("_b32" if divider == "binary32" else "")
    build_dir = SIM_BUILD / config_name("general", sim=sim, arch=arch, tag=tag,
                                        waves=waves_requested())
    handle = build(design, sim=sim, build_dir=build_dir)
    rand, sh = matrix.samples(sim)
    params = design.meta["parameters"]
    env = {"TB_DESIGN": "tsfimm", "TB_ARCH": arch, "TB_N": params["n"], "TB_T": params["t"],
           "TB_SPEC": os.path.abspath(spec),
           "TB_SEED": seed if seed is not None else (os.environ.get("TB_SEED", "") or 2026),
           "TB_RANDOM": random_samples or rand, "TB_SHORT": short or sh}
    result = run(handle, test_module=TEST_MODULE, env=env, check=False, quiet=True)
    return design, handle, result
