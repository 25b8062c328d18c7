"""The deep-pipeline generator options: --divider, --fmax/--target, fine --stages (no tools run)."""

import json
import subprocess
import sys

import pytest

from hdl_gen.generate import build
from hdl_gen.options import option_names


def _gen(*args):
    return subprocess.run([sys.executable, "-m", "hdl_gen", "generate", *args],
                          capture_output=True, text=True)


@pytest.mark.parametrize("args,what", [
    (["--arch", "oneshot", "--fmax", "100", "--target", "ecp5"], "fmax needs arch pipeline"),
    (["--arch", "pipeline", "--fmax", "100"], "fmax needs target"),
    (["--arch", "pipeline", "--fmax", "2000", "--target", "ecp5"], "fmax must be"),
    (["--arch", "pipeline", "--target", "ecp5"], "target applies with fmax only"),
    (["--arch", "pipeline", "--fmax", "100", "--target", "ecp5", "--stages", "in,out"],
     "not both"),
    (["--arch", "pipeline", "--stages", "in,d99,out"], "unknown cut 'd99'"),
    (["--arch", "pipeline", "--divider", "fixed", "--stages", "fp2f_a,out"],
     "unknown cut 'fp2f_a'"),
])
def test_bad_options_exit_2_with_one_line(tmp_path, args, what):
    r = _gen("--design", "tsfimm", "--n", "8", "--t", "4", "-o", str(tmp_path), *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and what in lines[0], r.stderr


def test_options_declared_once():
    assert {"divider", "fmax", "target", "stages"} <= set(option_names())


@pytest.mark.parametrize("design", ["tsfimm", "fuzzypi", "fuzzypi3"])
@pytest.mark.parametrize("divider", ["binary32", "fixed"])
def test_fmax_placement_in_meta(design, divider):
    g = build(design, "pipeline", n=8, t=10, divider=divider, fmax=100, target="ecp5")
    pl = g.meta["placement"]
    # Fuzzy-PI: + the IM, 3 with its input register and its output's copy of R (placed for
    # ECP5, docs/deep_pipeline.md); the channel core of fuzzypi3: + its two input registers
    # (docs/channels.md)
    assert g.meta["latency"] == pl["latency"] + {"tsfimm": 0, "fuzzypi": 3, "fuzzypi3": 3}[design]
    assert pl["stages"] == g.meta["stages"]
    assert pl["target"] == "ecp5" and pl["fmax_requested_mhz"] == 100
    assert pl["estimated_slowest_stage_ns"] > 0 and "estimate" in pl["delay_model"]
    assert g.meta["parameters"]["fmax_mhz"] == 100 and g.meta["parameters"]["target"] == "ecp5"
    assert ("_fx_" in g.name) == (divider == "fixed") and "p100ecp5" in g.name
    if design == "fuzzypi":      # the one-channel IM's one-cycle loop (a channel core: none)
        assert pl["estimated_im_loop_ns"] > 0
    json.dumps(g.meta)


def test_defaults_keep_the_paper_meta():
    g = build("tsfimm", "pipeline", n=8, t=4)
    assert g.meta["parameters"]["divider"] == "binary32" and "placement" not in g.meta
    assert build("tsfimm", "pipeline", n=8, t=4, divider="binary32").verilog == g.verilog


def test_fuzzypi_takes_ipm_cuts():
    g = build("fuzzypi", "pipeline", n=8, t=10, stages=("ipm_e", "ipm_m1", "in", "out"))
    assert g.meta["latency"] == 5
    with pytest.raises(ValueError, match="IPM cuts"):
        build("fuzzypi", "pipeline", n=8, t=10, stages=("in", "ipm_e", "out"))


def test_synth_reads_the_options_and_target_is_the_flow():
    from synth.cli import _source, build_parser

    args = build_parser().parse_args(["--target", "ecp5", "--design", "tsfimm", "--arch",
                                      "pipeline", "--fmax", "80", "--divider", "fixed",
                                      "--n", "8", "--t", "4"])
    src = _source(args)
    assert src.meta["placement"]["target"] == "ecp5"
    assert src.meta["parameters"]["divider"] == "fixed"
    args = build_parser().parse_args(["--target", "xc6v", "--design", "tsfimm", "--n", "8",
                                      "--t", "4"])
    assert "placement" not in _source(args).meta


def _reset_registers(verilog):
    """Names of the registers the Verilog clears on ``rst`` (Amaranth's output: the comb block
    that computes a register's next value ends with ``if (rst) ... = 0``), over every module."""
    import re

    out = set()
    for body in re.findall(r"^module (.*?)^endmodule", verilog, re.S | re.M):
        nxt = {tmp: reg for reg, tmp in
               re.findall(r"always @\(posedge clk\)\n *([\\\w$.]+) <= ([\\\w$.]+) ?(?:\[[\d:]+\])?;",
                          body)}
        for block in re.findall(r"always @\* begin\n(.*?)\n  end\n", body, re.S):
            for part in re.findall(r"if \(rst\) begin\n(.*?)\n *end", block, re.S):
                for tmp in re.findall(r"^ *([\\\w$.]+) += ", part, re.M):
                    out.add(nxt.get(tmp, tmp))
    return out


@pytest.mark.parametrize("design", ["tsfimm", "fuzzypi"])
def test_a_placement_for_a_clock_resets_only_its_control_registers(design):
    """With --fmax only the valid strobes, the output register and the loop state (the IM;
    the IPM's previous error by a flag, e_fresh, that stands for E_prev = 0 after a reset)
    reset; the paper's pipeline still resets every register."""
    g = build(design, "pipeline", n=8, t=10, divider="fixed", fmax=100, target="ecp5")
    regs = _reset_registers(g.verilog)
    data = sorted(r for r in regs if not r.endswith("valid"))
    if design == "tsfimm":
        assert data == ["vd"]                              # the output register (cut out)
        # the valid of every stage resets (the last one drives out_valid)
        assert {f"r_{c}_valid" for c in g.meta["stages"][:-2]} | {"out_valid"} <= regs
    else:
        # the loop state: placed for ECP5 the IM's unsaturated sum and its flags, and R
        # registered from them (its input register folds the limits into U, reset-less data
        # beside its valid), the IPM's e(k-1) flag
        assert data == ["e_fresh", "im_over", "im_sat", "im_under", "im_v", "r", "r_out_vd"]
        xc6v = build(design, "pipeline", n=8, t=10, divider="fixed", fmax=100, target="xc6v")
        # placed for xc6v the IM keeps R's two pre-computed differences (its state too)
        assert sorted(r for r in _reset_registers(xc6v.verilog) if not r.endswith("valid")) \
            == ["e_fresh", "r", "r_minus_vmax1", "r_minus_vmin", "r_out_vd"]
    paper = _reset_registers(build(design, "pipeline", n=8, t=10).verilog)
    assert any(r.startswith("r_mfm_") for r in paper)
    assert not any(r.startswith("r_mfm_mu") for r in regs)


@pytest.mark.parametrize("divider", ["fixed", "binary32"])
def test_the_reset_of_the_data_registers_is_a_parameter_of_the_machine(divider):
    """``reset="control"`` on the machine itself (no generator, no global) leaves every data
    register of every block without reset, the dividers' too; ``"all"`` resets them; anything
    else is refused."""
    from amaranth.back import verilog

    from golden.general.convert import load_controller
    from golden.general.plan import make_general_plan
    from hdl_gen.general import GeneralTSFIM

    plan = make_general_plan(load_controller(None, n=8, t=10).system)
    def regs(reset):
        top = GeneralTSFIM(plan=plan, arch="pipeline", divider=divider, reset=reset)
        return _reset_registers(verilog.convert(top, name="t", emit_src=False))

    control, every = regs("control"), regs("all")
    assert sorted(r for r in control if not r.endswith("valid")) == ["vd"]
    # the TS-FIM's own cuts and the divider's (binary32: FDiv's stage registers)
    assert any(r.startswith("r_mfm_") for r in every)
    assert len(every) > len(control) + 10
    with pytest.raises(ValueError, match="reset must be one of"):
        GeneralTSFIM(plan=plan, reset="data")
