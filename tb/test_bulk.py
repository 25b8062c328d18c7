"""The bulk harness (``python -m tb.bulk``): exhaustive equivalence, random streams of the
controllers, netlists that are not the generator's, and the command line's contract.

CI runs every TS-FIMM variant exhaustively at N = 8 (262,144 pairs each): the variants are
those the generator declares (``hdl_gen.generate.ARCHS``, its register-cut presets), so a new
preset is covered without touching this file. ``make exhaustive`` goes to N = 10 and 12.
"""

import json
import subprocess
import sys

import pytest

from hdl_gen.generate import ARCHS
from hdl_gen.generate import build as hdl_build
from tb.bulk.__main__ import build_parser, run
from tb.bulk.golden_side import UnknownOption, golden_config
from tb.bulk.netlists import wrapped
from tb.launch import REPO_ROOT

__all__ = []

BUILD = REPO_ROOT / "tb" / "sim_build" / "bulk"


def _check(argv):
    args = build_parser().parse_args(argv)
    return run(args, log=lambda msg: None)


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("t", (4, 10))
def test_exhaustive_tsfimm_n8(arch, t):
    record, first = _check(["--design", "tsfimm", "--arch", arch, "--n", "8", "--t", str(t),
                            "--exhaustive"])
    assert record["samples"] == 2 ** (2 * 8 + 2)
    assert record["mismatches"] == 0, first[0].describe()
    assert record["first_mismatch"] is None


@pytest.mark.parametrize("design,arch,n", [("fuzzypi", a, 16) for a in ARCHS])
def test_controllers_random_with_gaps(design, arch, n):
    record, first = _check(["--design", design, "--arch", arch, "--n", str(n), "--t", "10",
                            "--samples", "100000", "--gaps", "--seed", "7"])
    assert record["samples"] == 100000
    assert record["cycles"] > record["samples"]           # the gaps are there
    assert record["mismatches"] == 0, first[0].describe()


@pytest.mark.parametrize("design,spec,extra", [
    ("fuzzypi", "specs/pi_general.toml", ["--arch", "pipeline", "--divider", "binary32"]),
    ("fuzzypi3", "specs/paper_v2.toml", ["--arch", "oneshot"]),
])
def test_controllers_general_random_with_gaps(design, spec, extra):
    """A Fuzzy-PI around a general system (v2 spec): golden.fuzzypi.run of the plans the
    generator states, with its divider."""
    record, first = _check(["--design", design, "--spec", str(REPO_ROOT / spec), *extra,
                            "--samples", "50000", "--gaps", "--seed", "5"])
    # fuzzypi3: channel-tagged, a tag >= 3 now and then (no channel: not a sample)
    assert record["samples"] == 50000 if design == "fuzzypi" else record["samples"] > 45000
    assert record["mismatches"] == 0, first[0].describe()


def test_general_controller_golden_side_takes_the_divider():
    from golden.plan import GeneralControllerPlan

    spec = str(REPO_ROOT / "specs" / "pi_general.toml")
    for divider, want in ((None, "fixed"), ("binary32", "binary32")):
        kw = {"design": "fuzzypi", "spec": spec, "divider": divider}
        meta = hdl_build(**kw).meta
        cfg = golden_config(kw, meta)
        assert isinstance(cfg.plans[0], GeneralControllerPlan)
        assert dict(cfg.extra)["divider"] == want


@pytest.mark.parametrize("arch", ARCHS)
def test_tsfimm_random_n16_gaps(arch):
    record, first = _check(["--design", "tsfimm", "--arch", arch, "--n", "16", "--t",
                            "10", "--samples", "300000", "--gaps", "--seed", "3"])
    assert record["mismatches"] == 0, first[0].describe()


def test_all_rules_placed_for_ecp5_with_fan_out_copies():
    """The all-rule machine placed for 200 MHz on ECP5: registered multipliers (their
    behavioural model), the rules' own Z and degree registers, the sum's copies and the cut
    wm_o (hdl_gen.general_timing.fans_out) compute the golden outputs bit for bit."""
    record, first = _check(["--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t",
                            "4", "--divider", "fixed", "--fmax", "200", "--target", "ecp5",
                            "--samples", "20000", "--gaps", "--seed", "5"])
    assert record["samples"] == 20000
    assert record["mismatches"] == 0, first[0].describe()


