"""Parsing of Yosys and nextpnr reports into the paper's metrics."""

import pytest

from synth.devices import XC6VLX240T
from synth.ecp5 import parse_report
from synth.ecp5 import parse_stat as parse_ecp5_stat
from synth.xc6v import dsp_registers, parse_stat

__all__ = []


def _stat(cells):
    return {"design": {"num_cells_by_type": cells}}


def test_xc6v_counts_every_ff_kind_lut_kind_and_dsp():
    stat = _stat({"FDRE": 10, "FDSE": 2, "FDCE": 3, "FDPE": 1, "LUT1": 1, "LUT2": 5, "LUT6": 7,
                  "INV": 4, "SRLC32E": 2, "RAM64M": 1, "DSP48E1": 49, "CARRY4": 30,
                  "MUXF7": 6, "IBUF": 20, "OBUF": 9, "BUFG": 1})
    r = parse_stat(stat)
    assert r["NR"] == 16
    assert r["NLUT"] == 1 + 5 + 7 + 4 + 2 + 1
    assert r["LUTRAM"] == 3
    assert r["NMULT"] == 49
    assert r["CARRY4"] == 30
    assert r["PNR"] == pytest.approx(100 * 16 / 301440)
    assert r["PNLUT"] == pytest.approx(100 * 20 / 150720)
    assert r["PNMULT"] == pytest.approx(100 * 49 / 768)


def test_xc6v_device_is_the_papers():
    assert (XC6VLX240T.ff, XC6VLX240T.lut, XC6VLX240T.mult) == (301440, 150720, 768)


def test_xc6v_rejects_other_json():
    with pytest.raises(ValueError, match="stat -json"):
        parse_stat({"modules": {}})


def test_dsp_register_count():
    one = "00000000000000000000000000000001"
    zero = "0" * 32
    netlist = {"modules": {"top": {"cells": {
        "a": {"type": "DSP48E1", "parameters": {"AREG": one, "BREG": zero, "MREG": zero,
                                                 "PREG": one, "CREG": zero,
                                                 "USE_MULT": "MULTIPLY"}},
        "b": {"type": "DSP48E1", "parameters": {"AREG": zero, "BREG": zero, "MREG": one,
                                                 "PREG": zero, "CREG": zero,
                                                 "USE_MULT": "MULTIPLY"}},
        "c": {"type": "FDRE", "parameters": {}}}}}}
    assert dsp_registers(netlist) == {"AREG": 1, "BREG": 0, "CREG": 0, "MREG": 1, "PREG": 1,
                                      "MULTIPLY": 2}


def test_ecp5_stat_and_report():
    s = parse_ecp5_stat(_stat({"LUT4": 100, "TRELLIS_FF": 40, "CCU2C": 12, "MULT18X18D": 3}))
    assert (s["lut4"], s["ff"], s["ccu2c"], s["mult18"]) == (100, 40, 12, 3)
    report = {"fmax": {"$glbnet$clk$TRELLIS_IO_IN": {"achieved": 6.61812, "constraint": 25.0}},
              "utilization": {"TRELLIS_COMB": {"used": 5, "available": 83640},
                              "DCU": {"used": 0, "available": 4}}}
    r = parse_report(report)
    assert r["fmax_mhz"] == pytest.approx(6.618)
    assert r["constraint_mhz"] == 25.0
    assert r["utilization"] == {"TRELLIS_COMB": [5, 83640]}


def test_ecp5_report_without_the_clock_is_an_error():
    report = {"fmax": {"a": {"achieved": 1, "constraint": 1}, "b": {"achieved": 2,
                                                                     "constraint": 1}}}
    with pytest.raises(ValueError, match="clk"):
        parse_report(report)


def test_rtl_register_bits_and_multipliers():
    from synth.xc6v import parse_rtl_stat
    stat = _stat({"$dff_12": 2, "$sdff_9": 1, "$adffe_3": 2, "$mul_24": 3, "$mul_30": 1,
                  "$add_13": 4})
    r = parse_rtl_stat(stat)
    assert r["rtl_reg_bits"] == 24 + 9 + 6
    assert r["rtl_mul"] == 4
    assert r["rtl_mul_widths"] == {24: 3, 30: 1}


