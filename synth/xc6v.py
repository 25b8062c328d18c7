"""Yosys ``synth_xilinx -family xc6v``: resource counts for the Virtex-6 xc6vlx240t.

NR counts flip-flops of every FD* kind, NLUT counts LUT1..LUT6, INV (an inverter occupies a
LUT1 in the vendor tools), LUT-RAM and shift-register LUTs, NMULT counts DSP48E1 slices. The
counts are Yosys's mapping, not ISE's: the vendor flow in ``synth/ise`` gives ISE's numbers.
"""

import json
import os
import re

from . import tools
from .devices import XC6VLX240T
from .netlist_check import write_command

__all__ = ["yosys_script", "parse_stat", "parse_rtl_stat", "dsp_registers", "run_xc6v",
           "FF_PREFIX", "LUT_TYPES"]

FF_PREFIX = "FD"
LUT_TYPES = frozenset({"LUT1", "LUT2", "LUT3", "LUT4", "LUT5", "LUT6", "INV"})
LUTRAM_PATTERN = re.compile(r"^(RAM\d+X\d+[SDQ]?|RAM\d+M|SRL16E?|SRLC16E|SRLC32E)$")


def yosys_script(top, *, verilog_file="design.v"):
    """Return the Yosys script of the flow (written next to the run's log, for reproduction)."""
    return "\n".join([
        f"read_verilog {verilog_file}",
        # RTL view first (register bits, multipliers) for the report; then the untouched design
        "design -save rtl",
        f"hierarchy -top {top}",
        "proc",
        "flatten",
        "opt_clean",
        "tee -q -o stat_rtl.json stat -width -json",
        "design -load rtl",
        f"synth_xilinx -family xc6v -top {top} -flatten",
        "tee -q -o stat.json stat -json",
        "write_json netlist.json",
        # the mapped design as Verilog, for the netlist check (synth.netlist_check)
        write_command(),
        "",
    ])


def parse_stat(stat):
    """Turn Yosys ``stat -json`` output (a dict) into NR, NLUT, NMULT, CARRY4 and a breakdown.

    Returns
    -------
    dict
        ``NR``, ``NLUT``, ``NMULT``, ``CARRY4``, ``LUTRAM``, ``cells`` (count by cell type) and the
        percentages ``PNR``, ``PNLUT``, ``PNMULT`` of the xc6vlx240t.
    """
    if "design" not in stat or "num_cells_by_type" not in stat["design"]:
        raise ValueError("stat must be the output of Yosys 'stat -json' with a 'design' entry")
    cells = {k: int(v) for k, v in stat["design"]["num_cells_by_type"].items()}
    nr = sum(v for k, v in cells.items() if k.startswith(FF_PREFIX))
    lutram = sum(v for k, v in cells.items() if LUTRAM_PATTERN.match(k))
    nlut = sum(v for k, v in cells.items() if k in LUT_TYPES) + lutram
    nmult = cells.get("DSP48E1", 0)
    out = {"NR": nr, "NLUT": nlut, "NMULT": nmult, "CARRY4": cells.get("CARRY4", 0),
           "LUTRAM": lutram, "cells": dict(sorted(cells.items()))}
    out.update(XC6VLX240T.percent(ff=nr, lut=nlut, mult=nmult))
    return out


_RTL_FF = re.compile(r"^\$_?(a|s|)?(dff|dffe|sdff|sdffe|sdffce|adffe|aldff|aldffe|dffsr|"
                     r"dffsre)_(\d+)$")
_RTL_MUL = re.compile(r"^\$mul_(\d+)$")


