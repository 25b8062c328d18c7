"""C Fuzzy-PI controllers on one core (hdl_gen.channels.ChannelFuzzyPI, --channels C):
per-channel golden model, the machine in the Amaranth simulator cycle by cycle against it
(any channel order, gaps, resets), the bypasses shown to be needed, and the generator option."""

from __future__ import annotations

import gc
import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_hdl_fuzzypi import run_controller
from amaranth.hdl import UnusedElaboratable

from golden import fuzzypi as golden_fuzzypi
from golden.general.convert import controller_system_plan
from golden.spec import SpecWarning
from golden import paper_controller

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------------------------
# the golden model per channel

def _plan(n=8, t=4, **kw):
    return controller_system_plan(paper_controller(n=n, t=t, **kw))


def test_channel_stream_is_one_controller_per_channel():
    """Each channel's results are those of the one-channel model on that channel's samples
    alone, in any interleaving; a sample of a channel >= C gives no result."""
    plan = _plan()
    rng = np.random.default_rng(3)
    lo, hi = plan.ipm.y.min_int, plan.ipm.y.max_int
    count, C = 400, 5
    ch = rng.integers(0, C + 1, count)          # channel C: ignored
    ysp = rng.integers(lo, hi + 1, count)
    y = rng.integers(lo, hi + 1, count)
    got = golden_fuzzypi.channel_stream(plan, zip(ch.tolist(), ysp.tolist(), y.tolist()),
                                        channels=C)
    assert [c for c, _ in got] == [c for c in ch.tolist() if c < C]
    for c in range(C):
        mine = [r for k, r in got if k == c]
        # the one-channel controller, one sample at a time (its stepper, not run())
        step = golden_fuzzypi.FuzzyPIStepper(plan=plan)
        want = [step.step(int(a), int(b)) for a, b in zip(ysp[ch == c], y[ch == c])]
        assert mine == want and len(mine) > 40
    # the order across channels does not matter: all of channel 0 first gives the same
    perm = np.argsort(ch, kind="stable")
    again = golden_fuzzypi.channel_stream(plan, zip(ch[perm].tolist(), ysp[perm].tolist(),
                                                    y[perm].tolist()), channels=C)
    assert sorted(again) == sorted(got)


def test_run_channels_holds_and_continues():
    """run_channels holds (ch, r) of the last result between valid samples and continues a run
    across calls through its state."""
    plan = _plan()
    rng = np.random.default_rng(4)
    lo, hi = plan.ipm.y.min_int, plan.ipm.y.max_int
    count, C = 300, 3
    ch = rng.integers(0, C, count)
    ysp = rng.integers(lo, hi + 1, count)
    y = rng.integers(lo, hi + 1, count)
    valid = rng.random(count) < 0.7
    whole = golden_fuzzypi.run_channels(plan, ch, ysp, y, valid, channels=C)
    st = golden_fuzzypi.ChannelsState.reset(C)
    a = golden_fuzzypi.run_channels(plan, ch[:111], ysp[:111], y[:111], valid[:111],
                                    channels=C, state=st)
    b = golden_fuzzypi.run_channels(plan, ch[111:], ysp[111:], y[111:], valid[111:],
                                    channels=C, state=st)
    for key in ("valid", "ch", "r"):
        assert np.concatenate([a[key], b[key]]).tolist() == whole[key].tolist()
    last = None
    for i in range(count):
        if valid[i]:
            last = (int(ch[i]), int(whole["r"][i]))
        assert (int(whole["ch"][i]), int(whole["r"][i])) == (last or (0, 0))


# --------------------------------------------------------------------------------------------
# the machine in the Amaranth simulator

