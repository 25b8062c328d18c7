"""The behavioural MULT18X18D model (hdl_gen/models/MULT18X18D.v) refuses what it does not model.

The ECP5 netlist check of ``python -m synth`` simulates every multiplier of a ``synth_ecp5``
netlist with this model (Yosys ships only a blackbox of the primitive), so a model that lies
would make a wrong netlist pass. Its interface against Yosys's blackbox and its products in
every register mode and signedness are checked in tests/test_dsp.py; here, on Icarus: a
parameter it does not model stops the simulation instead of simulating other hardware.
"""

import shutil
import subprocess

import pytest

from synth.netlist_check import MODELS_DIR

__all__ = []

MODEL = MODELS_DIR / "MULT18X18D.v"

needs_icarus = pytest.mark.skipif(shutil.which("iverilog") is None,
                                  reason="needs Icarus Verilog (iverilog)")


def _bench(path, *, params="", vectors="vectors.hex", count=0):
    pins = ",\n".join([f"    .A{i}(a[{i}]), .B{i}(b[{i}])" for i in range(18)]
                      + [f"    .P{i}(p[{i}])" for i in range(36)]
                      + ["    .SIGNEDA(sa), .SIGNEDB(sb), .SOURCEA(srca), .SOURCEB(1'b0)"])
    path.write_text(f"""module tb;
  reg [17:0] a, b;
  reg sa, sb, srca;
  wire [35:0] p;
  reg [37:0] mem [0:{max(count, 1) - 1}];
  integer i, f;
  MULT18X18D {params} dut (
{pins}
  );
  initial begin
    $readmemh("{vectors}", mem);
    f = $fopen("products.txt", "w");
    srca = 1'b0;
    for (i = 0; i < {count}; i = i + 1) begin
      {{sa, sb, a, b}} = mem[i];
      #1 $fdisplay(f, "%h", p);
    end
    srca = 1'b1;
    #1 $fdisplay(f, "%h", p);
    $fclose(f);
    $finish;
  end
endmodule
""")


def _run_icarus(tmp_path, bench):
    sim = tmp_path / "sim.vvp"
    subprocess.run(["iverilog", "-g2012", "-o", str(sim), "-s", "tb", str(MODEL), str(bench)],
                   check=True, capture_output=True, text=True)
    return subprocess.run(["vvp", "-n", str(sim)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)


@needs_icarus
def test_a_mode_not_modelled_stops_the_simulation(tmp_path):
    (tmp_path / "vectors.hex").write_text("0\n")
    bench = tmp_path / "tb.v"
    _bench(bench, params='#(.MULT_BYPASS("ENABLED"))', count=1)
    proc = _run_icarus(tmp_path, bench)
    out = proc.stdout + proc.stderr
    assert "a parameter value that is not modelled" in out, out
    assert not (tmp_path / "products.txt").exists() or \
        (tmp_path / "products.txt").read_text() == ""
