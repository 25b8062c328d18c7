# amaranth: UnusedElaboratable=no
"""``--interface axis``: the option, the ports, the tdata layout in the meta data and header."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hdl_gen.axis import AxisWrapper, fifo_depth, tdata_layout
from hdl_gen.generate import build
from hdl_gen.options import option_names

ROOT = Path(__file__).resolve().parent.parent

__all__ = []


def test_layout_whole_bytes_first_port_lowest():
    assert tdata_layout([("a", 9), ("b", 9)]) == [
        {"name": "a", "lsb": 0, "bits": 16, "width": 9},
        {"name": "b", "lsb": 16, "bits": 16, "width": 9}]
    assert [f["bits"] for f in tdata_layout([("y", 8), ("z", 17), ("w", 1)])] == [8, 24, 8]
    with pytest.raises(ValueError, match="at least 1 bit"):
        tdata_layout([("a", 0)])


def test_option_declared_once_and_default_flat():
    assert "interface" in option_names()
    flat = build("tsfimm", "oneshot", n=4, t=2)
    assert flat.verilog == build("tsfimm", "oneshot", n=4, t=2, interface="flat").verilog
    assert "interface" not in flat.meta["parameters"]


@pytest.mark.parametrize("design,ins,outs", [
    ("tsfimm", ["x0", "x1"], ["vd"]),
    ("fuzzypi", ["ysp", "y"], ["r"]),
])
def test_axis_meta_ports_and_layout(design, ins, outs):
    flat = build(design, "pipeline", n=4, t=2)
    g = build(design, "pipeline", n=4, t=2, interface="axis")
    assert g.name == flat.name + "_axis"
    names = [p["name"] for p in g.meta["ports"]]
    assert names == ["aclk", "aresetn", "s_axis_tdata", "s_axis_tvalid", "s_axis_tready",
                     "s_axis_tlast", "m_axis_tdata", "m_axis_tvalid", "m_axis_tready",
                     "m_axis_tlast"]
    ax = g.meta["axis"]
    assert [f["name"] for f in ax["s_axis_tdata"]] == ins
    assert [f["name"] for f in ax["m_axis_tdata"]] == outs
    widths = {p["name"]: p for p in flat.meta["ports"]}
    lsb = 0
    for f in ax["s_axis_tdata"]:
        assert f["lsb"] == lsb and f["bits"] % 8 == 0 and f["bits"] - 8 < f["width"] <= f["bits"]
        assert f["width"] == widths[f["name"]]["width"]
        assert f["format"] == widths[f["name"]]["format"]
        lsb += f["bits"]
    by_name = {p["name"]: p for p in g.meta["ports"]}
    assert by_name["s_axis_tdata"]["width"] == lsb
    assert by_name["m_axis_tdata"]["width"] == sum(f["bits"] for f in ax["m_axis_tdata"])
    assert ax["core_latency"] == flat.meta["latency"]
    assert g.meta["latency"] == flat.meta["latency"] + 1
    assert ax["fifo_depth"] == fifo_depth(flat.meta["latency"]) == flat.meta["latency"] + 2
    assert f"input [{lsb - 1}:0] s_axis_tdata;" in g.verilog
    assert f"// s_axis_tdata: [{ax['s_axis_tdata'][0]['msb']}:0] {ins[0]} " in g.verilog
    assert "aresetn synchronous active low" in g.verilog


@pytest.mark.parametrize("spec, ins, outs", [
    ("sparse_3in", ["x0", "x1", "x2"], ["vd"]),
    ("two_outputs", ["x0", "x1"], ["vd_torque", "vd_brake"]),
])
def test_axis_general_layout(spec, ins, outs):
    """A general system (v2 spec): s_axis_tdata holds x0 .. x{k-1}, x0 lowest, m_axis_tdata
    the outputs, the first lowest, each sign-extended to whole bytes (N = 12: 13 bits in 16);
    the meta data and the header state it; the core is the flat top's."""
    path = str(ROOT / "specs" / f"{spec}.toml")
    flat = build("tsfimm", "pipeline", spec=path)
    g = build("tsfimm", "pipeline", spec=path, interface="axis")
    assert g.name == flat.name + "_axis" and g.meta["parameters"]["interface"] == "axis"
    ax = g.meta["axis"]
    for key, names in (("s_axis_tdata", ins), ("m_axis_tdata", outs)):
        assert [(f["name"], f["lsb"], f["bits"], f["width"], f["format"]) for f in ax[key]] == \
            [(p, 16 * j, 16, 13, "[s13.12]") for j, p in enumerate(names)]
    by_name = {p["name"]: p for p in g.meta["ports"]}
    assert by_name["s_axis_tdata"]["width"] == 16 * len(ins)
    assert by_name["m_axis_tdata"]["width"] == 16 * len(outs)
    assert g.meta["general"] == dict(flat.meta["general"])
    assert ax["core_latency"] == flat.meta["latency"] == g.meta["latency"] - 1
    assert f"// m_axis_tdata: [15:0] {outs[0]} [s13.12] sign-extended" in g.verilog


def test_fifo_follows_any_latency():
    cuts = ("in", "mfm", "om", "wm", "sum", "fp2f", "div", "out")
    g = build("tsfimm", n=4, t=2, stages=cuts, interface="axis")
    assert g.meta["axis"]["core_latency"] == 8 and g.meta["axis"]["fifo_depth"] == 10


def test_wrapper_rejects_bad_cores():
    from hdl_gen.generate import RegisteredUnit
    from hdl_gen.float32 import FDiv

    unit = RegisteredUnit(unit=FDiv())
    with pytest.raises(ValueError, match="no input port 'x0'"):
        AxisWrapper(core=unit, inputs=["x0"], outputs=["q"])
    with pytest.raises(TypeError):
        AxisWrapper(core=object(), inputs=["a"], outputs=["q"])


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_cli_bad_interface_one_line_exit_2(tmp_path):
    proc = _cli("generate", "--design", "tsfimm", "--n", "8", "--t", "4", "--interface", "apb",
                "-o", str(tmp_path))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "invalid choice: 'apb'" in proc.stderr
    proc = _cli("generate", "--design", "fdiv", "--interface", "axis", "-o", str(tmp_path))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "interface axis applies to tsfimm, fuzzypi and fuzzypi3 only" in proc.stderr


def test_cli_generate_axis(tmp_path):
    proc = _cli("generate", "--design", "tsfimm", "--arch", "oneshot", "--n", "4", "--t", "2",
                "--interface", "axis", "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    meta = json.loads((tmp_path / "tsfimm_os_n4_t2_axis.json").read_text())
    assert meta["parameters"]["interface"] == "axis" and meta["latency"] == 2
    assert (tmp_path / "tsfimm_os_n4_t2_axis.core").exists()