def test_fuzzypi_all_rules_placed_for_ecp5_with_input_copies():
    """The Fuzzy-PI of all rules placed for 150 MHz on ECP5: its TS-FIM's lanes each read their
    own kept copy of X0, X1 (input_copies) and its IPM's E_prev is reset-less behind the flag
    e_fresh; the closed-form golden Fuzzy-PI outputs bit for bit over a stream with gaps (the
    TS-FIMM of the same options has one register per input)."""
    import re

    kw = dict(n=8, t=4, divider="fixed", fmax=150, target="ecp5")
    fp = hdl_build("fuzzypi", "pipeline", **kw).verilog
    copies = set(re.findall(r"\br_in_x(\d)_c(\d+)\b", fp))
    assert {i for i, _ in copies} == {"0", "1"} and len(copies) >= 8
    assert "e_fresh" in fp
    assert not re.search(r"\br_in_x\d_c\d+\b", hdl_build("tsfimm", "pipeline", **kw).verilog)
    record, first = _check(["--design", "fuzzypi", "--arch", "pipeline", "--n", "8", "--t", "4",
                            "--divider", "fixed", "--fmax", "150", "--target", "ecp5",
                            "--samples", "20000", "--gaps", "--seed", "8"])
    assert record["samples"] == 20000
    assert record["mismatches"] == 0, first[0].describe()


def test_binary32_placed_for_ecp5_with_every_quotient_cut_form():
    """The active-rule machine with the binary32 divider placed for 200 MHz on ECP5: FP2F's
    zero-test cuts (fp2f_z<k>), the non-restoring FDiv with a cut after every step and F2FP's
    shifter cuts compute the golden outputs bit for bit."""
    from hdl_gen.generate import place_controller

    stages = place_controller("tsfimm", n=8, t=4, rules="active", divider="binary32",
                              target="ecp5", fmax=200).stages
    assert {"fp2f_z4", "fp2f_z0", "d1", "d26", "d27", "f2fp_t", "f2fp_h1"} <= set(stages)
    record, first = _check(["--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t",
                            "4", "--divider", "binary32", "--rules", "active", "--fmax", "200",
                            "--target", "ecp5", "--samples", "20000", "--gaps", "--seed", "6"])
    assert record["samples"] == 20000
    assert record["mismatches"] == 0, first[0].describe()


def _netlist(tmp_path, fault, **kw):
    gen = hdl_build("tsfimm", "oneshot", n=8, t=4)
    path = tmp_path / f"net_{fault}.v"
    path.write_text(wrapped(gen.verilog, gen.meta, top="hand_top", fault=fault, **kw))
    return path


@pytest.mark.parametrize("fault", [None, "flip_lsb_at", "drop_every"])
def test_given_netlist(tmp_path, fault):
    """A correct netlist of another name passes; a wrong one is reported, every cycle counted."""
    path = _netlist(tmp_path, fault)
    record, first = _check(["--design", "tsfimm", "--arch", "oneshot", "--n", "8", "--t", "4",
                            "--samples", "30000", "--verilog", str(path), "--top", "hand_top"])
    if fault is None:
        assert record["mismatches"] == 0
        return
    assert record["mismatches"] > 1
    assert len(first) > 1 and first[0].cycle < first[1].cycle
    m = record["first_mismatch"]
    assert m["expected"] != m["got"]
    if fault == "flip_lsb_at":
        assert m["expected"]["vd"] == 5 and m["got"]["vd"] == 4
    else:
        assert m["expected"]["out_valid"] == 1 and m["got"]["out_valid"] == 0


@pytest.mark.slow
def test_given_netlist_late_valid(tmp_path):
    path = _netlist(tmp_path, "late_valid")
    record, _ = _check(["--design", "tsfimm", "--arch", "oneshot", "--n", "8", "--t", "4",
                        "--samples", "20000", "--gaps", "--verilog", str(path),
                        "--top", "hand_top"])
    assert record["mismatches"] > 100


def test_cli_json_and_exit_status(tmp_path):
    """stdout is one JSON line also on a mismatch; the exit status is 1; stderr explains."""
    path = _netlist(tmp_path, "flip_lsb_at")          # the library of test_given_netlist
    cmd = [sys.executable, "-m", "tb.bulk", "--design", "tsfimm", "--arch", "oneshot", "--n",
           "8", "--t", "4", "--samples", "50000", "--json", "--verilog", str(path),
           "--top", "hand_top"]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO_ROOT)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1
    record = json.loads(lines[0])
    assert set(record) == {"samples", "cycles", "mismatches", "first_mismatch",
                           "samples_per_s", "build_s"}
    assert record["mismatches"] > 0 and record["first_mismatch"]["got"]["vd"] == 4
    assert "MISMATCH" in proc.stderr and "expected" in proc.stderr


