"""The behavioural MULT18X18D model (hdl_gen/models/MULT18X18D.v) against integer products.

The ECP5 netlist check of ``python -m synth`` simulates every multiplier of a ``synth_ecp5``
netlist with this model (Yosys ships only a blackbox of the primitive), so a model that lies
would make a wrong netlist pass. Checked here on Icarus: its interface is the blackbox's (ports
in order, parameters with their defaults), and P = A * B for every signedness pair on corner
and random operands, the expected products computed from Python integers.
"""

import random
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from synth.netlist_check import MODELS_DIR
from synth.tools import yosys_share_dir

__all__ = []

MODEL = MODELS_DIR / "MULT18X18D.v"

needs_icarus = pytest.mark.skipif(shutil.which("iverilog") is None,
                                  reason="needs Icarus Verilog (iverilog)")

#: Operands at the edges of the 18-bit ranges (as 18-bit patterns).
CORNERS = (0, 1, 2, 3, 0x1FFFF, 0x20000, 0x20001, 0x3FFFF, 0x3FFFE, 0x15555, 0x2AAAA, 0x00100)


def _module(text, name):
    m = re.search(rf"^module\s+{name}\s*\((.*?)\);(.*?)^endmodule", text, re.S | re.M)
    assert m, f"no module {name}"
    ports = [p.strip() for p in m.group(1).replace("\n", " ").split(",")]
    params = re.findall(r"^\s*parameter\s+(\w+)\s*=\s*(\"[^\"]*\"|\S+?);", m.group(2), re.M)
    dirs = {}
    for kind, names in re.findall(r"^\s*(input|output)\s+([^;]+);", m.group(2), re.M):
        for n in names.split(","):
            dirs[n.strip()] = kind
    return ports, params, dirs


def test_interface_is_the_blackbox_of_yosys():
    bb = (Path(yosys_share_dir()) / "ecp5" / "cells_bb.v").read_text()
    want = _module(bb, "MULT18X18D")
    got = _module(MODEL.read_text(), "MULT18X18D")
    assert got[0] == want[0]                # every port, in the blackbox's order
    assert got[1] == want[1]                # every parameter with its default
    assert got[2] == want[2]                # the direction of each port
    # A, B, C, SRIA, SRIB, SIGNEDA/B, SOURCEA/B, CLK0-3, CE0-3, RST0-3; SROA, SROB, ROA, ROB,
    # ROC, P, SIGNEDP
    assert len(got[0]) == 5 * 18 + 4 + 12 + 5 * 18 + 36 + 1 == 233


def _signed(value, bits):
    return value - (1 << bits) if value >> (bits - 1) else value


def _expected(sa, sb, a, b):
    x = _signed(a, 18) if sa else a
    y = _signed(b, 18) if sb else b
    return (x * y) & ((1 << 36) - 1)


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
def test_products_match_integer_arithmetic(tmp_path):
    rng = random.Random(2026)
    cases = []
    for sa in (0, 1):
        for sb in (0, 1):
            cases += [(sa, sb, a, b) for a in CORNERS for b in CORNERS]
            cases += [(sa, sb, rng.getrandbits(18), rng.getrandbits(18)) for _ in range(1500)]
    (tmp_path / "vectors.hex").write_text(
        "".join(f"{(sa << 37) | (sb << 36) | (a << 18) | b:010x}\n" for sa, sb, a, b in cases))
    bench = tmp_path / "tb.v"
    _bench(bench, count=len(cases))
    proc = _run_icarus(tmp_path, bench)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = (tmp_path / "products.txt").read_text().split()
    assert len(lines) == len(cases) + 1
    got = [int(x, 16) for x in lines[:-1]]
    want = [_expected(*c) for c in cases]
    bad = [(c, g, w) for c, g, w in zip(cases, got, want) if g != w]
    assert not bad, f"{len(bad)} wrong products, first (sa, sb, a, b), got, want: {bad[0]}"
    # the corners reach both ends of each range
    assert (1 << 34) in want                      # (-2^17) * (-2^17), signed x signed
    assert ((1 << 18) - 1) ** 2 in want           # unsigned maximum squared
    # the shift inputs are not modelled: P is unknown, not a plausible number
    assert set(lines[-1]) == {"x"}, lines[-1]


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
