"""Vendor flows (not run here): the files they reference exist and the scripts parse."""

import os
import re
import shutil
import subprocess

import pytest

__all__ = []

SYNTH = os.path.join(os.path.dirname(__file__), "..", "synth")
ISE = os.path.join(SYNTH, "ise", "run_ise.sh")
VIVADO = os.path.join(SYNTH, "vivado", "run_vivado.tcl")


def _read(p):
    with open(p) as f:
        return f.read()


def test_ise_references_exist_and_target_the_papers_part():
    text = _read(ISE)
    refs = re.findall(r'\$SCRIPT_DIR/([\w.]+)', text)
    assert refs, "the ISE script references no template"
    for r in refs:
        assert os.path.isfile(os.path.join(SYNTH, "ise", r)), r
    assert "PART=xc6vlx240t-ff1156-1" in text   # device-package-speed, as in Xilinx MIG scripts
    for tool in ("xst", "ngdbuild", "map", "par", "trce"):
        assert re.search(rf"^{tool} ", text, re.M), tool
    ucf = _read(os.path.join(SYNTH, "ise", "timing.ucf"))
    assert "@PERIOD@" in ucf and "TIMESPEC" in ucf


def test_ise_script_is_valid_sh():
    subprocess.run(["sh", "-n", ISE], check=True)


def test_vivado_references_exist():
    text = _read(VIVADO)
    refs = re.findall(r"\[file join \$script_dir ([\w.]+)\]", text)
    assert refs, "the Vivado script references no file"
    for r in refs:
        assert os.path.isfile(os.path.join(SYNTH, "vivado", r)), r
    assert "xc7vx485t" in text
    for cmd in ("synth_design", "place_design", "route_design", "report_timing_summary"):
        assert cmd in text
    assert "@PERIOD@" in _read(os.path.join(SYNTH, "vivado", "timing.xdc"))


@pytest.mark.skipif(shutil.which("tclsh") is None, reason="needs tclsh")
def test_vivado_script_is_complete_tcl():
    out = subprocess.run(["tclsh"], input=f"puts [info complete {{{_read(VIVADO)}}}]\n",
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "1"