@pytest.mark.parametrize("argv,needle", [
    (["--design", "tsfimm", "--n", "99", "--t", "4"], "n"),
    (["--design", "fuzzypi", "--n", "8", "--t", "4", "--exhaustive"], "--exhaustive"),
    (["--design", "tsfimm", "--n", "8", "--t", "4", "--verilog", "x.v"], "--top"),
    (["--design", "tsfimm", "--n", "8", "--t", "4", "--samples", "0"], "--samples"),
])
def test_cli_bad_input(argv, needle):
    proc = subprocess.run([sys.executable, "-m", "tb.bulk", *argv], capture_output=True,
                          text=True, cwd=REPO_ROOT)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and needle in proc.stderr
    assert "Traceback" not in proc.stderr


def test_unknown_generator_option_is_refused():
    """An option the golden model has no keyword for is an error, not a guess."""
    gen = hdl_build("tsfimm", "oneshot", n=8, t=4)
    with pytest.raises(UnknownOption, match="dither"):
        golden_config({"design": "tsfimm", "n": 8, "t": 4, "dither": "on"}, gen.meta)
    with pytest.raises(UnknownOption, match="interface"):
        golden_config({"design": "tsfimm", "n": 8, "t": 4, "interface": "axis"}, gen.meta)
    cfg = golden_config({"design": "tsfimm", "arch": "oneshot", "n": 8, "t": 4}, gen.meta)
    # the one machine's golden side: every output port, the paper's divider by default
    assert cfg.design == "general"
    assert dict(cfg.extra) == {"ports": ("vd",), "divider": "binary32"}


def test_golden_option_reaches_the_golden_model():
    """--divider reaches golden.general.model.evaluate: it is passed on, not refused, and a
    divider other than the generator's is refused."""
    gen = hdl_build("tsfimm", "oneshot", n=8, t=4, divider="fixed")
    cfg = golden_config({"design": "tsfimm", "n": 8, "t": 4, "divider": "fixed"}, gen.meta)
    assert dict(cfg.extra)["divider"] == "fixed"
    with pytest.raises(UnknownOption, match="divider"):
        golden_config({"design": "tsfimm", "n": 8, "t": 4, "divider": "binary32"}, gen.meta)


@pytest.mark.parametrize("extra", [["--divider", "fixed"], ["--rules", "active"]])
def test_exhaustive_tsfimm_options_n8(extra):
    """The pipeline generator options, exhaustively at N = 8 (pipeline)."""
    record, first = _check(["--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t", "4",
                            "--exhaustive", *extra])
    assert record["samples"] == 2 ** 18
    assert record["mismatches"] == 0, first[0].describe()


def test_golden_side_checks_the_generator_spec():
    gen = hdl_build("tsfimm", "oneshot", n=8, t=4)
    with pytest.raises(UnknownOption, match="spec"):
        golden_config({"design": "tsfimm", "n": 8, "t": 6}, gen.meta)


