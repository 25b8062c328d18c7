"""pytest launcher of the AXI4-Stream benches (:mod:`tb.axis.cocotb_axis`).

Each configuration (:mod:`tb.axis.configs`): generate ``--interface axis`` Verilog, build it
once in ``tb/sim_build/axis_<design>_.../``, run the six cocotbext-axi tests in one simulator
process and check, from the counts each stream records, that something was compared, sent ==
accepted == received and there was no mismatch. CI runs one configuration per simulator; the
rest are ``slow`` (``make axis-all``, which also writes ``reports/axis.md``).
``TB_SEED``, ``TB_RANDOM``, ``TB_SHORT`` override the seed and sample counts.
"""

import pytest

from tb.axis.configs import CI_CONFIGS, SLOW_CONFIGS, check_streams, run_config

__all__ = ["test_axis"]


def _params():
    return ([pytest.param(c, id=c.id) for c in CI_CONFIGS]
            + [pytest.param(c, id=c.id, marks=pytest.mark.slow) for c in SLOW_CONFIGS])


@pytest.mark.parametrize("cfg", _params())
def test_axis(cfg):
    design, handle, result, streams = run_config(cfg)
    check_streams(result, streams)
    print(f"{cfg.id}: " + ", ".join(
        f"{k} {s['sent']} sent / {s['received']} received" for k, s in streams.items())
        + f"; build {handle['build_seconds']:.1f} s, run {result.seconds:.1f} s")
