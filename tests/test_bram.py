"""The registered state memory (hdl_gen.bram) and the DP16KD simulation model
(hdl_gen/models/DP16KD.v), on Icarus.

- The primitive form (DP16KD tiles with the output register, as the generator writes it for
  ECP5 block RAM) against the inferred form (an Amaranth memory and a register), every cycle,
  for the three configurations a channel core uses (18 bits x 1,024, 9 x 2,048, 4 x 4,096).
- The model against the primitive's documented behaviour (Lattice FPGA-TN-02204): one edge
  from the address to DO without the output register, two with it; the byte lanes of an
  18-bit write; the old word for a read of the word the other port writes at the same edge;
  a chip-select other than CSDECODE ignores the port; an unmodelled parameter stops the
  simulation.
"""

import shutil
import subprocess

import numpy as np
import pytest
from amaranth.back import verilog

from hdl_gen.bram import DP16KD_CONFIGS, RegisteredRAM, dp16kd_config
from hdl_gen.dsp import model_text, primitives, sim_models

pytestmark = pytest.mark.skipif(shutil.which("iverilog") is None, reason="needs Icarus")


def _run(tmp_path, text, top="tb"):
    src = tmp_path / "all.v"
    src.write_text(text)
    subprocess.run(["iverilog", "-g2012", "-s", top, "-o", str(tmp_path / "sim"), str(src)],
                   check=True, capture_output=True, text=True)
    return subprocess.run(["vvp", "-n", str(tmp_path / "sim")], capture_output=True,
                          text=True, timeout=300)


_COMPARE_TB = """
module tb;
  reg clk = 0, rst = 0, w_en = 0;
  reg [{a}:0] w_addr = 0, r_addr = 0;
  reg [{w}:0] w_data = 0;
  wire [{w}:0] d_prim, d_inf;
  ram_prim p(.clk(clk), .rst(rst), .w_addr(w_addr), .w_data(w_data), .w_en(w_en),
             .r_addr(r_addr), .r_data(d_prim));
  ram_inf i(.clk(clk), .rst(rst), .w_addr(w_addr), .w_data(w_data), .w_en(w_en),
            .r_addr(r_addr), .r_data(d_inf));
  integer k, bad = 0, checked = 0;
  integer fd, code, wa, wd, we, ra;
  always #5 clk = ~clk;
  initial begin
    fd = $fopen("{stim}", "r");
    for (k = 0; k < {n}; k = k + 1) begin
      @(negedge clk);
      if (k > 2) begin
        checked = checked + 1;
        if (d_prim !== d_inf) bad = bad + 1;
      end
      code = $fscanf(fd, "%d %d %d %d\\n", wa, wd, we, ra);
      w_addr = wa; w_data = wd; w_en = we; r_addr = ra;
    end
    $display("checked %0d mismatches %0d", checked, bad);
    $finish;
  end
endmodule
"""


@pytest.mark.parametrize("depth", [1024, 2048, 4096])
def test_primitive_equals_the_inferred_memory(tmp_path, depth):
    width = 25
    w, _ = dp16kd_config(depth)
    prim = RegisteredRAM(width=width, depth=depth, style="bram", target="ecp5")
    assert prim.primitives == -(-width // w)
    with primitives():
        text = verilog.convert(prim, name="ram_prim", emit_src=False)
    assert text.count("DP16KD #(") == prim.primitives and "\"OUTREG\"" in text
    assert sim_models(text) == ("DP16KD.v",)
    inferred = RegisteredRAM(width=width, depth=depth, style="bram", target=None)
    assert inferred.primitives == 0
    text += verilog.convert(inferred, name="ram_inf", emit_src=False)
    rng = np.random.default_rng(depth)
    n = 6000
    # a few addresses (many collisions of a read with a write) and the whole range
    near = rng.integers(0, 8, (n, 2))
    far = rng.integers(0, depth, (n, 2))
    addr = np.where(rng.random((n, 1)) < 0.5, near, far)
    data = rng.integers(0, 1 << width, n)
    we = (rng.random(n) < 0.6).astype(int)
    stim = tmp_path / "stim.txt"
    stim.write_text("".join(f"{a} {d} {e} {r}\n" for (a, r), d, e in zip(addr, data, we)))
    tb = _COMPARE_TB.format(a=(depth - 1).bit_length() - 1, w=width - 1, n=n, stim=stim)
    out = _run(tmp_path, tb + text + model_text("DP16KD.v"))
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"checked {n - 3} mismatches 0" in out.stdout, out.stdout


def _pins(port, **kw):
    """Connections of one DP16KD port: 18 data bits, 14 address bits, the controls."""
    p = port
    conns = [f".DI{p}{i}(di{p.lower()}[{i}])" for i in range(18)]
    conns += [f".AD{p}{i}(ad{p.lower()}[{i}])" for i in range(14)]
    conns += [f".DO{p}{i}(do{p.lower()}[{i}])" for i in range(18)]
    conns += [f".{n}{p}({kw.get(n, v)})" for n, v in (("CE", "1'b1"), ("OCE", "1'b1"),
                                                      ("CLK", "clk"), ("WE", f"we{p.lower()}"),
                                                      ("RST", "1'b0"))]
    conns += [f".CS{p}{i}(cs{p.lower()}[{i}])" for i in range(3)]
    return ", ".join(conns)


_MODEL_TB = """
module tb;
  reg clk = 0; always #5 clk = ~clk;
  reg [17:0] dia = 0, dib = 0; reg [13:0] ada = 0, adb = 0; reg wea = 0, web = 0;
  reg [2:0] csa = 0, csb = 0;
  wire [17:0] doa, dob, dob_nr;
  DP16KD #(.DATA_WIDTH_A(18), .DATA_WIDTH_B(18), .REGMODE_B("OUTREG")) u({a}, {b});
  DP16KD #(.DATA_WIDTH_A(18), .DATA_WIDTH_B(18)) v({a_nr}, {b_nr});
  task step; begin @(posedge clk); #1; end endtask
  initial begin
    // word 3 <- 12345 (both byte lanes), then read it
    ada = 3 << 4 | 3; dia = 18'h12345; wea = 1; step; wea = 0;
    adb = 3 << 4; step;
    $display("noreg1 %h outreg1 %h", dob_nr, dob);
    step;
    $display("noreg2 %h outreg2 %h", dob_nr, dob);
    // the upper lane only (AD1 = 1, AD0 = 0)
    ada = 3 << 4 | 2; dia = 18'h3ffff; wea = 1; step; wea = 0; step; step;
    $display("lanes %h", dob);
    // a read of the word written at the same edge: the old word
    ada = 5 << 4 | 3; dia = 18'h00aaa; wea = 1; step; wea = 0;
    adb = 5 << 4; ada = 5 << 4 | 3; dia = 18'h00bbb; wea = 1; step; wea = 0; step;
    $display("collision %h", dob);
    step; step;
    $display("after %h", dob);
    // a chip select other than CSDECODE: the write is ignored
    csa = 3'b001; ada = 7 << 4 | 3; dia = 18'h01111; wea = 1; step; wea = 0; csa = 0;
    adb = 7 << 4; step; step;
    $display("deselected %h", dob);
    $finish;
  end
endmodule
"""


def test_dp16kd_model_follows_the_primitive(tmp_path):
    a = _pins("A")
    b = _pins("B")
    a_nr = a.replace("do" + "a[", "doa_nr[")
    b_nr = b.replace("dob[", "dob_nr[")
    tb = _MODEL_TB.format(a=a, b=b, a_nr=a_nr, b_nr=b_nr).replace(
        "wire [17:0] doa, dob, dob_nr;", "wire [17:0] doa, doa_nr, dob, dob_nr;")
    out = _run(tmp_path, tb + model_text("DP16KD.v"))
    assert out.returncode == 0, out.stdout + out.stderr
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines() if " " in line
                 and not line.startswith("VCD"))
    # one edge to DO without the output register, two with it
    assert lines["noreg1"] == "12345 outreg1 00000"
    assert lines["noreg2"] == "12345 outreg2 12345"
    # 18'h12345 with bits 17..9 replaced by ones: 3fe00 | 0x145
    assert lines["lanes"] == f"{(0x3fe00 | (0x12345 & 0x1ff)):05x}"
    assert lines["collision"] == "00aaa" and lines["after"] == "00bbb"
    assert lines["deselected"] == "00000"


