"""Command line of python -m synth: argument errors, before any tool runs."""

import subprocess
import sys

import pytest

from synth.source import from_generator

__all__ = []


def _run(*args):
    return subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True)


@pytest.mark.parametrize("args, message", [
    (["--n", "3", "--t", "4"], "n must be in [4, 20], not 3"),
    (["--n", "21", "--t", "4"], "n must be in [4, 20], not 21"),
    (["--n", "8", "--t", "1"], "t must be in [2, 12], not 1"),
    (["--n", "8", "--t", "13"], "t must be in [2, 12], not 13"),
])
def test_out_of_range_parameters(args, message):
    p = _run("--target", "xc6v", "--design", "tsfimm", "--arch", "oneshot", *args)
    assert p.returncode == 2
    assert message in p.stderr


def test_missing_parameters_are_named():
    p = _run("--target", "xc6v", "--design", "tsfimm", "--arch", "oneshot", "--n", "8")
    assert p.returncode != 0 and "--t" in p.stderr


def test_unknown_top_module(tmp_path):
    v = tmp_path / "a.v"
    v.write_text("module a(clk); input clk; endmodule\n")
    p = _run("--target", "ecp5", "--verilog", str(v), "--top", "b")
    assert p.returncode == 2 and "'b' is not defined" in p.stderr


def test_bad_design_and_type():
    with pytest.raises(ValueError, match="design must be one of"):
        from_generator(design="tsfim", arch="oneshot", n=8, t=4)
    with pytest.raises(ValueError, match="arch must be one of"):
        from_generator(design="tsfimm", arch="os", n=8, t=4)
    with pytest.raises(TypeError, match="n must be an int"):
        from_generator(design="tsfimm", arch="oneshot", n=8.0, t=4)