def test_the_clock_of_a_design_placed_for_a_clock_is_on_a_clock_pin():
    """--clock-pin auto: G2 (a primary clock input) with --fmax, left to the placer otherwise;
    the pin reaches nextpnr through an LPF file."""
    from synth.cli import _clock_pin, build_parser
    from synth.ecp5 import CLOCK_PIN, clock_lpf, nextpnr_argv

    parse = build_parser().parse_args
    base = ["--target", "ecp5", "--design", "tsfimm", "--arch", "pipeline"]
    assert _clock_pin(parse(base + ["--fmax", "100"])) == CLOCK_PIN == "G2"
    assert _clock_pin(parse(base)) is None
    assert _clock_pin(parse(base + ["--fmax", "100", "--clock-pin", "none"])) is None
    assert _clock_pin(parse(base + ["--clock-pin", "p3"])) == "P3"
    with pytest.raises(ValueError, match="--clock-pin must be a package pin"):
        _clock_pin(parse(base + ["--clock-pin", "a b"]))
    argv = nextpnr_argv(freq_mhz=100, seed=1, router="router2", lpf="clock.lpf")
    assert argv[argv.index("--lpf") + 1] == "clock.lpf" and "--lpf-allow-unconstrained" in argv
    assert "--lpf" not in nextpnr_argv(freq_mhz=100, seed=1, router="router2")
    assert clock_lpf("clk", "G2").splitlines()[0] == 'LOCATE COMP "clk" SITE "G2";'


def test_ecp5_stat_counts_block_ram():
    assert parse_ecp5_stat(_stat({"DP16KD": 2, "LUT4": 5}))["dp16kd"] == 2
    assert parse_ecp5_stat(_stat({"LUT4": 5}))["dp16kd"] == 0


def test_ecp5_critical_path_cells_and_largest_steps():
    from synth.ecp5 import critical_path

    def end(cell, port, loc):
        return {"cell": cell, "port": port, "loc": loc}

    rep = {"critical_paths": [{"from": "posedge clk", "to": "posedge clk", "path": [
        {"type": "clk-to-q", "from": end("ff", "CLK", [1, 2]), "to": end("ff", "Q", [1, 2]),
         "delay": 0.5},
        {"type": "routing", "from": end("ff", "Q", [1, 2]), "to": end("mul", "A0", [9, 9]),
         "net": "n", "delay": 3.25},
        {"type": "setup", "from": end("mul", "A0", [9, 9]), "to": end("mul", "A0", [9, 9]),
         "delay": 0.25}]}]}
    cp = critical_path(rep, largest=2)
    assert cp["total_ns"] == 4.0 and cp["routing_ns"] == 3.25 and cp["logic_ns"] == 0.75
    assert cp["cells"] == ["ff @(1,2)", "mul @(9,9)"]
    assert cp["largest"] == [(3.25, "routing", "ff.Q", "mul.A0"),
                             (0.5, "clk-to-q", "ff.CLK", "ff.Q")]
    assert critical_path({}) is None


def test_ecp5_timing_driven_ripup_with_router2_only():
    from synth.ecp5 import nextpnr_argv

    assert "--tmg-ripup" in nextpnr_argv(freq_mhz=100, seed=1, router="router2")
    assert "--tmg-ripup" not in nextpnr_argv(freq_mhz=100, seed=1, router="router2",
                                             tmg_ripup=False)
    assert "--tmg-ripup" not in nextpnr_argv(freq_mhz=100, seed=1, router="router1")
    argv = nextpnr_argv(freq_mhz=100, seed=3, router="router2", report="report_s3.json")
    assert argv[argv.index("--report") + 1] == "report_s3.json"
    assert argv[argv.index("--seed") + 1] == "3"


def test_ecp5_seed_sweep_stops_at_the_first_met_request_and_keeps_the_best():
    from synth.ecp5 import best_of_seeds

    fmax = {1: 150.0, 2: 190.0, 3: 170.0, 4: 201.0, 5: 250.0}
    tried = []

    def place(seed):
        tried.append(seed)
        return fmax[seed], 2.0

    best, runs = best_of_seeds(place, [1, 2, 3, 4, 5], freq_mhz=200)
    assert tried == [1, 2, 3, 4] and best["seed"] == 4          # 4 meets 200: 5 is not run
    assert [r["fmax_mhz"] for r in runs] == [150.0, 190.0, 170.0, 201.0]
    tried.clear()
    best, runs = best_of_seeds(place, [1, 2, 3], freq_mhz=200)
    assert tried == [1, 2, 3] and best["seed"] == 2 and len(runs) == 3   # none meets: the best
    tried.clear()
    assert best_of_seeds(place, [1, 2], freq_mhz=100)[0]["seed"] == 1 and tried == [1]
    with pytest.raises(ValueError, match="seeds must be"):
        best_of_seeds(place, [], freq_mhz=100)


