"""The bulk harness on ``--design fuzzypi --channels C``: channel-tagged streams (random
orders with back-to-back repeats, round-robin, gaps, resets in mid-stream, samples the top must
ignore) checked on every cycle against ``golden.fuzzypi.run_channels``; a netlist without the
bypasses is caught."""

import subprocess
import sys

import numpy as np
import pytest

from tb.bulk.__main__ import build_parser, run
from tb.bulk.stimulus import RESET_CYCLES, chunks
from tb.bulk.verilated import Port
from tb.launch import REPO_ROOT

__all__ = []


def _check(argv):
    args = build_parser().parse_args(argv)
    return run(args, log=lambda msg: None)


def test_channel_stream_has_every_case():
    """The stimulus of a channel top: every order kind, resets in mid-stream with the clearing
    after them (samples presented there are marked as not taken), channel numbers >= C."""
    C, L = 5, 6
    inputs = (Port("in_ch", 3, False), Port("ysp", 17, True), Port("y", 17, True))
    parts = list(chunks(inputs=inputs, samples=6000, latency=L, kind="random",
                        design="fuzzypi", seed=3, gaps=True, channels=C))
    resets = [i for i, p in enumerate(parts) if p.rst.any()]
    assert len(resets) == 3                      # at the start, a third, two thirds
    for i in resets:
        assert parts[i].rst.all() and parts[i].cycles == RESET_CYCLES
        clear = parts[i + 1]
        assert clear.cycles == C and clear.blocked.all() and clear.valid.any()
        assert not clear.taken.any()
    # the mid-stream resets come right after samples (in flight when the reset comes)
    assert all(parts[i - 1].valid[-1] for i in resets[1:])
    body = [p for p in parts if not p.rst.any() and (p.blocked is None or not p.blocked.all())]
    ch = np.concatenate([p.inputs["in_ch"] for p in body])
    valid = np.concatenate([p.valid for p in body]).astype(bool)
    taken = np.concatenate([p.taken for p in body])
    assert ((ch >= C) == (valid & ~taken))[valid].all()      # only the absent channels
    assert 0.003 < np.mean(ch[valid] >= C) < 0.03
    t = ch[taken]
    same = np.count_nonzero(t[1:] == t[:-1])
    assert same > len(t) // 10                    # back-to-back repeats
    rr = np.count_nonzero(t[1:] == (t[:-1] + 1) % C)
    assert rr > len(t) // 8                       # round-robin runs
    assert set(t.tolist()) == set(range(C))
    assert np.count_nonzero(~valid) > len(valid) // 10     # gaps


@pytest.mark.parametrize("C,arch,n,t", [(3, "pipeline", 8, 4), (64, "oneshot", 16, 10)])
def test_channels_random_with_gaps(C, arch, n, t):
    record, first = _check(["--design", "fuzzypi", "--arch", arch, "--n", str(n), "--t", str(t),
                            "--channels", str(C), "--samples", "60000", "--gaps",
                            "--seed", "7"])
    assert record["samples"] > 55000
    assert record["cycles"] > record["samples"]
    assert record["mismatches"] == 0, first[0].describe()


def test_channels_without_forwarding_are_caught(tmp_path):
    """The same machine without its two bypasses, given as a netlist: the harness reports
    mismatches (a channel following itself reads a stale E_prev and R_prev)."""
    from amaranth.back import verilog

    from golden.general.convert import controller_system_plan
    from golden import paper_controller
    from hdl_gen.channels import ChannelFuzzyPI

    plan = controller_system_plan(paper_controller(n=8, t=4))
    dut = ChannelFuzzyPI(plan=plan, channels=3, arch="pipeline", forwarding=False)
    path = tmp_path / "no_bypass.v"
    path.write_text(verilog.convert(dut, name="no_bypass", emit_src=False))
    record, first = _check(["--design", "fuzzypi", "--arch", "pipeline", "--n", "8", "--t",
                            "4", "--channels", "3", "--samples", "20000", "--verilog",
                            str(path), "--top", "no_bypass", "--latency", str(dut.latency)])
    assert record["mismatches"] > 100
    m = record["first_mismatch"]
    assert m["expected"]["out_valid"] == m["got"]["out_valid"] == 1
    assert m["expected"]["r"] != m["got"]["r"]


@pytest.mark.parametrize("argv,needle", [
    (["--channels", "0"], "argument --channels: must be an integer in 1..4096"),
    (["--channels", "5000"], "argument --channels: must be an integer in 1..4096"),
    (["--channels", "two"], "argument --channels: must be an integer in 1..4096"),
])
def test_cli_bad_channels(argv, needle):
    proc = subprocess.run([sys.executable, "-m", "tb.bulk", "--design", "fuzzypi", "--n", "8",
                           "--t", "4", *argv], capture_output=True, text=True, cwd=REPO_ROOT,
                          timeout=120)
    assert proc.returncode == 2
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr


def test_cli_channels_of_another_design():
    proc = subprocess.run([sys.executable, "-m", "tb.bulk", "--design", "fuzzypi3", "--n", "8",
                           "--t", "4", "--channels", "4"], capture_output=True, text=True,
                          cwd=REPO_ROOT, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "channels" in proc.stderr
    assert "fuzzypi3" in proc.stderr


# -- per-channel constants ([[fuzzypi.channels]], docs/fuzzypi.md "Per-channel constants") ----

@pytest.mark.parametrize("arch", ["pipeline", "oneshot"])
def test_channel_limits_table_random_with_gaps(arch):
    """Four channels with their own vmin, vmax (specs/pi_channels.toml; the count from its
    entries): channel-tagged random streams with back-to-back repeats, bit-exact against
    run_channels with one plan per channel (tests/test_hdl_channel_constants.py shows such
    streams reach every channel's own limits)."""
    record, first = _check(["--design", "fuzzypi", "--arch", arch, "--spec",
                            str(REPO_ROOT / "specs" / "pi_channels.toml"), "--samples", "60000",
                            "--gaps", "--seed", "9"])
    assert record["samples"] > 55000
    assert record["mismatches"] == 0, first[0].describe()


@pytest.mark.parametrize("arch", ["pipeline", "oneshot"])
def test_fuzzypi3_channels_3_random(arch):
    """The three joints on one core (the robot's torque limits in its table)."""
    record, first = _check(["--design", "fuzzypi3", "--channels", "3", "--arch", arch,
                            "--n", "16", "--t", "10", "--samples", "40000", "--gaps",
                            "--seed", "4"])
    assert record["samples"] > 35000
    assert record["mismatches"] == 0, first[0].describe()


def _check_netlist(tmp_path, dut, spec, name, samples=20000):
    """The bulk harness on ``dut`` (a hand-built ChannelFuzzyPI, as a Verilog netlist) against
    the golden model of ``spec``'s own channel plans: ``(record, first)`` of :func:`_check`."""
    from amaranth.back import verilog

    path = tmp_path / f"{name}.v"
    path.write_text(verilog.convert(dut, name=name, emit_src=False))
    return _check(["--design", "fuzzypi", "--arch", dut.arch, "--spec", str(spec),
                   "--samples", str(samples), "--verilog", str(path), "--top", name,
                   "--latency", str(dut.latency)])


def test_a_wrong_limits_table_is_caught(tmp_path):
    """The same machine with the channels' plans rotated by one (each channel clamps to its
    neighbour's limits), given as a netlist: the harness reports mismatches on r."""
    from golden.general.plan import make_channel_plans
    from golden.general.spec_toml import load_system
    from hdl_gen.channels import ChannelFuzzyPI

    spec = REPO_ROOT / "specs" / "pi_channels.toml"
    plans = make_channel_plans(load_system(spec))
    dut = ChannelFuzzyPI(plan=plans[1:] + plans[:1], channels=4, arch="pipeline",
                         divider="fixed")
    record, first = _check_netlist(tmp_path, dut, spec, "rotated")
    assert record["mismatches"] > 100
    assert record["first_mismatch"]["expected"]["r"] != record["first_mismatch"]["got"]["r"]


@pytest.mark.parametrize("arch, placed", [("pipeline", ()), ("oneshot", ()),
                                         ("pipeline", ("--fmax", "150", "--target", "ecp5",
                                                       "--divider", "fixed"))])
def test_channel_gains_random_with_gaps(arch, placed):
    """Five channels with their own kp, ki, ymax, vmin, vmax (specs/pi_channel_gains.toml:
    three distinct kp, three distinct ki): channel-tagged random streams with gaps and
    back-to-back repeats, bit-exact against run_channels with one plan per channel."""
    record, first = _check(["--design", "fuzzypi", "--arch", arch, "--spec",
                            str(REPO_ROOT / "specs" / "pi_channel_gains.toml"), "--samples",
                            "60000", "--gaps", "--seed", "9", *placed])
    assert record["samples"] > 55000
    assert record["mismatches"] == 0, first[0].describe()


@pytest.mark.parametrize("gain", ["kp", "ki"])
def test_a_wrong_gain_is_caught(tmp_path, gain):
    """The same machine with channel 1's kp (or ki) replaced by channel 2's (channel 3's), as
    a netlist: the harness reports mismatches on r."""
    import dataclasses

    from golden.general.plan import make_channel_plans
    from golden.general.spec_toml import load_system
    from hdl_gen.channels import ChannelFuzzyPI

    spec = REPO_ROOT / "specs" / "pi_channel_gains.toml"
    plans = list(make_channel_plans(load_system(spec)))
    x, other = ("x0", 2) if gain == "kp" else ("x1", 3)
    ipm = dataclasses.replace(plans[1].ipm, **{f"{x}_gain": getattr(plans[other].ipm, f"{x}_gain"),
                                               f"{gain}_q": getattr(plans[other].ipm, f"{gain}_q")})
    plans[1] = dataclasses.replace(plans[1], ipm=ipm)
    dut = ChannelFuzzyPI(plan=plans, channels=5, arch="pipeline", divider="fixed")
    record, first = _check_netlist(tmp_path, dut, spec, "wrong_gain")
    assert record["mismatches"] > 100
    # only channel 1 computes otherwise
    assert record["first_mismatch"]["expected"]["out_ch"] == 1, record["first_mismatch"]


# -- the cocotb bench of `make sim` on a channel top (tb/fuzzypi/cocotb_channels.py) ---------

def test_make_sim_on_a_channel_top():
    """python -m tb.simulate (make sim ... CHANNELS=C) runs the channel bench: three cocotb
    tests, every cycle equal to run_channels with the spec's per-channel limits."""
    proc = subprocess.run([sys.executable, "-m", "tb.simulate", "--design", "fuzzypi", "--spec",
                           "specs/pi_channels.toml", "--arch", "pipeline", "--random", "3000",
                           "--short", "400"], capture_output=True, text=True, cwd=REPO_ROOT,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert "3 cocotb tests passed" in proc.stdout and " 0 mismatches" in proc.stdout


def test_channel_bench_catches_a_wrong_table(tmp_path):
    """The same bench on the netlist with the channels' limits rotated by one (the meta data
    of the true top): its tests fail."""
    from amaranth.back import verilog

    from golden.general.plan import make_channel_plans
    from golden.general.spec_toml import load_system
    from hdl_gen.channels import ChannelFuzzyPI
    from hdl_gen.generate import build as hdl_build
    from tb.launch import Design, build, run

    spec = REPO_ROOT / "specs" / "pi_channels.toml"
    gen = hdl_build("fuzzypi", arch="oneshot", spec=str(spec))
    plans = make_channel_plans(load_system(spec))
    dut = ChannelFuzzyPI(plan=plans[1:] + plans[:1], channels=4, arch="oneshot",
                         divider="fixed")
    text = verilog.convert(dut, name=gen.name, emit_src=False)
    handle = build(Design(name=gen.name, verilog=text, meta=gen.meta), sim="verilator",
                   build_dir=tmp_path / "rotated")
    result = run(handle, test_module="tb.fuzzypi.cocotb_channels", quiet=True, check=False,
                 env={"TB_RANDOM": 2000, "TB_SHORT": 300, "TB_SEED": 3})
    assert len(result.tests) == 3
    assert set(result.failed) >= {"random_channels"}, result.failed
    assert result.total("mismatches") > 100


# -- a channel top behind registered inputs (the netlist check's timing wrapper) -------------

def test_input_delay_of_a_wrapped_channel_top(tmp_path):
    """The channel top inside synth.wrapper's registers (every input, rst too, one cycle late):
    with input_delay=1 the harness expects in_ready, and the results still leaving the core in
    a reset's first cycle, one cycle later, and the stream (clearings, mid-stream resets) is
    exact; taken as undelayed (input_delay=0) the same run mismatches."""
    from synth.source import from_generator
    from synth.wrapper import wrap
    from tb.bulk.check import check_stream
    from tb.bulk.golden_side import golden_config
    from tb.bulk.verilated import build_library, ports_of

    kwargs = dict(design="fuzzypi", arch="pipeline", n=8, t=4, channels=4)
    src = from_generator(**kwargs)
    wrapped = wrap(src)
    inputs, outputs = ports_of(src.meta)
    lib = build_library(wrapped.verilog, top=wrapped.top, inputs=inputs, outputs=outputs,
                        build_root=tmp_path)
    cfg = golden_config(kwargs, src.meta)
    latency = int(src.meta["latency"]) + 1
    runs = {d: check_stream(lib, cfg, latency=latency, samples=8000, kind="random", seed=6,
                            gaps=True, jobs=0, input_delay=d) for d in (1, 0)}
    assert runs[1].samples > 7000 and runs[1].mismatches == 0, runs[1].first[:1]
    assert runs[0].mismatches > 0
