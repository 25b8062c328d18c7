"""Command construction of ``python -m synth.deep_sweep`` (no tool runs)."""

import os

import pytest

from synth import deep_sweep
from synth.results_csv import row_from_result


def _cmd(row):
    return " ".join(deep_sweep.command(*row)[1:])


def test_deep_table_commands_are_the_measured_ones():
    rows = deep_sweep.rows()
    assert len(rows) == 72 and all(r[5] is None for r in rows)
    assert rows[0] == ("tsfimm", "ecp5", 100, "fixed", 16, None)
    assert _cmd(rows[0]) == ("-m synth --target ecp5 --design tsfimm --arch pipeline --fmax 100 "
                             "--divider fixed --n 16 --t 10 --json")
    assert _cmd(("fuzzypi", "xc6v", 200, "binary32", 12, None)) == (
        "-m synth --target xc6v --design fuzzypi --arch pipeline --fmax 200 --n 12 --t 10 --json")
    assert os.path.basename(deep_sweep.result_path("d", rows[0])) == \
        "tsfimm_ecp5_f100_fixed_n16.json"


def test_dsp_table_goal_rows_first_with_rules():
    rows = deep_sweep.rows("dsp")
    assert rows[:7] == list(deep_sweep.DSP_GOAL) and len(rows) == 7 + 10
    assert _cmd(rows[0]) == ("-m synth --target ecp5 --design tsfimm --arch pipeline --rules "
                             "active --divider fixed --fmax 200 --n 16 --t 10 --json")
    # binary32 is written out too: every option of the row is on its command line
    assert _cmd(rows[4]) == ("-m synth --target ecp5 --design tsfimm --arch pipeline --rules "
                             "active --divider binary32 --fmax 150 --n 16 --t 10 --json")
    assert [(r[1], r[2], r[5]) for r in rows[7:]] == [
        ("ecp5", 100, "active"), ("ecp5", 150, "active"), ("ecp5", 250, "active"),
        ("ecp5", 100, "all"), ("ecp5", 200, "all"),
        ("xc6v", 200, "active"), ("xc6v", 250, "active"), ("xc6v", 400, "active"),
        ("xc6v", 200, "all"), ("xc6v", 300, "all")]
    assert os.path.basename(deep_sweep.result_path("d", rows[1])) == \
        "tsfimm_ecp5_f150_fixed_n16_all.json"
    assert len({deep_sweep.result_path("d", r) for r in rows}) == len(rows)
    with pytest.raises(ValueError, match="table"):
        deep_sweep.rows("other")