def parse_rtl_stat(stat):
    """Register bits and multipliers of the RTL (``stat -width -json`` after proc; flatten).

    Returns
    -------
    dict
        ``rtl_reg_bits`` (flip-flop bits before mapping), ``rtl_mul`` (number of ``$mul``
        cells), ``rtl_mul_widths`` ({output width: count}).
    """
    cells = stat["design"]["num_cells_by_type"]
    bits, muls, widths = 0, 0, {}
    for name, count in cells.items():
        m = _RTL_FF.match(name)
        if m:
            bits += int(m.group(3)) * int(count)
        m = _RTL_MUL.match(name)
        if m:
            muls += int(count)
            widths[int(m.group(1))] = widths.get(int(m.group(1)), 0) + int(count)
    return {"rtl_reg_bits": bits, "rtl_mul": muls, "rtl_mul_widths": dict(sorted(widths.items()))}


def _param(cell, name, default=0):
    value = cell.get("parameters", {}).get(name, default)
    if isinstance(value, str):
        return int(value, 2) if re.fullmatch(r"[01]+", value) else value
    return value


def dsp_registers(netlist):
    """Count DSP48E1 slices per internal register enabled (AREG, BREG, CREG, MREG, PREG).

    Yosys folds registers into the DSP48E1; those bits are not FD* cells and not in NR.
    """
    counts = {"AREG": 0, "BREG": 0, "CREG": 0, "MREG": 0, "PREG": 0, "MULTIPLY": 0}
    for module in netlist["modules"].values():
        for cell in module.get("cells", {}).values():
            if cell["type"] != "DSP48E1":
                continue
            for reg in ("AREG", "BREG", "CREG", "MREG", "PREG"):
                counts[reg] += int(_param(cell, reg, 0) not in (0, "0"))
            counts["MULTIPLY"] += int(_param(cell, "USE_MULT", "MULTIPLY") == "MULTIPLY")
    return counts


def run_xc6v(source, *, workdir, timeout_s=3600.0, timing=True):
    """Synthesise ``source`` for Virtex-6 with Yosys and return the result dictionary.

    Parameters
    ----------
    source : synth.source.Source
        Design (unwrapped: the timing estimate treats its ports as registered).
    workdir : str or os.PathLike
        Directory for the Verilog, the script, the log, ``stat.json`` and ``netlist.json``.
    timeout_s : float
        Limit on the Yosys run.
    timing : bool
        Also run the Virtex-6 timing estimate (:func:`synth.v6_timing.estimate`).
    """
    from .v6_timing import ROUTE_PS_HIGH, estimate

    os.makedirs(workdir, exist_ok=True)
    with open(os.path.join(workdir, "design.v"), "w") as f:
        f.write(source.verilog)
    with open(os.path.join(workdir, "xc6v.ys"), "w") as f:
        f.write(yosys_script(source.top))
    wall = tools.run_tool([tools.YOSYS, "-q", "-l", "xc6v.log", "xc6v.ys"], cwd=workdir,
                          log_path=os.path.join(workdir, "xc6v.stdout"), timeout_s=timeout_s)
    with open(os.path.join(workdir, "stat.json")) as f:
        stat = json.load(f)
    result = {"target": "xc6v", "top": source.top, **source.config}
    result.update(parse_stat(stat))
    with open(os.path.join(workdir, "stat_rtl.json")) as f:
        result.update(parse_rtl_stat(json.load(f)))
    with open(os.path.join(workdir, "netlist.json")) as f:
        netlist = json.load(f)
    result["dsp_registers"] = dsp_registers(netlist)
    result["device"] = XC6VLX240T.name
    result["tool"] = tools.yosys_version()
    result["flow"] = f"synth_xilinx -family xc6v -top {source.top} -flatten"
    result["yosys_wall_s"] = round(wall, 1)
    if timing:
        est = estimate(netlist, top=source.top)
        result["v6_estimate"] = est
        result["v6_estimate_ns"] = est["period_ns"]
        result["v6_estimate_mhz"] = est["fmax_mhz"]
        # the same ESTIMATE at the less flattering routing delay
        high = estimate(netlist, top=source.top, route_ps=ROUTE_PS_HIGH)
        result["v6_estimate_600"] = high
        result["v6_estimate_600_ns"] = high["period_ns"]
        result["v6_estimate_600_mhz"] = high["fmax_mhz"]
    return result
