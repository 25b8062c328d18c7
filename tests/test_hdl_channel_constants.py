"""Per-channel constants of ``--channels C`` (``[[fuzzypi.channels]]``, docs/fuzzypi.md,
"Per-channel constants"): the spec entries, the one plan they make (each channel's limits
quantised as its own one-channel IM quantises them), the golden model per channel, the table
in the hardware, per-channel gains, and ``fuzzypi3 --channels 3``."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from golden import fuzzypi as golden_fuzzypi
from golden.general.plan import make_channel_plans, make_system_plan
from golden.general.spec_toml import load_system, loads_system, pi_channels, to_toml
from golden.plan import channel_im_plan
from golden.spec import PI_KEYS

# the refused and the port-only tops are built only to be refused or inspected
pytestmark = pytest.mark.filterwarnings("ignore::amaranth.hdl.UnusedElaboratable")

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "pi_channels.toml"


def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def _spec_with(tmp_path, extra: str, name="s.toml") -> Path:
    text = (ROOT / "specs" / "pi_general.toml").read_text() + "\n" + extra
    path = tmp_path / name
    path.write_text(text)
    return path


# -- the spec ---------------------------------------------------------------------------------

def test_entries_override_the_table_and_round_trip():
    system = load_system(SPEC)
    per = pi_channels(system.fuzzypi)
    base = {k: system.fuzzypi[k] for k in PI_KEYS}
    assert len(per) == 4
    assert per[0] == dict(base, vmin=-0.25, vmax=0.25)
    assert per[1] == dict(base, vmax=0.125)
    assert per[2] == base
    assert per[3] == dict(base, vmin=-3.0, vmax=2.75)
    text = to_toml(system)
    again = loads_system(text)
    assert again.fuzzypi == system.fuzzypi and to_toml(again) == text
    # no entries: no channels, the text unchanged
    plain = load_system(ROOT / "specs" / "pi_general.toml")
    assert pi_channels(plain.fuzzypi) is None and "fuzzypi.channels" not in to_toml(plain)


@pytest.mark.parametrize("extra,needle", [
    ("[[fuzzypi.channels]]\nvmax = 0.2\nkd = 1.0\n",
     "fuzzypi.channels[0]: unknown key 'kd'; allowed: kp, ki, ymax, vmin, vmax"),
    ("[[fuzzypi.channels]]\n[[fuzzypi.channels]]\nvmax = 2000.0\n",
     "fuzzypi.channels[1].vmax: must be in [0, 1024), not 2000.0"),
    ("[[fuzzypi.channels]]\nvmax = -0.6\n", "fuzzypi.channels[0].vmax: must be in [0, 1024)"),
    ("[[fuzzypi.channels]]\nvmin = 0.0\nvmax = 0.0\n",
     "fuzzypi.channels[0]: vmin must be below vmax, not vmin = 0.0, vmax = 0.0"),
    ("[[fuzzypi.channels]]\nvmax = \"big\"\n", "fuzzypi.channels[0].vmax"),
])
def test_bad_entries_are_one_line(tmp_path, extra, needle):
    path = _spec_with(tmp_path, extra)
    with pytest.raises(ValueError) as exc:
        load_system(path)
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg
    proc = _cli("generate", "--design", "fuzzypi", "--spec", str(path), "-o",
                str(tmp_path / "out"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and needle in proc.stderr
    assert "Traceback" not in proc.stderr


# -- the one plan -------------------------------------------------------------------------------

def test_channel_plans_quantise_as_the_one_channel_im():
    """Channel c's plan is the one-channel plan of the system with channel c's values: its
    limits are quantised by the same im_plan, so bit for bit what FuzzyPI would clamp to."""
    system = load_system(SPEC)
    plans = make_channel_plans(system)
    assert len(plans) == 4 and len({id(p.tsfim) for p in plans}) == 1
    for c, pi in enumerate(pi_channels(system.fuzzypi)):
        alone = make_system_plan(dataclasses.replace(system, fuzzypi=pi))
        assert plans[c].im == alone.im and plans[c].ipm == alone.ipm
    cim = channel_im_plan(p.im for p in plans)
    assert not cim.uniform
    assert cim.vmin_q == tuple(p.im.vmin_q for p in plans)
    assert cim.vmax_q == tuple(p.im.vmax_q for p in plans)
    # the shared formats hold every channel's (channel 3 needs the widest r)
    assert cim.im.r == plans[3].im.r and cim.im.r.width > plans[0].im.r.width
    for p in plans:
        assert cim.im.r.holds(p.im.vmin_q) and cim.im.r.holds(p.im.vmax_q)
        assert cim.im.v.min_int <= p.im.v.min_int and cim.im.v.max_int >= p.im.v.max_int
    # equal limits: the one-channel IM itself, no table
    same = channel_im_plan([plans[2].im] * 3)
    assert same.uniform and same.im is plans[2].im


def test_channel_count_must_match_the_entries():
    system = load_system(SPEC)
    assert len(make_channel_plans(system, 4)) == 4
    with pytest.raises(ValueError, match=r"--channels 3: the spec's \[fuzzypi\] has 4 "
                                         r"\[\[fuzzypi.channels\]\] entries; give --channels 4"):
        make_channel_plans(system, 3)
    plain = load_system(ROOT / "specs" / "pi_general.toml")
    assert make_channel_plans(plain, 5) == (make_system_plan(plain),) * 5


def test_cli_channel_count_against_the_spec_is_one_line(tmp_path):
    proc = _cli("generate", "--design", "fuzzypi", "--spec", str(SPEC), "--channels", "3",
                "-o", str(tmp_path))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "give --channels 4" in proc.stderr and not list(tmp_path.iterdir())


# -- the golden model per channel -----------------------------------------------------------------

def test_run_channels_runs_each_channel_on_its_own_plan():
    system = load_system(SPEC)
    plans = make_channel_plans(system)
    lo, hi = plans[0].ipm.y.min_int, plans[0].ipm.y.max_int
    rng = np.random.default_rng(11)
    count = 3000
    ch = rng.integers(0, 4, count)
    ch[100:200] = 3                                  # a run of one channel
    ysp, y = rng.integers(lo, hi + 1, count), rng.integers(lo, hi + 1, count)
    out = golden_fuzzypi.run_channels(plans, ch, ysp, y, channels=4, divider="fixed")
    hit_limit = 0
    for c in range(4):
        sel = ch == c
        alone = golden_fuzzypi.run(plans[c], ysp[sel], y[sel], divider="fixed")["r"]
        assert out["r"][sel].tolist() == alone.tolist()
        hit_limit += np.count_nonzero((alone == plans[c].im.vmin_q)
                                      | (alone == plans[c].im.vmax_q))
        # and this is not what the table's own limits would give
        other = plans[(c + 1) % 4]
        if (other.im.vmin_q, other.im.vmax_q) != (plans[c].im.vmin_q, plans[c].im.vmax_q):
            wrong = golden_fuzzypi.run(other, ysp[sel], y[sel], divider="fixed")["r"]
            assert wrong.tolist() != alone.tolist()
    assert hit_limit > 100
    with pytest.raises(ValueError, match="one per channel"):
        golden_fuzzypi.run_channels(plans[:3], ch, ysp, y, channels=4)


# -- the hardware -------------------------------------------------------------------------------

def test_table_only_when_the_limits_differ():
    from hdl_gen.generate import build

    same = build("fuzzypi", arch="oneshot", n=8, t=4, channels=3)
    assert "channel_limits" not in same.meta and "im_vmax" not in same.verilog
    table = build("fuzzypi", arch="oneshot", spec=str(SPEC))
    assert table.meta["channels"] == 4
    plans = make_channel_plans(load_system(SPEC))
    assert table.meta["channel_limits"] == {"vmin_q": [p.im.vmin_q for p in plans],
                                            "vmax_q": [p.im.vmax_q for p in plans],
                                            "r": str(plans[3].im.r)}
    assert "im_vmax" in table.verilog and "im_vmin" in table.verilog
    r_port = next(p for p in table.meta["ports"] if p["name"] == "r")
    assert r_port["width"] == plans[3].im.r.width


GAINS = ROOT / "specs" / "pi_channel_gains.toml"


def test_per_channel_gains_make_one_network_per_distinct_gain():
    from hdl_gen.channels import ChannelFuzzyPI
    from hdl_gen.generate import build

    system = load_system(GAINS)
    per = pi_channels(system.fuzzypi)
    plans = make_channel_plans(system)
    # every channel's own kp, ki, quantised as its one-channel IPM quantises them
    for p, pi in zip(plans, per):
        alone = make_system_plan(dataclasses.replace(system, fuzzypi=dict(pi)))
        assert (p.ipm.kp_q, p.ipm.ki_q) == (alone.ipm.kp_q, alone.ipm.ki_q)
    # one ymax: every channel's IPM has the widest channel's formats
    widest = max(pi["ymax"] for pi in per)
    assert widest == 20.0 and {p.ipm.y for p in plans} == {plans[3].ipm.y}
    assert plans[1].ipm.y.width > make_system_plan(
        dataclasses.replace(system, fuzzypi=dict(per[1]))).ipm.y.width
    dut = ChannelFuzzyPI(plan=plans, channels=5, arch="pipeline")
    gains = dut.ipm.gains
    assert gains.lanes == (3, 3)
    assert gains.x0_index == (0, 1, 2, 0, 1) and gains.x1_index == (0, 1, 0, 2, 0)
    assert {"x0_sel", "x1_sel"} <= set(dut.ipm.signature.members)
    gen = build("fuzzypi", arch="oneshot", spec=str(GAINS))
    assert gen.meta["channel_gains"] == {"kp_q": [p.ipm.kp_q for p in plans],
                                         "ki_q": [p.ipm.ki_q for p in plans],
                                         "kp_networks": 3, "ki_networks": 3}
    # the table's gains on every channel: one network, no selection
    same = build("fuzzypi", arch="oneshot", spec=str(SPEC))
    assert "channel_gains" not in same.meta and "x0_sel" not in same.verilog


def test_too_many_distinct_gains_are_refused_in_one_line(tmp_path):
    entries = "".join(f"\n[[fuzzypi.channels]]\nkp = {1 + c / 8}\n" for c in range(17))
    path = _spec_with(tmp_path, entries)
    proc = _cli("generate", "--design", "fuzzypi", "--spec", str(path), "-o",
                str(tmp_path / "out"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "17 distinct kp values; a core holds at most 16" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()


def test_im_limit_ports():
    from golden.general.convert import controller_system_plan
    from golden import paper_controller
    from hdl_gen.im import IM

    plan = controller_system_plan(paper_controller(n=8, t=4)).im
    with pytest.raises(ValueError, match="limits must be one of const, port"):
        IM(plan=plan, state="port", limits="table")
    assert IM(plan=plan, limits="port").vmin.shape() == plan.r.shape()
    assert IM(plan=plan, limits="port").latency == 1
    assert IM(plan=plan, limits="port", parallel=True).latency == 2
    im = IM(plan=plan, state="port", limits="port")
    assert im.vmin.shape() == im.vmax.shape() == plan.r.shape()


@pytest.mark.parametrize("parallel", [False, True])
def test_im_with_limits_that_change_every_sample(parallel):
    """The IM with limit ports (a retunable core's fields): random VD, random gaps and limits
    drawn anew for every sample (vmin <= vmax anywhere in r's format), the paper's form and
    the parallel one that folds the limits into U: every R equals golden.fuzzypi.im_sample."""
    from amaranth.sim import Simulator

    from golden import fuzzypi, paper_controller
    from golden.general.convert import controller_system_plan
    from golden.general.tunable import pi_core_im
    from hdl_gen.im import IM

    plan = pi_core_im(controller_system_plan(paper_controller(n=8, t=4)).im)
    dut = IM(plan=plan, limits="port", parallel=parallel)
    rng = np.random.default_rng(7 + parallel)
    count = 600
    vd = rng.integers(plan.vd.min_int, plan.vd.max_int + 1, count)
    valid = rng.random(count) < 0.8
    lims = np.sort(rng.integers(plan.r.min_int, plan.r.max_int + 1, (count, 2)), axis=1)
    # runs of equal limits too (the common case: a commit changes them rarely)
    lims[100:300] = lims[100]
    want, r, at_limit = [], 0, 0
    for d, v, (lo, hi) in zip(vd, valid, lims):
        if v:
            _, r = fuzzypi.im_sample(int(d), r, int(lo), int(hi))
            want.append(r)
            at_limit += r in (lo, hi)
    got = []

    async def bench(ctx):
        for d, v, (lo, hi) in zip(vd, valid, lims):
            ctx.set(dut.vd, int(d))
            ctx.set(dut.in_valid, int(v))
            ctx.set(dut.vmin, int(lo))
            ctx.set(dut.vmax, int(hi))
            await ctx.tick()
            if ctx.get(dut.out_valid):
                got.append(ctx.get(dut.r))
        ctx.set(dut.in_valid, 0)
        for _ in range(dut.latency):
            await ctx.tick()
            if ctx.get(dut.out_valid):
                got.append(ctx.get(dut.r))

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert len(got) == int(valid.sum()) and got == want
    # both saturated and unsaturated results
    assert 50 < at_limit < len(want) - 50, at_limit


def test_fuzzypi3_is_the_three_joints_on_one_core():
    """fuzzypi3: one core, the per-joint torque limits in its table, each joint's plan that
    of the golden scenario's joint (golden.scenario.joint_plans), one TS-FIM."""
    from golden.scenario import joint_plans
    from hdl_gen.generate import build

    joints = joint_plans(n=8, t=4)
    one = build("fuzzypi3", arch="oneshot", n=8, t=4)
    assert one.verilog == build("fuzzypi3", arch="oneshot", n=8, t=4, channels=3).verilog
    assert one.name == "fuzzypi3_os_c3_n8_t4" and one.meta["channels"] == 3
    assert [p["name"] for p in one.meta["ports"] if p["direction"] == "in"] == [
        "clk", "rst", "in_valid", "in_ch", "ysp", "y"]
    limits = one.meta["channel_limits"]
    assert limits["vmin_q"] == [p.im.vmin_q for p in joints]
    assert limits["vmax_q"] == [p.im.vmax_q for p in joints]
    assert len(set(limits["vmax_q"])) == 2           # joint 1's limits differ
    (text,) = one.meta["spec_toml"]
    plans = make_channel_plans(loads_system(text), 3)
    for j, p in enumerate(plans):
        assert json.loads(json.dumps(p.summary())) == json.loads(json.dumps(
            joints[j].summary()))
    # the TS-FIM is built once: the multipliers of one controller
    assert one.meta["multipliers"] == build("fuzzypi", arch="oneshot", n=8,
                                            t=4).meta["multipliers"]
