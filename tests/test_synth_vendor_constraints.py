"""Clock constraints of the vendor flows: the files that synth.vendor and the scripts write.

ISE and Vivado are not installed here, so the scripts run against stand-ins: for run_ise.sh,
executables named xst, ngdbuild, map, par and trce on PATH that only log their arguments; for
run_vivado.tcl, tclsh with Tcl procedures of the Vivado commands that do the same. What is
checked is what the scripts write (the .ucf, the .xdc) and what they pass to the tools.
"""

import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from hdl_gen.generate import build
from synth import vendor

__all__ = []

ROOT = Path(__file__).resolve().parent.parent
ISE = ROOT / "synth" / "ise" / "run_ise.sh"
VIVADO = ROOT / "synth" / "vivado" / "run_vivado.tcl"


@pytest.fixture(scope="module")
def designs():
    return {"flat": build("tsfimm", "pipeline", n=8, t=4),
            "axis": build("tsfimm", "pipeline", n=8, t=4, interface="axis")}


def test_period_from_fmax_or_the_stated_default():
    assert vendor.period_ns("ise", 125) == 8.0
    assert vendor.period_ns("vivado", 250.0) == 4.0
    assert vendor.period_ns("ise") == 80.0 and vendor.period_ns("vivado") == 20.0
    # the scripts state the same defaults
    assert re.search(r"^PERIOD=\$\{3:-80\}$", ISE.read_text(), re.M)
    assert "[lindex $argv 2] : 20.0}" in VIVADO.read_text()
    for bad in (0, -5, 2000, "fast", True):
        with pytest.raises(ValueError, match=r"fmax must be a number of MHz in \[1, 1000\]"):
            vendor.period_ns("ise", bad)


def test_constraint_names_the_clock_port(designs):
    assert vendor.clock_port(designs["flat"].verilog, designs["flat"].name) == "clk"
    assert vendor.clock_port(designs["axis"].verilog, designs["axis"].name) == "aclk"
    ucf = vendor.constraint("ise", 6.25, "aclk")
    assert 'NET "aclk" TNM_NET = "aclk";' in ucf
    assert 'TIMESPEC "TS_aclk" = PERIOD "aclk" 6.250 ns HIGH 50%;' in ucf
    xdc = vendor.constraint("vivado", 8.0, "clk")
    assert "create_clock -period 8.000 -name clk [get_ports clk]" in xdc
    assert "@" not in ucf + xdc


def test_cli_writes_design_and_constraint(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "synth.vendor", "vivado", "--design", "fuzzypi",
                           "--arch", "pipeline", "--n", "8", "--t", "10", "--interface", "axis",
                           "--fmax", "200", "-o", str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 0, proc.stderr
    xdc = (tmp_path / "fuzzypi_p_n8_t10_axis.xdc").read_text()
    assert "create_clock -period 5.000 -name aclk [get_ports aclk]" in xdc
    v = (tmp_path / "fuzzypi_p_n8_t10_axis.v").read_text()
    assert v == build("fuzzypi", "pipeline", n=8, t=10, interface="axis").verilog
    assert "run_vivado.tcl" in proc.stdout and " 5.000" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "synth.vendor", "ise", "--design", "tsfimm",
                          "--n", "8", "--t", "4", "--fmax", "0", "-o", str(tmp_path)],
                         cwd=ROOT, capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "fmax must be a number of MHz" in bad.stderr


def _stub_tools(bin_dir, log):
    bin_dir.mkdir()
    for tool in ("xst", "ngdbuild", "map", "par", "trce"):
        path = bin_dir / tool
        path.write_text(f'#!/bin/sh\necho "{tool} $*" >> "{log}"\n')
        path.chmod(path.stat().st_mode | stat.S_IEXEC)


@pytest.mark.parametrize("itf,period,clock", [("flat", "6.5", "clk"), ("axis", None, "aclk")])
def test_run_ise_writes_the_ucf_it_passes_to_ngdbuild(tmp_path, designs, itf, period, clock):
    gen = designs[itf]
    src = tmp_path / f"{gen.name}.v"
    src.write_text(gen.verilog)
    log = tmp_path / "tools.log"
    _stub_tools(tmp_path / "bin", log)
    out = tmp_path / "ise"
    args = ["sh", str(ISE), str(src), gen.name] + ([period] if period else ["80"]) + [str(out)]
    env = dict(os.environ, PATH=f"{tmp_path / 'bin'}{os.pathsep}{os.environ['PATH']}")
    env.pop("CLOCK", None)
    proc = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, env=env,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    ucf = (out / f"{gen.name}.ucf").read_text()
    p = period or "80"
    assert f'TIMESPEC "TS_{clock}" = PERIOD "{clock}" {p} ns HIGH 50%;' in ucf
    assert f'NET "{clock}" TNM_NET = "{clock}";' in ucf and "@" not in ucf
    calls = log.read_text()
    assert re.search(rf"^ngdbuild -p xc6vlx240t-ff1156-1 -uc {gen.name}\.ucf ", calls, re.M)
    assert (out / f"{gen.name}.xst").read_text().count(f"-top {gen.name}") == 1


@pytest.mark.skipif(shutil.which("tclsh") is None, reason="needs tclsh")
@pytest.mark.parametrize("itf,clock", [("flat", "clk"), ("axis", "aclk")])
def test_run_vivado_writes_the_xdc_it_reads(tmp_path, designs, itf, clock):
    gen = designs[itf]
    src = tmp_path / f"{gen.name}.v"
    src.write_text(gen.verilog)
    out = tmp_path / "viv"
    stubs = "\n".join(f"proc {c} {{args}} {{ puts \"CALL {c} $args\" }}" for c in (
        "read_verilog", "read_xdc", "synth_design", "report_utilization", "opt_design",
        "place_design", "route_design", "report_timing_summary"))
    script = (f"{stubs}\nproc get_timing_paths {{args}} {{ return p }}\n"
              "proc get_property {args} { return 0.250 }\n"
              f"set argv [list {src} {gen.name} 4.0 xc7a35tcpg236-1 {out}]\n"
              f"source {VIVADO}\n")
    env = dict(os.environ)
    env.pop("CLOCK", None)
    proc = subprocess.run(["tclsh"], input=script, capture_output=True, text=True, env=env,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    xdc = (out / "timing.xdc").read_text()
    assert f"create_clock -period 4.0 -name {clock} [get_ports {clock}]" in xdc
    assert f"CALL read_xdc {out / 'timing.xdc'}" in proc.stdout
    assert f"CALL synth_design -top {gen.name} -part xc7a35tcpg236-1" in proc.stdout
    assert "period 4.000 ns, WNS 0.250 ns, Fmax 266.67 MHz" in proc.stdout