def test_only_filters_the_rows(capsys):
    assert deep_sweep.main(["--table", "dsp", "--only", "r=all,t=xc6v", "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and all("--rules all" in x and "xc6v" in x for x in lines)
    with pytest.raises(SystemExit):
        deep_sweep.main(["--only", "x=1", "--dry-run"])


def test_csv_row_keeps_placement_and_block_ram():
    res = {"target": "ecp5", "design": "tsfimm", "arch": "pipeline", "N": 16, "T": 10,
           "rule_set": "active", "divider": "fixed", "fmax_target_mhz": 200.0,
           "fmax_target_device": "ecp5", "stages": ["in", "out"], "latency": 2,
           "placement": {"estimated_slowest_stage_after": "t1", "estimated_fmax_mhz": 141.6},
           "fmax_mhz": 150.0, "lut4": 1, "ff": 2, "ccu2c": 3, "mult18": 4,
           "yosys_cells": {"DP16KD": 5}, "wrapper": "input registers", "router": "router2",
           "seed": 1, "yosys_wall_s": 1.0, "nextpnr_wall_s": 2.0, "tool": "t",
           "netlist_check": {"samples": 100000, "mismatches": 0}}
    row = row_from_result(res, rules=4)
    assert (row["est_slowest_after"], row["est_fmax_mhz"], row["ecp5_dp16kd"]) == ("t1", 141.6, 5)
    assert (row["ecp5_netlist_samples"], row["ecp5_netlist_mismatches"], row["rules"]) == \
        (100000, 0, 4)
    assert row_from_result(dict(res, dp16kd=0))["ecp5_dp16kd"] == 0


def test_channels_table_rows_commands_and_names():
    rows = deep_sweep.rows("channels")
    assert rows == list(deep_sweep.CHANNEL_ROWS)
    assert [r[6] for r in rows if r[0] == "fuzzypi"] == [64, 1024, 1, 3, 4096]
    assert [r[6] for r in rows if r[0] == "fuzzypi3"] == [3]
    assert all(r[1:6] == ("ecp5", 150, "fixed", 16, "active") for r in rows)
    goal = next(r for r in rows if r[6] == 1024)
    assert _cmd(goal) == ("-m synth --target ecp5 --design fuzzypi --arch pipeline --fmax 150 "
                          "--divider fixed --rules active --n 16 --t 10 --channels 1024 --json "
                          "--timeout 1800")
    assert os.path.basename(deep_sweep.result_path("d", goal)) == \
        "fuzzypi_ecp5_f150_fixed_n16_active_c1024.json"
    assert len({deep_sweep.result_path("d", r) for r in rows}) == len(rows)
    # fuzzypi3: generated first, then synthesised from that file under its name
    f3 = next(r for r in rows if r[0] == "fuzzypi3" and r[6] == 3)
    gen = " ".join(deep_sweep.generate_command(f3, "d")[1:])
    name = "fuzzypi3_p150ecp5_fx_c3_n16_t10_active"
    assert gen == ("-m hdl_gen generate --design fuzzypi3 --arch pipeline --target ecp5 "
                   "--fmax 150 --divider fixed --rules active --n 16 --t 10 --channels 3 "
                   f"--name {name} -o " + os.path.join("d", "src", name))
    assert " ".join(deep_sweep.command(*f3, outdir="d")[1:]) == (
        "-m synth --target ecp5 --verilog " + os.path.join("d", "src", name, name + ".v")
        + f" --top {name} --fmax 150 --json --timeout 1800")


def test_channels_fuzzypi3_names_are_the_generators_defaults():
    from hdl_gen.generate import build

    for r in deep_sweep.CHANNEL_ROWS:
        if r[0] != "fuzzypi3":
            continue
        g = build("fuzzypi3", "pipeline", n=16, t=10, fmax=150.0, target="ecp5",
                  divider="fixed", rules="active", channels=r[6])
        assert deep_sweep.top_name(*r) == g.name


def test_only_channel_count(capsys):
    assert deep_sweep.main(["--table", "channels", "--only", "c=3", "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    # fuzzypi --channels 3, and fuzzypi3 --channels 3 (its generation, then its synthesis)
    assert len(lines) == 3 and "--channels 3 --json" in lines[0]
    assert lines[1].startswith("python -m hdl_gen generate --design fuzzypi3")
    assert "--verilog" in lines[2]


def test_fuzzypi3_result_takes_the_generators_meta():
    meta = {"design": "fuzzypi3", "channels": 3, "state_memory": "lutram", "latency": 43,
            "generator": "hdl_gen", "version": "0.1.0",
            "parameters": {"arch": "pipeline", "n": 16, "t": 10, "rule_set": "active",
                           "divider": "fixed", "fmax_mhz": 150.0, "target": "ecp5",
                           "channels": 3},
            "stages": ["in", "out"]}
    res = {"target": "ecp5", "top": "x", "fmax_mhz": 70.0, "lut4": 1, "ff": 2, "ccu2c": 3,
           "mult18": 8, "dp16kd": 0, "wrapper": "input registers", "router": "router2",
           "seed": 1, "yosys_wall_s": 1.0, "nextpnr_wall_s": 2.0, "tool": "t",
           "rule_set": "all", "netlist_check": None}
    row = deep_sweep.CHANNEL_ROWS[-1]
    out = row_from_result(deep_sweep._with_meta(res, row, meta))
    assert (out["design"], out["arch"], out["N"], out["T"], out["channels"],
            out["state_memory"], out["rule_set"], out["latency"]) == \
        ("fuzzypi3", "pipeline", 16, 10, 3, "lutram", "active", 43)
    assert (out["divider"], out["fmax_target_mhz"], out["fmax_target_device"]) == \
        ("fixed", 150.0, "ecp5")
