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


def test_axis_bench_checks_the_channel(tmp_path):
    """The bench on a channel top whose m_axis_tid is stuck at 0 (the rest of the generated
    Verilog unchanged): the results of channels 1 and 2 come with the wrong TID, and the
    tests that compare results fail."""
    import dataclasses

    from tb.axis.configs import AxisConfig, SAMPLES
    from tb.launch import build, generate, run

    cfg = AxisConfig("fuzzypi3", "pipeline", 8, 10, "icarus")
    design = generate(cfg.design, arch=cfg.arch, n=cfg.n, t=cfg.t, interface="axis")
    good = "assign m_axis_tid = r_data[17:16];"
    assert design.verilog.count(good) == 1
    stuck = dataclasses.replace(design, verilog=design.verilog.replace(
        good, "assign m_axis_tid = 2'h0;"))
    handle = build(stuck, sim="icarus", build_dir=tmp_path / "stuck")
    long_, short = SAMPLES["icarus"]
    result = run(handle, test_module="tb.axis.cocotb_axis", quiet=True, check=False,
                 env={"TB_DESIGN": cfg.design, "TB_ARCH": cfg.arch, "TB_N": 8, "TB_T": 10,
                      "TB_SPEC": "", "TB_SEED": 5, "TB_RANDOM": long_, "TB_SHORT": short})
    assert len(result.tests) == 6
    assert set(result.failed) >= {"one_sample_per_clock", "long_random_stream",
                                  "reset_mid_stream"}, result.failed
