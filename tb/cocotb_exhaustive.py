"""cocotb test of a TS-FIMM top on every input pair (x0, x1), one per clock.

Drives all ``2^(N+1) x 2^(N+1)`` pairs (x0 major) through :class:`tb.harness.TB`, which compares
``out_valid`` and ``vd`` on every cycle with the golden model ``golden.general.model.evaluate``
of the spec's general form (the divider of the top's meta data), and writes
the observed ``vd`` of the valid outputs, in input order, to ``TB_DUMP`` (a ``.npy`` file), so a
launcher can compare two tops with each other. For small N only (N = 8: 262,144 pairs).
"""

import os

import numpy as np

import cocotb

from golden.general.convert import controller_plan
from tb.config import BenchConfig
from tb.harness import TB, Stimulus
from tb.tsfim_golden import segment_model

__all__ = ["all_pairs"]


@cocotb.test()
async def all_pairs(dut):
    """Every (x0, x1) pair of [sV.N] x [sV.N], one per clock."""
    cfg = BenchConfig.from_env()
    plan = controller_plan(cfg.spec())
    divider = cfg.meta["parameters"].get("divider", "binary32")
    tb = TB.from_meta(dut, cfg.meta, model=segment_model(plan, ["vd"], divider))
    await tb.start()
    xs = np.arange(plan.x.min_int, plan.x.max_int + 1, dtype=np.int64)
    x0 = np.repeat(xs, xs.size)
    x1 = np.tile(xs, xs.size)
    result = await tb.run(Stimulus({"x0": x0, "x1": x1}), name="all_pairs")
    assert result.valid_in == x0.size == result.checked_valid
    out_valid = np.array(result.observed["out_valid"])
    vd = np.array(result.observed["vd"], dtype=np.int64)[out_valid == 1]
    assert vd.size == x0.size
    dump = os.environ.get("TB_DUMP", "")
    if dump:
        np.save(dump, vd)