def channel_orders(rng, count, C):
    """Channel numbers: runs of one channel on consecutive cycles, round-robin, uniform
    random, two channels alternating, and short repeats at every distance up to 6."""
    out = []
    kind = int(rng.integers(0, 5))
    while len(out) < count:
        kind = (kind + 1) % 5           # every kind in turn
        run = int(rng.integers(6, 30))
        if kind == 0:
            out += [int(rng.integers(0, C))] * run
        elif kind == 1:
            start = int(rng.integers(0, C))
            out += [(start + i) % C for i in range(run)]
        elif kind == 2:
            out += rng.integers(0, C, run).tolist()
        elif kind == 3:
            a, b = rng.choice(C, 2, replace=False).tolist()
            out += [a, b] * (run // 2)
        else:
            d = int(rng.integers(2, 7))
            base = rng.integers(0, C, d).tolist()
            out += (base * (run // d + 1))[:run]
    return np.array(out[:count], dtype=np.int64)


def channel_stimulus(plan, C, count, seed, *, resets=((2, 0),), gap=0.2):
    """rst, in_valid, in_ch, ysp, y per cycle. ``resets``: (length, at) pairs; the
    C cycles after each reset are idle except for a few samples that must be ignored
    (in_ready = 0)."""
    rng = np.random.default_rng(seed)
    n = plan.n
    lo, hi = plan.ipm.y.min_int, plan.ipm.y.max_int
    ch = channel_orders(rng, count, C)
    # per channel a held error (E the same sample after sample: ED = 0, x0 = 0, and a small
    # x1, so R moves a few LSB a sample between the limits), renewed for some channels every
    # 40 cycles (ED != 0, the sign flips: R leaves a limit); 15 % uniform noise
    level = rng.integers(lo // 2, hi // 2, C)
    err = rng.choice([-1, 1], C) * rng.integers((1 << n) // 4, (2 << n) + 1, C)
    ysp = np.empty(count, np.int64)
    y = np.empty(count, np.int64)
    for c in range(count):
        if c % 40 == 0:
            renew = rng.random(C) < 0.5
            err = np.where(renew, -np.sign(err) * rng.integers((1 << n) // 4, (2 << n) + 1, C), err)
        k = int(ch[c]) % C
        ysp[c], y[c] = level[k] + err[k], level[k]
    noisy = rng.random(count) < 0.15
    ysp = np.where(noisy, rng.integers(lo, hi + 1, count), ysp)
    y = np.where(noisy, rng.integers(lo, hi + 1, count), y)
    ysp, y = np.clip(ysp, lo, hi), np.clip(y, lo, hi)
    # blocks of 16 cycles, each every cycle valid or with gaps (a fraction 2 gap idle)
    gappy = np.repeat(rng.random(count // 16 + 1) < 0.5, 16)[:count]
    valid = ~gappy | (rng.random(count) >= 2 * gap)
    rst = np.zeros(count, bool)
    for length, at in resets:
        rst[at:at + length] = True
        valid[at:at + length] = False
        quiet = slice(at + length, at + length + C)
        valid[quiet] = rng.random(len(valid[quiet])) < 0.1      # ignored: in_ready = 0
    width = max(1, (C - 1).bit_length())
    if C < 1 << width:                     # a channel number >= C: ignored
        bad = rng.random(count) < 0.03
        ch = np.where(bad, (1 << width) - 1, ch)
    return {"rst": rst, "in_valid": valid, "in_ch": ch, "ysp": ysp, "y": y}


def expected_channels(plan, C, latency, stim, extra, divider="binary32"):
    """out_valid, out_ch, r and in_ready after every clock edge (the convention of
    run_controller), from golden.fuzzypi.run_channels per reset segment."""
    rst, valid, ch = stim["rst"], stim["in_valid"], stim["in_ch"]
    cycles = len(rst)
    total = cycles + extra
    last_rst = -10 ** 9

    ready = np.zeros(total + 1, bool)
    for c in range(total + 1):
        # the clearing starts with the edge that ends a reset cycle
        ready[c] = c - last_rst > C
        if c < cycles and rst[c]:
            last_rst = c
    taken = valid & ~rst & ready[:cycles] & (ch < C)
    results = {}
    seg_start = 0
    bounds = [c for c in range(cycles) if rst[c]] + [cycles]
    for b in bounds:
        sl = slice(seg_start, b)
        if b > seg_start:
            out = golden_fuzzypi.run_channels(plan, ch[sl], stim["ysp"][sl], stim["y"][sl],
                                              taken[sl], channels=C, divider=divider)
            for i in np.flatnonzero(out["valid"]).tolist():
                n = seg_start + i
                # lost when a reset edge comes while it is in flight
                if not rst[n + 1:n + latency].any():
                    results[n + latency - 1] = (int(out["ch"][i]), int(out["r"][i]))
        seg_start = b + 1
    ov, och, rr = [], [], []
    cur = (0, 0)
    for c in range(total):
        if c < cycles and rst[c]:
            cur = (0, 0)
            ov.append(0)
        elif c in results:
            cur = results[c]
            ov.append(1)
        else:
            ov.append(0)
        och.append(cur[0])
        rr.append(cur[1])
    return {"out_valid": ov, "out_ch": och, "r": rr,
            "in_ready": [int(v) for v in ready[1:total + 1]]}


def run_dut(dut, stim, extra, outputs=("out_valid", "out_ch", "r", "in_ready")):
    """Drive ``stim`` (port -> per-cycle values, plus "rst") then ``extra`` idle cycles;
    every output after every clock edge (the Fuzzy-PI tests' driver)."""
    return run_controller(dut, stim, outputs, len(stim["rst"]), extra)


def check_machine(plan, C, arch, count, seed, **kw):
    from hdl_gen.channels import ChannelFuzzyPI

    dut = ChannelFuzzyPI(plan=plan, channels=C, arch=arch, **kw)
    stim = channel_stimulus(plan, C, count, seed,
                            resets=((2, 0), (3, count * 3 // 5)))
    extra = dut.latency + 3
    got = run_dut(dut, stim, extra)
    want = expected_channels(plan, C, dut.latency, stim, extra, divider=dut.divider)
    return dut, stim, got, want


def _custom():
    """A controller with gentle gains (R between its limits much of the time; the paper's
    Kp = 2000 saturates X0 at any ED != 0 at N = 8)."""
    import dataclasses

    from golden.general.random_system import random_grid_system

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        system = random_grid_system(7, n=12, t=4)
        return controller_system_plan(dataclasses.replace(system, fuzzypi=dict(
            system.fuzzypi, kp=3.0, ki=0.7, vmin=-0.5, vmax=0.3)))


PLANS = {"paper": _plan, "custom": _custom}

MACHINE_CASES = [
    pytest.param("paper", 3, "pipeline", 360, id="paper-c3-pipeline"),
    pytest.param("custom", 3, "oneshot", 240, id="custom-c3-oneshot"),
    pytest.param("custom", 64, "pipeline", 500, id="custom-c64-pipeline"),
]


@pytest.mark.parametrize("spec,C,arch,count", MACHINE_CASES)
def test_channel_machine_against_golden(spec, C, arch, count):
    plan = PLANS[spec]()
    dut, stim, got, want = check_machine(plan, C, arch, count, seed=C)
    # pipelined: the memories' read data registered, one more input stage (docs/channels.md)
    assert dut.latency == (2 if arch == "oneshot" else 7)
    assert dut.registered_reads == (arch != "oneshot")
    for key in ("in_ready", "out_valid", "out_ch", "r"):
        assert got[key] == want[key], key
    # the stream did what it is meant to: results on many channels, repeats on consecutive
    # cycles, both limits reached and left, results after the mid-stream reset
    ov, rr = want["out_valid"], want["r"]
    assert sum(ov) > count // 4
    assert len({c for c, v in zip(want["out_ch"], ov) if v}) >= min(C, 40)
    ch, valid = stim["in_ch"], stim["in_valid"]
    assert np.count_nonzero((ch[1:] == ch[:-1]) & valid[1:] & valid[:-1]) > 5
    lo, hi = plan.im.vmin_q, plan.im.vmax_q
    assert {lo, hi} <= set(rr)
    assert sum(1 for r, v in zip(rr, ov) if v and lo < r < hi) > 20
    assert sum(ov[count * 3 // 5 + 3 + C:]) > 10


@pytest.mark.parametrize("C,count", [(3, 200), (64, 400)])
def test_channel_machine_without_forwarding_fails(C, count):
    """The bypasses are needed: without them the same stream differs from the golden model
    (a channel that follows itself reads a stale E_prev and R_prev)."""
    _, _, got, want = check_machine(_custom(), C, "pipeline", count, seed=C, forwarding=False)
    assert got["in_ready"] == want["in_ready"]
    assert got["r"] != want["r"]


def _round_robin_stimulus(plan, C, d, count, seed):
    """A reset, the clearing, then ``count`` samples on every cycle, round-robin over ``d``
    channels: each sample's previous one of its channel is exactly ``d`` cycles before it, so
    only the bypass of that distance (or, beyond the last one, the memory) can give it its
    E_prev and R_prev. The error of each sample is drawn from a range about which
    :func:`_custom`'s R stays between its limits much of the time."""
    rng = np.random.default_rng(seed)
    lo, hi = plan.ipm.y.min_int, plan.ipm.y.max_int
    chans = rng.choice(C, d, replace=False)
    head = 2 + C + 1
    total = head + count
    ch = np.zeros(total, np.int64)
    ch[head:] = chans[np.arange(count) % d]
    y = np.zeros(total, np.int64)
    y[head:] = rng.integers(lo // 2, hi // 2, count)
    ysp = y.copy()
    ysp[head:] += rng.integers(-3 << (plan.n - 2), 5 << (plan.n - 3), count)
    valid = np.zeros(total, bool)
    valid[head:] = True
    rst = np.zeros(total, bool)
    rst[:2] = True
    return {"rst": rst, "in_valid": valid, "in_ch": ch, "ysp": np.clip(ysp, lo, hi), "y": y}


#: Samples per bypass distance d of test_each_bypass_distance_is_needed_and_exact.
SAMPLES_PER_D = 150


# C = 80 (block RAM, whose memory words did not change with the S = R - vmin banks) is the
# slowest test of the file: out of CI's subset
@pytest.mark.parametrize("C", [40, pytest.param(80, marks=pytest.mark.slow)])
def test_each_bypass_distance_is_needed_and_exact(C):
    """Round-robin over d = 1 .. 7 channels (LUT RAM in banks at C = 40, whose R_prev memory
    holds R - vmin; block RAM at C = 80): with the bypasses every result equals the golden
    model's; without them it differs for every d up to 5 (R is written one edge after its
    result and read four edges before the sample reaches the IM, so the read misses the
    results of the last five cycles; E's read misses fewer) and not at d = 6, 7, where the
    memories hold everything. A wrong or missing bypass of one distance fails its d."""
    from hdl_gen.channels import ChannelFuzzyPI

    plan = _custom()
    duts = {fwd: ChannelFuzzyPI(plan=plan, channels=C, arch="pipeline", forwarding=fwd)
            for fwd in (True, False)}
    latency = duts[True].latency
    assert duts[True].r_offset_words == (C == 40) and duts[False].latency == latency
    # one run per core: the seven round-robin segments one after the other, each from its
    # own reset and drained before the next (idle cycles after its last sample)
    segments, bounds = [], [0]
    for d in range(1, 8):
        seg = _round_robin_stimulus(plan, C, d, SAMPLES_PER_D, seed=100 * C + d)
        tail = latency + 3
        seg = {k: np.concatenate([v, np.zeros(tail, v.dtype)]) for k, v in seg.items()}
        segments.append(seg)
        bounds.append(bounds[-1] + len(seg["rst"]))
    stim = {k: np.concatenate([seg[k] for seg in segments]) for k in segments[0]}
    extra = latency + 3
    want = expected_channels(plan, C, latency, stim, extra, divider=duts[True].divider)
    runs = {fwd: run_dut(dut, stim, extra) for fwd, dut in duts.items()}
    for key in ("in_ready", "out_valid", "out_ch", "r"):
        assert runs[True][key] == want[key], key
    for d in range(1, 8):
        lo, hi = bounds[d - 1], bounds[d]
        ov, rr = want["out_valid"][lo:hi], want["r"][lo:hi]
        assert sum(ov) == SAMPLES_PER_D, d
        assert sum(1 for r, v in zip(rr, ov)
                   if v and plan.im.vmin_q < r < plan.im.vmax_q) > 60, d
        assert (runs[False]["r"][lo:hi] != rr) == (d <= 5), d


def test_banked_lut_ram_with_a_limits_table():
    """40 channels with four different limits (specs/pi_channels.toml's entries, ten times):
    LUT RAM in banks, the R_prev memory holding R - vmin, cleared to each channel's -vmin from
    the table (a reset in mid-stream); every cycle equal to run_channels with one plan per
    channel, each channel's own limits reached."""
    from golden.general.plan import make_channel_plans
    from golden.general.spec_toml import load_system
    from hdl_gen.channels import ChannelFuzzyPI

    plans = make_channel_plans(load_system(ROOT / "specs" / "pi_channels.toml")) * 10
    C = len(plans)
    dut = ChannelFuzzyPI(plan=plans, channels=C, arch="pipeline", divider="fixed")
    assert dut.r_offset_words and not dut.im_plan.uniform and dut.registered_reads
    count = 700
    stim = channel_stimulus(plans[0], C, count, seed=12, resets=((2, 0), (3, count * 3 // 5)))
    extra = dut.latency + 3
    got = run_dut(dut, stim, extra)
    want = expected_channels(plans, C, dut.latency, stim, extra, divider="fixed")
    for key in ("in_ready", "out_valid", "out_ch", "r"):
        assert got[key] == want[key], key
    reached = {(c, r) for c, r, v in zip(want["out_ch"], want["r"], want["out_valid"]) if v}
    limits = {(p.im.vmin_q, p.im.vmax_q) for p in plans}
    assert len(limits) == 4
    both = 0
    for lo, hi in limits:
        chans = [c for c, p in enumerate(plans) if (p.im.vmin_q, p.im.vmax_q) == (lo, hi)]
        low, high = (sum((c, v) in reached for c in chans) for v in (lo, hi))
        assert high > 0 or low > 0
        both += low > 0 and high > 0
    assert both >= 3
    assert sum(want["out_valid"][count * 3 // 5 + 3 + C:]) > 50


def test_channel_machine_ipm_cuts_and_fixed_divider():
    """IPM cuts (E_prev read and written in the cycle of the IPM's first stage) and the
    fixed divider."""
    plan = _plan(n=10, t=6)
    stages = ("ipm_e", "ipm_p", "in", "mfm", "om", "out")
    dut, _, got, want = check_machine(plan, 5, "pipeline", 260, seed=11, stages=stages,
                                      divider="fixed")
    assert dut.latency == len(stages) + 3 and dut.registered_reads
    for key in ("in_ready", "out_valid", "out_ch", "r"):
        assert got[key] == want[key], key


def test_channel_machine_rejects_bad_parameters():
    from hdl_gen.channels import ChannelFuzzyPI, check_channels

    plan = _plan()
    for bad in (0, 4097, -1, 2.0, True, "3"):
        with pytest.raises(ValueError, match=r"--channels must be an integer in 1\.\.4096"):
            check_channels(bad)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusedElaboratable)
        for kw, exc, match in [({"channels": 1}, ValueError, "channels >= 2"),
                               ({"channels": 0}, ValueError, "--channels must be"),
                               ({"channels": 4, "forwarding": 1}, TypeError, "forwarding"),
                               ({"channels": 4, "rules": "some"}, ValueError, "rules")]:
            with pytest.raises(exc, match=match):
                ChannelFuzzyPI(plan=plan, **kw)
        gc.collect()


# --------------------------------------------------------------------------------------------
# the generator option

def test_one_channel_is_todays_machine():
    """--channels 1 is the one-controller machine: the same Verilog and meta data."""
    from hdl_gen.generate import build

    for arch in ("oneshot", "pipeline"):
        plain = build("fuzzypi", arch, n=8, t=10)
        one = build("fuzzypi", arch, n=8, t=10, channels=1)
        assert one.verilog == plain.verilog and one.meta == plain.meta
        assert "channels" not in plain.meta and "in_ch" not in plain.verilog


@pytest.mark.parametrize("C,memory,bits", [(2, "lutram", 1), (3, "lutram", 2), (64, "lutram", 6),
                                           (65, "bram", 7), (4096, "bram", 12)])
def test_generated_channel_top(C, memory, bits):
    from hdl_gen.generate import build

    gen = build("fuzzypi", "pipeline", n=8, t=4, channels=C)
    one = build("fuzzypi", "pipeline", n=8, t=4)
    assert gen.name == f"fuzzypi_p_c{C}_n8_t4"
    meta = gen.meta
    assert (meta["channels"], meta["state_memory"], meta["clear_cycles"]) == (C, memory, C)
    assert meta["parameters"]["channels"] == C
    assert meta["latency"] == one.meta["latency"] + 2      # two input registers
    ports = {p["name"]: p for p in meta["ports"]}
    assert [p["name"] for p in meta["ports"]] == ["clk", "rst", "in_valid", "in_ch", "ysp", "y",
                                                   "out_valid", "out_ch", "r", "in_ready"]
    assert ports["in_ch"]["width"] == ports["out_ch"]["width"] == bits
    assert ports["in_ready"]["direction"] == "out" and ports["in_ready"]["width"] == 1
    style = "distributed" if memory == "lutram" else "block"
    # LUT RAM of more than 16 words: banks of 16 (hdl_gen.bram.RegisteredRAM._lutram_banks)
    banks = -(-C // 16) if memory == "lutram" and C > 16 else 1
    assert gen.verilog.count(f'(* ram_style = "{style}" *)') == 2 * banks
    # E_prev: C words of E's 18 bits, a registered memory of its own module (hdl_gen.bram)
    assert f"module \\{gen.name}.e_prev_mem (" in gen.verilog
    assert (f"reg [17:0] mem [{C - 1}:0];" if banks == 1 else "reg [17:0] bank0 [15:0];") \
        in gen.verilog
    assert "// parameters: arch=pipeline, channels=" in gen.verilog


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *argv], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


@pytest.mark.parametrize("value", ["0", "4097", "-3", "1.5", "many"])
def test_cli_bad_channels_is_one_line(tmp_path, value):
    proc = _cli("generate", "--design", "fuzzypi", "--n", "8", "--t", "4", "--channels", value,
                "-o", str(tmp_path))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--channels" in lines[0] and "1..4096" in lines[0], proc.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("design", ["tsfimm"])
def test_cli_channels_of_another_design_is_one_line(tmp_path, design):
    proc = _cli("generate", "--design", design, "--n", "8", "--t", "4", "--channels", "4",
                "-o", str(tmp_path))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--channels does not apply" in lines[0] and design in lines[0]


def test_cli_fuzzypi3_channels_other_than_3_is_one_line(tmp_path):
    """fuzzypi3 is the three joints on one core: --channels 3 or nothing."""
    proc = _cli("generate", "--design", "fuzzypi3", "--n", "8", "--t", "4", "--channels", "4",
                "-o", str(tmp_path))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--channels" in lines[0] and "fuzzypi3" in lines[0]
    assert "must be 3 (the three joints on one time-multiplexed core), not 4" in lines[0]
    assert not list(tmp_path.iterdir())


def test_cli_generates_a_channel_top_and_its_testbench(tmp_path):
    """generate writes the top, its sidecar and a self-checking testbench that drives
    channel-tagged samples while in_ready is 1; it passes in Icarus."""
    import shutil

    if shutil.which("iverilog") is None:
        pytest.skip("iverilog is not installed")
    proc = _cli("generate", "--design", "fuzzypi", "--arch", "pipeline", "--n", "8", "--t", "4",
                "--channels", "5", "--divider", "fixed", "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    name = "fuzzypi_p_fx_c5_n8_t4"
    meta = json.loads((tmp_path / f"{name}.json").read_text())
    assert meta["channels"] == 5 and meta["state_memory"] == "lutram"
    tb = (tmp_path / f"{name}_tb.v").read_text()
    assert ".in_ready(in_ready)" in tb and "&& in_ready) begin" in tb
    sim = tmp_path / "tb.vvp"
    subprocess.run(["iverilog", "-g2012", "-o", str(sim), str(tmp_path / f"{name}.v"),
                    str(tmp_path / f"{name}_tb.v")], check=True, timeout=300)
    run = subprocess.run(["vvp", "-n", str(sim)], capture_output=True, text=True, timeout=300)
    assert "PASS" in run.stdout, run.stdout + run.stderr


@pytest.mark.parametrize("arch", ["oneshot", "pipeline"])
def test_cli_channel_top_with_axis(tmp_path, arch):
    """--channels C --interface axis: the channel on s_axis_tid / m_axis_tid beside the data,
    in_ready folded into s_axis_tready; the generated testbench, which sends each sample's
    channel on TID and checks {m_axis_tid, m_axis_tdata} of every result against the golden
    model, passes in Icarus, and fails on a top whose m_axis_tid is stuck at 0."""
    import shutil

    if shutil.which("iverilog") is None:
        pytest.skip("iverilog is not installed")
    proc = _cli("generate", "--design", "fuzzypi", "--arch", arch, "--n", "8", "--t", "4",
                "--channels", "5", "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    proc = _cli("generate", "--design", "fuzzypi", "--arch", arch, "--n", "8", "--t", "4",
                "--channels", "5", "--interface", "axis", "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    tag = "os" if arch == "oneshot" else "p"
    name = f"fuzzypi_{tag}_c5_n8_t4_axis"
    meta = json.loads((tmp_path / f"{name}.json").read_text())
    ports = {p["name"]: p for p in meta["ports"]}
    assert ports["s_axis_tid"]["width"] == ports["m_axis_tid"]["width"] == 3
    assert ports["s_axis_tid"]["direction"] == "in" and ports["m_axis_tid"]["direction"] == "out"
    assert not {"in_ch", "out_ch", "in_ready"} & set(ports)
    assert [f["name"] for f in meta["axis"]["s_axis_tdata"]] == ["ysp", "y"]
    assert [f["name"] for f in meta["axis"]["m_axis_tdata"]] == ["r"]
    verilog = (tmp_path / f"{name}.v").read_text()

    def run(text):
        src = tmp_path / "dut.v"
        src.write_text(text)
        sim = tmp_path / "tb.vvp"
        subprocess.run(["iverilog", "-g2012", "-o", str(sim), str(src),
                        str(tmp_path / f"{name}_tb.v")], check=True, timeout=300)
        return subprocess.run(["vvp", "-n", str(sim)], capture_output=True, text=True,
                              timeout=300)

    good = run(verilog)
    assert "PASS" in good.stdout, good.stdout + good.stderr
    stuck, count = re.subn(r"assign m_axis_tid = [^;]+;", "assign m_axis_tid = 3'h0;", verilog)
    assert count == 1
    bad = run(stuck)
    assert "PASS" not in bad.stdout and "result" in bad.stdout + bad.stderr


def test_axis_sample_of_an_absent_channel_takes_no_credit():
    """Through the AXI4-Stream wrapper, a sample whose TID is not below C is accepted and
    ignored: it takes no credit of the output FIFO (TREADY stays 1 with the sink stalled),
    and no result comes for it; a sample of a present channel does."""
    from amaranth.sim import Simulator

    from hdl_gen.axis import AxisWrapper
    from hdl_gen.channels import ChannelFuzzyPI

    core = ChannelFuzzyPI(plan=_plan(), channels=3, arch="pipeline")
    top = AxisWrapper(core=core, inputs=("ysp", "y"), outputs=("r",))
    assert top.tid_width == 2
    seen = {}

    async def bench(ctx):
        ctx.set(top.aresetn, 1)                         # from power-up
        ctx.set(top.m_axis_tready, 0)
        await ctx.tick()
        while not ctx.get(top.s_axis_tready):           # the memories are cleared
            await ctx.tick()
        ctx.set(top.s_axis_tvalid, 1)
        ctx.set(top.s_axis_tid, 3)                       # channel 3 of 3: absent
        ready = []
        for _ in range(top.depth + 5):
            await ctx.tick()
            ready.append(ctx.get(top.s_axis_tready))
        ctx.set(top.s_axis_tvalid, 0)
        await ctx.tick().repeat(core.latency + 3)
        seen["ready_absent"] = ready
        seen["valid_absent"] = ctx.get(top.m_axis_tvalid)
        ctx.set(top.s_axis_tid, 1)
        ctx.set(top.s_axis_tvalid, 1)
        await ctx.tick()
        ctx.set(top.s_axis_tvalid, 0)
        await ctx.tick().repeat(core.latency + 3)
        seen["valid_present"] = ctx.get(top.m_axis_tvalid)
        seen["tid_present"] = ctx.get(top.m_axis_tid)

    async def clock(ctx):
        # the wrapper's sync domain runs on aclk
        while True:
            ctx.set(top.aclk, 1)
            await ctx.delay(0.5e-6)
            ctx.set(top.aclk, 0)
            await ctx.delay(0.5e-6)

    sim = Simulator(top)
    sim.add_process(clock)
    sim.add_testbench(bench)
    sim.run_until(400e-6)
    assert "tid_present" in seen, "the bench did not finish"
    assert all(seen["ready_absent"]) and seen["valid_absent"] == 0
    assert seen["valid_present"] == 1 and seen["tid_present"] == 1