def test_bulk_general(tmp_path):
    """The bulk harness on a general design: the two-output example pipelined, gapped, every
    output port compared; the same Verilog with one output one LSB high must be reported."""
    import warnings

    from golden.spec import SpecWarning
    from tb.mutation_check import mutate
    from tb.launch import generate

    spec = str(REPO_ROOT / "specs" / "two_outputs.toml")
    argv = ["--design", "tsfimm", "--spec", spec, "--arch", "pipeline", "--samples", "200000",
            "--gaps"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        record, first = _check(argv)
        assert record["samples"] == 200000 and record["mismatches"] == 0, first[0].describe()
        design = generate("tsfimm", arch="pipeline", spec=spec)
        bad = mutate(design, "vd_brake_plus_one_lsb")
        path = tmp_path / "mutant.v"
        path.write_text(bad.verilog.replace(f"module {design.name}(", "module mutant_top(", 1))
        record, first = _check(argv[:-3] + ["--samples", "20000", "--verilog", str(path),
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

    spec = str(REPO_ROOT / "specs" / "paper_v2.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        record, first = _check(["--design", "tsfimm", "--spec", spec, "--n", "16", "--t", "10",
                                "--divider", "binary32", "--arch", "pipeline", "--samples",
                                "100000", "--gaps"])
    assert record["samples"] == 100000 and record["mismatches"] == 0, first[0].describe()


# CI's subset: the two cheapest cores of each set (tests/test_tunable.py runs the others'
# machines in amaranth.sim); `make test-slow` runs every case
@pytest.mark.parametrize("extra", [
    pytest.param(["--arch", "pipeline", "--n", "8", "--t", "4"], marks=pytest.mark.slow),
    ["--spec", str(REPO_ROOT / "specs/two_outputs.toml"),
     "--stages", "in,mfm_1,mfm,om_1,om,wm_in,wm,t1,sum,d5,out"],
    ["--fis", str(REPO_ROOT / "tests/data/ctl_2in1out.fis"), "--n", "10", "--t", "6",
     "--arch", "oneshot"],
    pytest.param(["--rules", "active", "--arch", "pipeline", "--n", "10", "--t", "6"],
                 marks=pytest.mark.slow),
])
def test_tunable_untouched_equals_none(extra):
    """A retunable core (``--tunable consequents``) whose AXI4-Lite slave stays idle computes
    with its power-up parameters, the spec's: the none machine's golden outputs, bit for
    bit, at every cycle (docs/tunable.md)."""
    record, first = _check(["--design", "tsfimm", "--tunable", "consequents", *extra,
                            "--samples", "30000", "--gaps", "--seed", "4"])
    assert record["samples"] == 30000
    assert record["mismatches"] == 0, first[0].describe()


@pytest.mark.parametrize("extra", [
    pytest.param(["--arch", "pipeline", "--n", "8", "--t", "4"], marks=pytest.mark.slow),
    ["--fis", str(REPO_ROOT / "tests/data/ctl_2in1out.fis"), "--n", "10", "--t", "6",
     "--arch", "oneshot"],
    # the deepest core of the set (placed for 100 MHz): out of CI's subset
    pytest.param(["--arch", "pipeline", "--n", "8", "--t", "4", "--fmax", "100", "--target",
                  "ecp5"], marks=pytest.mark.slow),
    pytest.param(["--rules", "active", "--arch", "pipeline", "--n", "10", "--t", "6"],
                 marks=pytest.mark.slow),
])
def test_tunable_all_untouched_equals_none(extra):
    """``--tunable all`` (the MFs' breakpoints and slopes in registers too), its slave idle:
    the none machine's golden outputs, bit for bit, at every cycle."""
    record, first = _check(["--design", "tsfimm", "--tunable", "all", *extra,
                            "--samples", "30000", "--gaps", "--seed", "4"])
    assert record["samples"] == 30000
    assert record["mismatches"] == 0, first[0].describe()


@pytest.mark.parametrize("active", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_tunable_all_smooth_untouched_equals_none(tmp_path, active):
    """``--tunable all`` of a system with smooth MFs (their tables' samples in registers),
    its slave idle: the none machine's golden outputs, bit for bit, at every cycle (the
    active-rule core too, where the precondition holds)."""
    from golden.general.spec_toml import to_toml
    from tb.tunable import smooth_system

    (tmp_path / "s.toml").write_text(to_toml(smooth_system(active)))
    rules = ["--rules", "active"] if active else []
    record, first = _check(["--design", "tsfimm", "--tunable", "all", "--spec",
                            str(tmp_path / "s.toml"), "--arch", "pipeline", *rules,
                            "--samples", "30000", "--gaps", "--seed", "4"])
    assert record["samples"] == 30000
    assert record["mismatches"] == 0, first[0].describe()


@pytest.mark.parametrize("extra", [
    pytest.param(["--tunable", "consequents", "--arch", "oneshot", "--n", "8", "--t", "4"],
                 marks=pytest.mark.slow),
    pytest.param(["--tunable", "consequents", "--rules", "active", "--arch", "pipeline",
                  "--n", "10", "--t", "6"], marks=pytest.mark.slow),
    ["--tunable", "all", "--spec", str(REPO_ROOT / "specs/pi_general.toml"), "--arch",
     "pipeline", "--fmax", "100", "--target", "ecp5", "--divider", "fixed"],
    ["--tunable", "all", "--spec", str(REPO_ROOT / "specs/pi_channels.toml"), "--arch",
     "pipeline"],
    # the three joints: their own kp, ki fields (the gains multiplied, not shift-add)
    pytest.param(["--tunable", "all", "--design", "fuzzypi3", "--n", "12", "--t", "8",
                  "--arch", "oneshot"], marks=pytest.mark.slow),
])
def test_tunable_fuzzypi_untouched_equals_none(extra):
    """A Fuzzy-PI whose TS-FIM is retunable, its slave idle: the none controller's golden R
    at every cycle (the state, the IPM and the IM as in the none machine)."""
    design = [] if "--design" in extra else ["--design", "fuzzypi"]
    record, first = _check([*design, *extra, "--samples", "30000", "--gaps", "--seed", "4"])
    assert record["samples"] > 29000
    assert record["mismatches"] == 0, first[0].describe()
