"""Virtex-6 timing estimate: longest path over hand-built netlists."""

import re

import pytest

from synth.tools import yosys_share_dir
from synth.v6_timing import DSP48E1_PS, FF_PS, cell_arcs, estimate

__all__ = []


def _cells_sim_arc(cell, arc):
    """Read one arc delay straight from cells_sim.v, independently of cell_arcs()."""
    with open(f"{yosys_share_dir()}/xilinx/cells_sim.v") as f:
        text = f.read()
    body = re.search(rf"^module {cell}\s*\(.*?^endmodule", text, re.M | re.S).group(0)
    return int(re.search(re.escape(arc) + r"\s*=\s*(\d+);", body).group(1))


def _ff(name, d, q):
    return name, {"type": "FDRE", "port_directions": {"C": "input", "CE": "input", "D": "input",
                                                      "R": "input", "Q": "output"},
                  "connections": {"C": [2], "CE": ["1"], "R": ["0"], "D": [d], "Q": [q]}}


def _lut2(name, a, b, o):
    return name, {"type": "LUT2", "port_directions": {"I0": "input", "I1": "input",
                                                      "O": "output"},
                  "connections": {"I0": [a], "I1": [b], "O": [o]}}


def _carry4(name, ci, s, co, o):
    return name, {"type": "CARRY4",
                  "port_directions": {"CI": "input", "CYINIT": "input", "DI": "input",
                                      "S": "input", "CO": "output", "O": "output"},
                  "connections": {"CI": [ci], "CYINIT": ["0"], "DI": ["0"] * 4, "S": s,
                                  "CO": co, "O": o}}


def _netlist(*cells):
    return {"modules": {"top": {"attributes": {"top": "00000000000000000000000000000001"},
                                "cells": dict(cells)}}}


def test_arcs_are_read_from_yosys_cells():
    arcs = cell_arcs()
    assert {"LUT6", "CARRY4", "MUXF7"} <= set(arcs)
    lut2 = {(a, b): d for a, _, b, _, d in arcs["LUT2"]}
    assert lut2[("I0", "O")] == _cells_sim_arc("LUT2", "(I0 => O)")


def test_ff_lut_ff_path():
    net = _netlist(_ff("r1", 10, 11), _ff("r2", 12, 13), _lut2("l", 11, 13, 14),
                   _ff("r3", 14, 15))
    lut = max(_cells_sim_arc("LUT2", "(I0 => O)"), _cells_sim_arc("LUT2", "(I1 => O)"))
    e0 = estimate(net, route_ps=0)
    assert e0["period_ns"] * 1000 == pytest.approx(FF_PS["clk_to_q"] + lut + FF_PS["setup"]["D"])
    e = estimate(net, route_ps=250)
    # two routed nets: FF -> LUT and LUT -> FF
    assert (e["period_ns"] - e0["period_ns"]) * 1000 == pytest.approx(500)
    assert e["levels"] == {"LUT2": 1}
    assert e["nets_on_path"] == 2
    assert e["fmax_mhz"] == pytest.approx(1000 / e["period_ns"], rel=1e-3)
    assert "ESTIMATE" in e["label"]


def test_carry_chain_uses_dedicated_routing():
    s = [30, 31, 32, 33]
    net = _netlist(_ff("r1", 1, 30), _ff("r2", 1, 31), _ff("r3", 1, 32), _ff("r4", 1, 33),
                   _carry4("c0", "0", s, [40, 41, 42, 43], [50, 51, 52, 53]),
                   _carry4("c1", 43, ["0", "0", "0", "0"], [60, 61, 62, 63], [70, 71, 72, 73]),
                   _ff("out", 73, 80))
    e0 = estimate(net, route_ps=0)
    e = estimate(net, route_ps=1000)
    # routed: FF -> c0.S and c1.O[3] -> FF; c0.CO[3] -> c1.CI is dedicated
    assert (e["period_ns"] - e0["period_ns"]) == pytest.approx(2.0)
    s_to_co3 = max(_cells_sim_arc("CARRY4", f"(S[{i}]   => CO[3])") for i in range(4))
    ci_to_o3 = _cells_sim_arc("CARRY4", "(CI     => O[3])")
    assert e0["period_ns"] * 1000 == pytest.approx(FF_PS["clk_to_q"] + s_to_co3 + ci_to_o3)
    assert e["levels"] == {"CARRY4": 2}


def test_dsp_with_output_register_starts_a_path():
    dsp = ("m", {"type": "DSP48E1",
                 "parameters": {"AREG": 0, "BREG": 0, "CREG": 0, "MREG": 0, "PREG": 1,
                                "USE_MULT": "MULTIPLY", "USE_DPORT": "FALSE"},
                 "port_directions": {"A": "input", "B": "input", "P": "output"},
                 "connections": {"A": [5], "B": [6], "P": [7]}})
    net = _netlist(_ff("ra", 1, 5), _ff("rb", 1, 6), dsp, _ff("rp", 7, 8))
    e = estimate(net, route_ps=0)
    table = DSP48E1_PS[("MULTIPLY", "FALSE")]
    a_req = dict(table["required"]["A"])["PREG"]
    p_arr = dict(table["arrival"]["P"])["PREG"]
    assert e["period_ns"] * 1000 == pytest.approx(max(FF_PS["clk_to_q"] + a_req, p_arr))


def test_combinational_loop_is_an_error():
    net = _netlist(_lut2("a", 10, 11, 12), _lut2("b", 12, 10, 11), _ff("r", 12, 10))
    with pytest.raises(ValueError, match="loop"):
        estimate(net)


def test_bad_route_delay():
    with pytest.raises(ValueError, match="route_ps"):
        estimate(_netlist(), route_ps=-1)


def test_no_path_is_an_error():
    with pytest.raises(ValueError, match="no register-to-register"):
        estimate(_netlist(_lut2("a", 10, 11, 12)))


def test_estimate_is_capped_at_the_dsp48e1_limit():
    from synth.v6_timing import DSP48E1_FMAX_MHZ, ROUTE_PS_HIGH, estimate_pair

    dsp = ("m", {"type": "DSP48E1",
                 "parameters": {"AREG": 1, "BREG": 1, "CREG": 0, "MREG": 1, "PREG": 1,
                                "USE_MULT": "MULTIPLY", "USE_DPORT": "FALSE"},
                 "port_directions": {"A": "input", "B": "input", "P": "output"},
                 "connections": {"A": [5], "B": [6], "P": [7]}})
    net = _netlist(_ff("ra", 1, 5), _ff("rb", 1, 6), dsp, _ff("rp", 7, 8))
    e = estimate(net, route_ps=0)
    assert e["uncapped_fmax_mhz"] > DSP48E1_FMAX_MHZ
    assert e["capped"] and e["fmax_mhz"] == DSP48E1_FMAX_MHZ
    assert e["period_ns"] == pytest.approx(1000 / DSP48E1_FMAX_MHZ, abs=1e-3)
    low, high = estimate_pair(net)
    assert high["route_ps_per_net"] == ROUTE_PS_HIGH
    assert high["uncapped_fmax_mhz"] < low["uncapped_fmax_mhz"]
    # no DSP48E1 in the netlist: no cap
    plain = estimate(_netlist(_ff("r1", 1, 2), _ff("r2", 2, 3)), route_ps=0)
    assert not plain["capped"] and plain["fmax_mhz"] > DSP48E1_FMAX_MHZ