def test_ecp5_the_rip_up_target_stays_within_reach_of_the_runs_before():
    """Runs without --tmg-ripup first: one that meets the request is the result. If none
    does, the seeds are ripped up in turn until one meets the request, aimed at the request
    when the best Fmax so far times RIPUP_REACH gets there, else at that bound rounded down
    to the grid; a run that meets its target raises the next one's. The best of all runs is
    kept."""
    from synth.ecp5 import RIPUP_GRID_MHZ, place_within_reach, ripup_target

    calls = []

    def placer(table):
        def place(seed, target, ripup):
            calls.append((seed, target, ripup))
            return table[(seed, ripup, target)] if ripup else table[(seed, ripup)], 1.0
        return place

    table = {(1, False): 176.93, (2, False): 177.9, (3, False): 169.52, (4, False): 210.0}
    best, runs = place_within_reach(placer(table), [1, 2, 3, 4], freq_mhz=200)
    assert calls == [(1, 200, False), (2, 200, False), (3, 200, False), (4, 200, False)]
    assert best["seed"] == 4 and not best["tmg_ripup"] and len(runs) == 4
    calls.clear()
    # the best probe 177.9 MHz: the rip-up may reach 213.5 MHz, so it is aimed at the request
    table.update({(4, False): 160.0, (1, True, 200): 198.65, (2, True, 200): 194.63,
                  (3, True, 200): 200.76, (4, True, 200): 250.0})
    best, runs = place_within_reach(placer(table), [1, 2, 3, 4], freq_mhz=200)
    assert calls[4:] == [(1, 200, True), (2, 200, True), (3, 200, True)]
    assert best["seed"] == 3 and best["tmg_ripup"] and best["target_mhz"] == 200
    calls.clear()
    # asked for 250 (out of reach): aimed at 200 until a run meets that, then at 225
    table.update({(4, True, 225): 190.0})
    best, runs = place_within_reach(placer(table), [1, 2, 3, 4], freq_mhz=250)
    assert calls[4:] == [(1, 200, True), (2, 200, True), (3, 200, True), (4, 225, True)]
    assert [r["target_mhz"] for r in runs] == [250] * 4 + [200] * 3 + [225]
    assert best["fmax_mhz"] == 200.76
    calls.clear()
    # the probes low (165.9 MHz): aimed at 175; met, the next seeds are aimed at the request
    table = {(1, False): 159.1, (2, False): 165.9, (1, True, 175): 175.8,
             (2, True, 200): 201.0}
    best, runs = place_within_reach(placer(table), [1, 2], freq_mhz=200)
    assert calls[2:] == [(1, 175, True), (2, 200, True)] and best["fmax_mhz"] == 201.0
    calls.clear()
    # a probe better than every rip-up run stays the result
    best, _ = place_within_reach(placer({(1, False): 180.0, (1, True, 200): 170.0}), [1],
                                 freq_mhz=300)
    assert best == {"seed": 1, "target_mhz": 300, "tmg_ripup": False, "fmax_mhz": 180.0,
                    "nextpnr_wall_s": 1.0}
    assert calls == [(1, 300, False), (1, 200, True)]
    # the target: the request within reach, else the grid below the bound, never below A
    assert ripup_target(150, 140) == 150
    assert ripup_target(250, 177.9) == 200 == RIPUP_GRID_MHZ * 8
    assert ripup_target(500, 125.0) == 150 and ripup_target(500, 101.0) == 101
    assert ripup_target(500, 18.0) == 18
    with pytest.raises(ValueError, match="seeds must be"):
        place_within_reach(placer(table), [], freq_mhz=100)


def test_synth_cli_seed_options():
    from synth.cli import DEFAULT_SEEDS, _seeds, build_parser

    parse = build_parser().parse_args
    base = ["--target", "ecp5", "--design", "tsfimm"]
    assert _seeds(parse(base)) == tuple(range(1, DEFAULT_SEEDS + 1))
    assert _seeds(parse(base + ["--seeds", "1"])) == (1,)
    assert _seeds(parse(base + ["--seed", "7"])) == (7,)
    assert _seeds(parse(base + ["--seed", "7", "--seeds", "3"])) == (7,)
    with pytest.raises(ValueError, match="--seeds must be an integer from 1 to 100"):
        _seeds(parse(base + ["--seeds", "0"]))
    with pytest.raises(ValueError, match="--seed must be an integer >= 0"):
        _seeds(parse(base + ["--seed", "-1"]))


def test_ecp5_placer_timing_weight():
    from synth.ecp5 import PLACER_TIMING_WEIGHT, nextpnr_argv

    argv = nextpnr_argv(freq_mhz=100, seed=1, router="router2")
    assert argv[argv.index("--placer-heap-timingweight") + 1] == str(PLACER_TIMING_WEIGHT)
    assert "--placer-heap-timingweight" not in nextpnr_argv(freq_mhz=100, seed=1,
                                                            router="router2", timing_weight=None)
    with pytest.raises(ValueError, match="timing_weight must be an integer"):
        nextpnr_argv(freq_mhz=100, seed=1, router="router2", timing_weight=-1)


def test_synth_cli_rejects_a_bad_seed_option_in_one_line(capsys):
    from synth.cli import main

    for flag, value, what in (("--seeds", "0", "--seeds must be an integer from 1 to 100"),
                              ("--placer-timing-weight", "-3",
                               "--placer-timing-weight must be an integer from 0 to 1000")):
        with pytest.raises(SystemExit) as exc:
            main(["--target", "ecp5", "--design", "tsfimm", flag, value])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and what in err
