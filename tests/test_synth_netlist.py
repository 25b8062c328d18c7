"""The post-synthesis netlist check of ``python -m synth`` (synth/netlist_check.py).

Without tools: the plan (default samples, off, refused), the cell scan, the scripts that write
the netlist, the CSV columns. With Yosys (marker ``synth``): the xc6v netlist of the smallest
TS-FIMM passes with 0 mismatches, and the same netlist with a deliberate fault
(tb/bulk/netlists.py) is reported with mismatches, so the check can fail. The ECP5 netlists
(MULT18X18D through our model, the timing wrapper's extra cycle) are marked ``slow``.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from synth import ecp5, netlist_check, xc6v
from synth.cli import build_parser, run_one
from synth.netlist_check import (DEFAULT_SAMPLES, check_netlist, defined_modules,
                                 instantiated_cells, plan_check, simulation_source)
from synth.results_csv import COLUMNS, row_from_result
from synth.source import from_generator

__all__ = []

ROOT = Path(__file__).resolve().parents[1]
N, T = 4, 2


def _synth(*args):
    return subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


@pytest.fixture(scope="module")
def small():
    return from_generator(design="tsfimm", arch="oneshot", n=N, t=T)


def test_default_is_on_for_a_generated_design(small):
    args = build_parser().parse_args(["--target", "xc6v", "--design", "tsfimm", "--n", "4",
                                      "--t", "2"])
    assert args.netlist_check is None and DEFAULT_SAMPLES >= 100_000
    from synth.cli import _plan_netlist_check

    check, skipped = _plan_netlist_check(args, small)
    assert skipped is None and check.samples == DEFAULT_SAMPLES
    assert check.golden.design == "general" and not check.golden.stateful


def test_zero_turns_it_off_and_verilog_has_none(small):
    kw = {"design": "tsfimm", "arch": "oneshot", "n": N, "t": T}
    assert plan_check(0, kwargs=kw, meta=small.meta, requested=True) == (None, None)
    check, why = plan_check(DEFAULT_SAMPLES, kwargs=None, meta={}, requested=False)
    assert check is None and "no golden model" in why
    with pytest.raises(ValueError, match="--netlist-check: the Verilog was not generated"):
        plan_check(10, kwargs=None, meta={}, requested=True)


def test_a_top_the_harness_cannot_drive_is_skipped_or_refused():
    src = from_generator(design="tsfimm", arch="oneshot", n=N, t=T, interface="axis")
    kw = {"design": "tsfimm", "arch": "oneshot", "n": N, "t": T, "interface": "axis"}
    check, why = plan_check(DEFAULT_SAMPLES, kwargs=kw, meta=src.meta, requested=False)
    assert check is None and "bulk harness cannot check" in why
    with pytest.raises(ValueError, match="give --netlist-check 0"):
        plan_check(1000, kwargs=kw, meta=src.meta, requested=True)


@pytest.mark.parametrize("args, message", [
    (("--design", "tsfimm", "--n", "4", "--t", "2", "--netlist-check", "-5"),
     "--netlist-check must be an integer >= 0"),
    (("--verilog", "rtl_out/tsfimm_os_n8_t4.v", "--top", "tsfimm_os_n8_t4",
      "--netlist-check", "1000"), "--netlist-check: the Verilog was not generated"),
])
def test_bad_requests_are_one_line_before_synthesis(tmp_path, args, message):
    proc = _synth("--target", "xc6v", "--workdir", str(tmp_path / "w"), *args)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "w" / "netlist.v").exists()          # no tool ran


def test_the_flows_write_the_netlist_after_synthesis():
    for script, synth_cmd in ((xc6v.yosys_script("top"), "synth_xilinx"),
                              (ecp5.yosys_script("top"), "synth_ecp5")):
        lines = script.splitlines()
        write = lines.index("write_verilog -noattr netlist.v")
        assert write > next(i for i, ln in enumerate(lines) if ln.startswith(synth_cmd))


NETLIST = """module top(clk, a, y);
  input clk; input a; output y;
  wire w;
  LUT4 #(
    .INIT(16'h5555)
  ) \\u.l0  (
    .A(a), .B(1'h0), .C(1'h0), .D(1'h0), .Z(w)
  );
  EHXPLLL \\pll  (
    .CLKI(clk)
  );
  TRELLIS_FF \\q  (.CLK(clk), .DI(w), .Q(y));
  assign y = w;
endmodule
"""


def test_cells_are_found_and_a_blackbox_is_refused():
    assert instantiated_cells(NETLIST) == ["EHXPLLL", "LUT4", "TRELLIS_FF"]
    lib = "(* blackbox *)\nmodule DP16KD(x);\nendmodule\nmodule LUT4(A);\nendmodule\n"
    assert defined_modules(lib) == {"DP16KD": False, "LUT4": True}
    with pytest.raises(ValueError) as exc:
        simulation_source(NETLIST, "ecp5")
    text = str(exc.value)
    assert "\n" not in text and "instantiates EHXPLLL," in text and "LUT4" not in text
    # without the PLL every cell has a model: netlist first, then the models (the block RAM's
    # and the multiplier's our own, hdl_gen/models)
    ok = simulation_source(NETLIST.replace("EHXPLLL \\pll  (\n    .CLKI(clk)\n  );\n", ""),
                           "ecp5")
    assert ok.startswith("module top(") and "module MULT18X18D(" in ok
    assert "module DP16KD(" in ok
    assert "`include" not in ok and "module TRELLIS_FF(" in ok and "module CCU2C(" in ok


def test_csv_columns_of_both_targets():
    assert {"netlist_samples", "netlist_mismatches", "ecp5_netlist_samples",
            "ecp5_netlist_mismatches"} <= set(COLUMNS)
    base = {"design": "tsfimm", "arch": "oneshot", "N": 4, "T": 2, "rule_set": "all"}
    x = dict(base, target="xc6v", NR=1, NLUT=2, NMULT=3, CARRY4=4, PNR=0.1, PNLUT=0.2,
             PNMULT=0.3, yosys_wall_s=1.0, tool="Yosys", netlist_check={"samples": 7,
                                                                        "mismatches": 0})
    row = row_from_result(x)
    assert (row["netlist_samples"], row["netlist_mismatches"]) == (7, 0)
    row = row_from_result(dict(x, netlist_check=None))
    assert row.get("netlist_samples") is None and row.get("netlist_mismatches") is None
    e = dict(base, target="ecp5", fmax_mhz=5.0, lut4=1, ff=2, ccu2c=3, mult18=4,
             wrapper="input registers", router="router2", seed=1, yosys_wall_s=1.0,
             nextpnr_wall_s=2.0, tool="t", netlist_check={"samples": 9, "mismatches": 2})
    row = row_from_result(e)
    assert (row["ecp5_netlist_samples"], row["ecp5_netlist_mismatches"]) == (9, 2)
    assert "netlist_samples" not in row


# --------------------------------------------------------------------- with Yosys + Verilator

SAMPLES = 20_000


@pytest.fixture(scope="module")
def xc6v_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("netlist_xc6v")
    args = build_parser().parse_args([
        "--target", "xc6v", "--design", "tsfimm", "--arch", "oneshot", "--n", str(N),
        "--t", str(T), "--workdir", str(work), "--timeout", "600", "--no-timing",
        "--netlist-check", str(SAMPLES)])
    return run_one(args), work


@pytest.mark.synth
def test_xc6v_netlist_matches_the_golden_model(xc6v_run):
    result, work = xc6v_run
    nc = result["netlist_check"]
    assert nc["samples"] == SAMPLES and nc["cycles"] > SAMPLES
    assert nc["mismatches"] == 0, nc["first_mismatch"]
    assert nc["first_mismatch"] is None and nc["latency"] == result["latency"] == 1
    # the netlist is the mapped design: LUTs, carry chains, DSP48E1 (Yosys's models)
    assert {"LUT6", "CARRY4", "DSP48E1", "FDRE"} <= set(nc["cells"])
    assert nc["models"] == ["yosys:xilinx/cells_sim.v"]
    assert nc["wall_s"] >= nc["sim_s"] > 0
    row = row_from_result(result)
    assert (row["netlist_samples"], row["netlist_mismatches"]) == (SAMPLES, 0)


@pytest.mark.synth
def test_a_faulted_netlist_is_reported(xc6v_run, tmp_path, small):
    """The same netlist behind a wrapper that flips the output's LSB whenever it is 0."""
    from tb.bulk.netlists import wrapped

    result, work = xc6v_run
    netlist = (work / "netlist.v").read_text()
    faulty = tmp_path / "netlist.v"
    faulty.write_text(wrapped(netlist, small.meta, top="faulty_top", fault="flip_lsb_at",
                              value=0))
    check, _ = plan_check(SAMPLES, kwargs={"design": "tsfimm", "arch": "oneshot", "n": N,
                                           "t": T}, meta=small.meta, requested=True)
    nc = check_netlist(check, netlist_path=faulty, top="faulty_top", target="xc6v",
                       latency=1)
    assert nc["mismatches"] > 0
    first = nc["first_mismatch"]
    assert first["expected"]["vd"] == 0 and first["got"]["vd"] == 1


# ECP5: Yosys only (the netlist is written before nextpnr, which the check does not need)

def _ecp5_netlist(work, src):
    from synth import tools
    from synth.wrapper import wrap

    design = wrap(src)
    (work / "design.v").write_text(design.verilog)
    (work / "ecp5.ys").write_text(ecp5.yosys_script(design.top))
    tools.run_tool([tools.YOSYS, "-q", "-l", "ecp5_yosys.log", "ecp5.ys"], cwd=work,
                   log_path=work / "ecp5_yosys.stdout", timeout_s=600)
    return design.top


@pytest.mark.synth
@pytest.mark.slow
@pytest.mark.parametrize("design", ["tsfimm", "fuzzypi"])
def test_ecp5_netlist_matches_the_golden_model(tmp_path, monkeypatch, design):
    src = from_generator(design=design, arch="oneshot", n=N, t=T)
    top = _ecp5_netlist(tmp_path, src)
    kw = {"design": design, "arch": "oneshot", "n": N, "t": T}
    check, _ = plan_check(SAMPLES, kwargs=kw, meta=src.meta, requested=True)
    nc = check_netlist(check, netlist_path=tmp_path / "netlist.v", top=top, target="ecp5",
                       latency=int(src.meta["latency"]) + 1)
    assert nc["mismatches"] == 0, nc["first_mismatch"]
    assert nc["samples"] == SAMPLES
    json.dumps(nc)                                  # it goes into python -m synth's JSON
    # every multiplication went to a MULT18X18D, simulated with our model
    assert "MULT18X18D" in nc["cells"] and "hdl_gen/models/MULT18X18D.v" in nc["models"]
    # and the model is what makes the products right: with one whose product is off by one in
    # its lowest bit, wrong
    lying = netlist_check.MODELS_DIR / "MULT18X18D.v"
    text = lying.read_text().replace("product = a_ext * b_ext;", "product = (a_ext * b_ext) ^ 38'd1;")
    assert text != lying.read_text()
    models = tmp_path / "lying"
    models.mkdir()
    (models / "MULT18X18D.v").write_text(text)
    (models / "DP16KD.v").write_text((netlist_check.MODELS_DIR / "DP16KD.v").read_text())
    monkeypatch.setattr(netlist_check, "MODELS_DIR", models)
    nc_bad = check_netlist(check, netlist_path=tmp_path / "netlist.v", top=top, target="ecp5",
                           latency=int(src.meta["latency"]) + 1)
    assert nc_bad["mismatches"] > 0
