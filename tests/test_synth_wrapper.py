"""Timing wrapper: registers on the inputs (and outputs), checked in Icarus."""

import shutil
import subprocess

import pytest

from synth.source import Source, from_file, parse_ports
from synth.wrapper import wrap, wrapper_ff

__all__ = []

COMB = """module comb(clk, rst, a, b, y);
  input clk;
  input rst;
  input [3:0] a;
  input signed [3:0] b;
  output [4:0] y;
  assign y = a + b;
endmodule
"""

TB = """module tb;
  reg clk = 0, rst = 0;
  reg [3:0] a = 0;
  reg signed [3:0] b = 0;
  wire [4:0] y;
  integer i;
  comb_timing dut(.clk(clk), .rst(rst), .a(a), .b(b), .y(y));
  initial begin
    for (i = 0; i < 6; i = i + 1) begin
      a = i + 1; b = 2 * i;
      #1 clk = 1; #1 clk = 0;
      $display("%0d %0d", i, y);
    end
    $finish;
  end
endmodule
"""


def test_ports_parsed():
    ports = parse_ports(COMB, "comb")
    assert [(p.name, p.direction, p.width, p.signed) for p in ports] == [
        ("clk", "input", 1, False), ("rst", "input", 1, False), ("a", "input", 4, False),
        ("b", "input", 4, True), ("y", "output", 5, False)]


def test_wrapper_ff_count():
    src = Source(top="comb", verilog=COMB)
    assert wrapper_ff(src) == 1 + 4 + 4
    assert wrapper_ff(src, outputs=True) == 1 + 4 + 4 + 5
    assert wrap(src).meta["timing_wrapper"]["ff"] == 9


def test_wrapper_needs_a_clock():
    with pytest.raises(ValueError, match="'clock'|clock"):
        wrap(Source(top="comb", verilog=COMB), clock="clock")


def test_from_file_checks_top(tmp_path):
    p = tmp_path / "c.v"
    p.write_text(COMB)
    assert from_file(str(p), top="comb").top == "comb"
    with pytest.raises(ValueError, match="not defined"):
        from_file(str(p), top="other")
    with pytest.raises(ValueError, match="identifier"):
        from_file(str(p), top="1bad")


@pytest.mark.skipif(shutil.which("iverilog") is None, reason="needs iverilog")
def test_wrapped_design_delays_by_two_registers(tmp_path):
    w = wrap(Source(top="comb", verilog=COMB), outputs=True)
    (tmp_path / "w.v").write_text(w.verilog)
    (tmp_path / "tb.v").write_text(TB)
    subprocess.run(["iverilog", "-o", str(tmp_path / "sim"), str(tmp_path / "w.v"),
                    str(tmp_path / "tb.v")], check=True)
    out = subprocess.run(["vvp", str(tmp_path / "sim")], check=True, capture_output=True,
                         text=True).stdout.split("\n")
    got = dict(ln.split() for ln in out if ln.strip())
    assert got["0"] == "x"          # nothing has reached the output register yet
    # input register then output register: y after edge i is a + b presented before edge i-1
    for i in range(1, 6):
        a, b = i, 2 * (i - 1)
        assert int(got[str(i)]) == (a + b) % 32
