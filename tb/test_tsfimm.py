"""pytest launcher of the TS-FIM bench (:mod:`tb.cocotb_tsfimm`).

One pytest test per configuration (:mod:`tb.matrix`: the paper's controller at several N and T,
the active-rule machine, deep pipelines, and systems read from v1/v2 specs, ``.fis`` and ``.fll``
files): generate the module ``python -m hdl_gen generate`` writes, build it once in
``tb/sim_build/tsfimm_.../``, run every cocotb test of the configuration in one simulator
process; every output port is compared with ``golden.general.model`` on every cycle. What CI
runs is unmarked, the rest of the sweep is ``slow``. Then ``python -m tb.simulate`` on a v2
spec and a ``.fis`` file (the fuzzing on random systems is :mod:`tb.fuzz`). ``TB_SEED`` changes the seed,
``TB_RANDOM``/``TB_SHORT`` the sample counts, ``WAVES=1`` records an FST waveform.
"""

import pytest

from tb import matrix
from tb.cocotb_tsfimm import COCOTB_TESTS

__all__ = ["test_tsfimm", "test_simulate"]


def _params():
    return ([pytest.param(c, id=c.id) for c in matrix.selected()]
            + [pytest.param(c, id=c.id, marks=pytest.mark.slow) for c in matrix.slow()])


@pytest.mark.parametrize("cfg", _params())
def test_tsfimm(cfg, request):
    full = request.node.get_closest_marker("slow") is not None
    design, handle, result = matrix.run(cfg, full=full)
    if "divider" in cfg.options:
        assert design.meta["parameters"]["divider"] == cfg.options["divider"]
    assert not result.failed, "\n".join(f"{k}: {v}" for k, v in result.failed.items())
    assert len(result.tests) == COCOTB_TESTS, f"{len(result.tests)} cocotb tests ran"
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == COCOTB_TESTS, sorted(streams)
    assert all(s["mismatches"] == 0 and s["checked_valid"] > 0 for s in streams.values())
    print(f"{cfg.id}: {design.name}, {result.total('checked_valid')} valid outputs checked "
          f"over {result.total('cycles')} cycles, build {handle['build_seconds']:.1f} s, "
          f"run {result.seconds:.1f} s")


@pytest.mark.parametrize("flag,path,stem", [
    ("--spec", "specs/approx_1in.toml", "tsfimm_os_n12_t6_s"),
    ("--fis", "tests/data/ctl_2in1out.fis", "tsfimm_os_n12_t8_s")], ids=("v2", "fis"))
def test_simulate(capsys, flag, path, stem):
    """``python -m tb.simulate --spec <v2>`` / ``--fis <file>`` (``make sim SPEC=`` /
    ``FIS=``) runs the bench and prints the usual one line."""
    from tb import simulate

    assert simulate.main(["--design", "tsfimm", flag, str(matrix.REPO_ROOT / path), "--sim",
                          "icarus", "--random", "200", "--short", "150"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(stem), lines[0]
    assert f"(icarus): {COCOTB_TESTS} cocotb tests passed" in lines[0], lines[0]
    assert ", 0 mismatches" in lines[0], lines[0]
