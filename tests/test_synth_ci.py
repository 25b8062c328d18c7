"""CI synthesis check (marker ``synth``): real Yosys runs, compared with stored baselines.

Select with ``pytest -m synth``. N = 4, T = 2 is the smallest configuration the generator accepts
and still has the whole datapath (membership functions, 49 rule multipliers, adder trees,
binary32 divider); the TS-FIMM in both variants and the one-shot Fuzzy-PI are checked against
their baselines in synth/baselines/ (about 25, 55 and 30 s of Yosys on two loaded cores). CI's
subset runs the pipelined TS-FIMM, whose flow is the others'; the one-shot TS-FIMM and the
Fuzzy-PI are marked slow (``make test-slow``).
"""

import json
import subprocess
import sys

import pytest

from synth.baseline import check_result, load
from synth.cli import build_parser, run_one

__all__ = []

pytestmark = pytest.mark.synth

CI_CONFIGS = [pytest.param("tsfimm", "oneshot", marks=pytest.mark.slow), ("tsfimm", "pipeline"),
              pytest.param("fuzzypi", "oneshot", marks=pytest.mark.slow)]
CI_N, CI_T = 4, 2

REGS = """module regs(clk, rst, a, b, s, p);
  input clk; input rst;
  input [7:0] a; input [7:0] b;
  output reg [8:0] s;
  output reg signed [31:0] p;
  reg [7:0] ar, br;
  always @(posedge clk) begin ar <= a; br <= b; s <= ar + br; end
  always @(posedge clk) p <= $signed({a, a}) * $signed({b, b});
endmodule
"""


def test_cli_counts_flip_flops_luts_and_dsps(tmp_path):
    v = tmp_path / "regs.v"
    v.write_text(REGS)
    out = subprocess.run([sys.executable, "-m", "synth", "--target", "xc6v", "--verilog",
                          str(v), "--top", "regs", "--json", "--workdir", str(tmp_path / "w")],
                         capture_output=True, text=True, check=True)
    r = json.loads(out.stdout)
    assert r["NR"] >= 8 + 8 + 9             # ar, br, s (p may fold into the DSP48E1)
    assert r["NMULT"] == 1                  # 16 x 16 signed fits one 25 x 18 DSP48E1
    assert r["CARRY4"] >= 2                 # the 8-bit adder
    assert r["NLUT"] > 0
    assert r["v6_estimate"]["unmodelled"] == []
    assert r["v6_estimate_mhz"] > 0 and "ESTIMATE" in r["v6_estimate"]["label"]
    assert r["tool_versions"]["yosys"].startswith("Yosys ")


@pytest.mark.parametrize("design, arch", CI_CONFIGS)
def test_ci_configuration_matches_its_baseline(tmp_path, design, arch):
    args = build_parser().parse_args([
        "--target", "xc6v", "--design", design, "--arch", arch, "--n", str(CI_N),
        "--t", str(CI_T), "--workdir", str(tmp_path / "w"), "--timeout", "600",
        # the netlist check of N = 4, T = 2 is tests/test_synth_netlist.py's
        "--netlist-check", "0"])
    result = run_one(args)
    assert result["v6_estimate"]["unmodelled"] == []
    assert result["rtl_mul"] == result["rules"] == 49
    baseline = load(f"{design}_{arch}_n{CI_N}_t{CI_T}_xc6v.json")
    assert set(baseline["metrics"]) == {"NR", "NLUT", "NMULT", "CARRY4", "v6_estimate_mhz"}
    report = check_result(result)
    assert report["ok"], report["text"]