def test_dp16kd_model_refuses_what_it_does_not_model(tmp_path):
    a, b = _pins("A"), _pins("B")
    tb = ("module tb;\n  reg clk = 0; reg [17:0] dia = 0, dib = 0; reg [13:0] ada = 0, adb = 0;\n"
          "  reg wea = 0, web = 0; reg [2:0] csa = 0, csb = 0; wire [17:0] doa, dob;\n"
          f"  DP16KD #(.DATA_WIDTH_A(18), .DATA_WIDTH_B(9)) u({a}, {b});\n"
          "  initial #1 $finish;\nendmodule\n")
    out = _run(tmp_path, tb + model_text("DP16KD.v"))
    assert "DP16KD model: the two ports must have one width" in out.stdout + out.stderr


def test_configurations():
    assert [dp16kd_config(d)[0] for d in (2, 1024, 1025, 2048, 4096, 8192, 16384)] == \
        [18, 18, 9, 9, 4, 2, 1]
    assert DP16KD_CONFIGS[0] == (18, 1024)
    with pytest.raises(ValueError, match="depth"):
        dp16kd_config(16385)
    with pytest.raises(ValueError, match="style"):
        RegisteredRAM(width=4, depth=8, style="flash")


@pytest.mark.parametrize("depth", [16, 40, 64])
def test_lutram_banks_read_the_old_word_two_edges_later(depth):
    """LUT RAM of more than 16 words is built as banks of 16 (each read without a clock and
    registered, then the chosen bank's word registered): the same cycles as one memory,
    ``r_data`` = the word at ``r_addr`` as it was before the edge that sampled the address
    (a write of that word at the same edge is not seen), every cycle against a model, with
    reads and writes of one address at one edge forced often."""
    from amaranth.sim import Simulator

    ram = RegisteredRAM(width=7, depth=depth, style="lutram")
    rng = np.random.default_rng(depth)
    n = 3000
    w_addr = rng.integers(0, depth, n)
    r_addr = np.where(rng.random(n) < 0.3, w_addr, rng.integers(0, depth, n))
    w_data = rng.integers(0, 128, n)
    w_en = rng.random(n) < 0.6
    mem = [0] * depth
    expect = []                      # r_data in cycle k + 2 for the address of cycle k
    for k in range(n):
        expect.append(mem[r_addr[k]])
        if w_en[k]:
            mem[w_addr[k]] = int(w_data[k])
    got = []

    async def bench(ctx):
        for k in range(n):
            ctx.set(ram.w_addr, int(w_addr[k]))
            ctx.set(ram.w_data, int(w_data[k]))
            ctx.set(ram.w_en, int(w_en[k]))
            ctx.set(ram.r_addr, int(r_addr[k]))
            got.append(ctx.get(ram.r_data))
            await ctx.tick()

    sim = Simulator(ram)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert got[2:] == expect[:-2]
    assert len(set(expect)) > 50
