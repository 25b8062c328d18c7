"""pytest launcher of the general-system bench (:mod:`tb.general.cocotb_general`).

One pytest test per configuration (:mod:`tb.general.matrix`): generate the module that
``python -m hdl_gen generate --spec <file> --arch <arch>`` writes, build it once in
``tb/sim_build/general_<arch>_<sim>_<spec>/``, run every cocotb test of the module in one
simulator process; every output port is compared with ``golden.general.model`` on every cycle.
Then the CI share of the fuzzing on random general systems (:mod:`tb.general.fuzz`,
``FUZZ_GENERAL`` systems from ``FUZZ_GENERAL_SEED``).
"""

import os

import pytest

from tb.general import matrix
from tb.general.bench import run_general
from tb.general.cocotb_general import COCOTB_TESTS

__all__ = ["test_general", "test_random_general_system"]


@pytest.mark.parametrize("cfg", matrix.selected(), ids=lambda c: c.id)
def test_general(cfg):
    design, handle, result = run_general(cfg.spec, arch=cfg.arch, sim=cfg.sim,
                                         divider=cfg.divider)
    if cfg.divider:
        assert design.meta["general"]["divider"] == cfg.divider
    assert not result.failed, "\n".join(f"{k}: {v}" for k, v in result.failed.items())
    assert len(result.tests) == COCOTB_TESTS, f"{len(result.tests)} cocotb tests ran"
    streams = {s["stream"]: s for s in result.summaries}
    assert len(streams) == COCOTB_TESTS
    assert all(s["mismatches"] == 0 and s["checked_valid"] > 0 for s in streams.values())
    print(f"{cfg.id}: {design.name}, {result.total('checked_valid')} valid outputs checked "
          f"over {result.total('cycles')} cycles, build {handle['build_seconds']:.1f} s, "
          f"run {result.seconds:.1f} s")


_FUZZ_FIRST = int(os.environ.get("FUZZ_GENERAL_SEED", "1300"))
_FUZZ_SEEDS = range(_FUZZ_FIRST, _FUZZ_FIRST + int(os.environ.get("FUZZ_GENERAL", "3")))


@pytest.mark.parametrize("seed", _FUZZ_SEEDS)
def test_random_general_system(seed):
    from tb.general.fuzz import run_case

    rec = run_case(seed, random_samples=1000, short_samples=300)
    assert rec["ok"], f"general fuzz seed {seed} ({rec['describe']}): " \
                      f"{rec['error'] or 'no sample compared'}"
    assert rec["mismatches"] == 0 and rec["checked_valid"] >= 1000


def _bulk(argv):
    from tb.bulk.__main__ import build_parser, run

    return run(build_parser().parse_args(argv), log=lambda msg: None)


def test_bulk_general(tmp_path):
    """The bulk harness on a general design: the two-output example pipelined, gapped, every
    output port compared; the same Verilog with one output one LSB high must be reported."""
    import warnings

    from golden.spec import SpecWarning
    from tb.general.mutation import mutate
    from tb.launch import generate

    spec = str(matrix.REPO_ROOT / "specs" / "two_outputs.toml")
    argv = ["--design", "tsfimm", "--spec", spec, "--arch", "pipeline", "--samples", "200000",
            "--gaps"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        record, first = _bulk(argv)
        assert record["samples"] == 200000 and record["mismatches"] == 0, first[0].describe()
        design = generate("tsfimm", arch="pipeline", spec=spec)
        bad = mutate(design, "vd_brake_plus_one_lsb")
        path = tmp_path / "mutant.v"
        path.write_text(bad.verilog.replace(f"module {design.name}(", "module mutant_top(", 1))
        record, first = _bulk(argv[:-3] + ["--samples", "20000", "--verilog", str(path),
                                           "--top", "mutant_top"])
    assert record["mismatches"] > 0
    assert set(first[0].expected) == {"out_valid", "vd_torque", "vd_brake"}
    assert first[0].got["vd_brake"] == first[0].expected["vd_brake"] + 1
    assert first[0].got["vd_torque"] == first[0].expected["vd_torque"]


def test_bulk_general_binary32():
    """The bulk harness on the paper's controller as a v2 spec at N = 16 with --divider
    binary32: every sample equals golden.general.model with the binary32 quotient (which, at
    N = 16, differs from the fixed one on about 1 sample in 2,400)."""
    import warnings

    from golden.spec import SpecWarning

    spec = str(matrix.REPO_ROOT / "specs" / "paper_v2.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        record, first = _bulk(["--design", "tsfimm", "--spec", spec, "--n", "16", "--t", "10",
                               "--divider", "binary32", "--arch", "pipeline", "--samples",
                               "100000", "--gaps"])
    assert record["samples"] == 100000 and record["mismatches"] == 0, first[0].describe()


def test_simulate_v2_spec(capsys):
    """``python -m tb.simulate --spec <v2>`` (``make sim SPEC=``) runs the general bench and
    prints the usual one line."""
    from tb import simulate

    spec = str(matrix.REPO_ROOT / "specs" / "approx_1in.toml")
    assert simulate.main(["--design", "tsfimm", "--spec", spec, "--sim", "icarus",
                          "--random", "200", "--short", "150"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("tsfimm_os_n12_t6_s") and "(icarus): 8 cocotb tests passed" in \
        lines[0] and ", 0 mismatches" in lines[0]
