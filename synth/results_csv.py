"""``reports/synth.csv``: one row per configuration, merged from xc6v and ECP5 runs."""

import csv
import os

__all__ = ["COLUMNS", "KEY", "DEFAULT_RULE_SET", "DEFAULT_CHANNELS", "DEFAULT_TUNABLE",
           "row_from_result", "merge", "read_rows", "write_rows"]

KEY = ("design", "arch", "N", "T", "rule_set", "channels", "tunable", "divider",
       "fmax_target_mhz", "fmax_target_device", "stages")

#: Key columns that are empty for the paper's configurations (the generator's defaults).
OPTION_KEY = ("divider", "fmax_target_mhz", "fmax_target_device", "stages")

#: ``rule_set`` of a row that does not say (rows measured before the column existed): the
#: full machine. The column is always written (``all`` or ``active``).
DEFAULT_RULE_SET = "all"

#: ``channels`` of a row that does not say (rows measured before the column existed): one
#: controller per core. The column is always written (``--channels C``, docs/channels.md).
DEFAULT_CHANNELS = 1

#: ``tunable`` of a row that does not say (rows measured before the column existed): every
#: constant fixed in the Verilog. The column is always written (``--tunable``, docs/tunable.md).
DEFAULT_TUNABLE = "none"

#: Key columns with a default (a missing cell reads as the default).
_DEFAULTS = {"rule_set": DEFAULT_RULE_SET, "channels": DEFAULT_CHANNELS,
             "tunable": DEFAULT_TUNABLE}

#: Columns in order. Empty cells mean "not run".
COLUMNS = [
    "design", "arch", "N", "T", "rules", "rule_set",
    # controllers time multiplexed on the core (--channels C) and where their state is kept
    # (the generator's meta state_memory: lutram or bram; empty without a state memory)
    "channels", "state_memory",
    # what the core's AXI4-Lite register bank retunes (--tunable, docs/tunable.md)
    "tunable",
    "latency", "generator",
    # generator options of the deep pipeline (empty: the paper's configuration)
    "divider", "fmax_target_mhz", "fmax_target_device", "stages",
    # the generator's own ESTIMATE for a --fmax row: the segment after which the slowest
    # stage ends, and 1000 / its delay (meta["placement"])
    "est_slowest_after", "est_fmax_mhz",
    # Yosys synth_xilinx -family xc6v (Virtex-6 xc6vlx240t): area
    "NR", "NLUT", "NMULT", "CARRY4", "PNR", "PNLUT", "PNMULT", "dsp_regs",
    "rtl_reg_bits", "rtl_mul",
    # Virtex-6 timing ESTIMATE (synth.v6_timing)
    "v6_estimate_ns", "v6_estimate_mhz", "v6_route_ps", "v6_path", "v6_estimate_600_mhz",
    "xc6v_wall_s", "xc6v_tool", "xc6v_verilog_sha",
    # netlist check of the xc6v netlist (synth.netlist_check): samples, mismatching cycles
    "netlist_samples", "netlist_mismatches",
    # Yosys synth_ecp5 + nextpnr-ecp5 on LFE5U-85F: post-route
    "fmax_ecp5_mhz", "ecp5_lut4", "ecp5_ff", "ecp5_ccu2c", "ecp5_mult18", "ecp5_dp16kd", "ecp5_wrapper",
    "ecp5_router", "ecp5_seed", "ecp5_wall_s", "ecp5_tool", "ecp5_verilog_sha",
    # the clock nextpnr placed the kept run for (empty: rows from before it was recorded, placed
    # for the request), and whether router2's timing-driven rip-up routed it
    "ecp5_place_target_mhz", "ecp5_tmg_ripup",
    # netlist check of the ECP5 netlist (the timing wrapper's, before nextpnr)
    "ecp5_netlist_samples", "ecp5_netlist_mismatches",
]

_INT_COLS = {"N", "T", "rules", "channels", "latency", "NR", "NLUT", "NMULT", "CARRY4", "ecp5_lut4",
             "v6_route_ps", "rtl_reg_bits", "rtl_mul",
             "ecp5_ff", "ecp5_ccu2c", "ecp5_mult18", "ecp5_dp16kd", "ecp5_seed", "netlist_samples",
             "netlist_mismatches", "ecp5_netlist_samples", "ecp5_netlist_mismatches"}
_FLOAT_COLS = {"PNR", "PNLUT", "PNMULT", "v6_estimate_ns", "v6_estimate_mhz",
               "v6_estimate_600_mhz", "fmax_target_mhz",
               "xc6v_wall_s", "fmax_ecp5_mhz", "ecp5_wall_s", "est_fmax_mhz",
               "ecp5_place_target_mhz"}


def row_from_result(result, *, rules=None):
    """CSV cells from one ``python -m synth --json`` result."""
    row = {k: result[k] for k in KEY if k not in OPTION_KEY and k not in _DEFAULTS}
    row["rule_set"] = result.get("rule_set") or DEFAULT_RULE_SET
    row["channels"] = int(result.get("channels") or DEFAULT_CHANNELS)
    row["state_memory"] = result.get("state_memory")
    row["tunable"] = result.get("tunable") or DEFAULT_TUNABLE
    for k in OPTION_KEY:
        v = result.get(k)
        row[k] = " ".join(v) if isinstance(v, (list, tuple)) else v
    if result.get("latency") is not None:
        row["latency"] = result["latency"]
    if rules is not None:
        row["rules"] = rules
    if result.get("generator"):
        row["generator"] = result["generator"]
    pl = result.get("placement")
    if pl and result.get("fmax_target_mhz") is not None:
        row["est_slowest_after"] = pl.get("estimated_slowest_stage_after")
        row["est_fmax_mhz"] = pl.get("estimated_fmax_mhz")
    if result["target"] == "xc6v":
        row.update({k: result[k] for k in ("NR", "NLUT", "NMULT", "CARRY4")})
        row.update({k: result[k] for k in ("rtl_reg_bits", "rtl_mul") if k in result})
        row.update({k: round(result[k], 4) for k in ("PNR", "PNLUT", "PNMULT")})
        d = result.get("dsp_registers", {})
        row["dsp_regs"] = " ".join(f"{k}={d[k]}" for k in ("AREG", "BREG", "MREG", "PREG")
                                   if k in d)
        if "v6_estimate" in result:
            row["v6_estimate_ns"] = result["v6_estimate_ns"]
            row["v6_estimate_mhz"] = result["v6_estimate_mhz"]
            row["v6_route_ps"] = result["v6_estimate"]["route_ps_per_net"]
            row["v6_path"] = " ".join(f"{k}={v}" for k, v in
                                      result["v6_estimate"]["levels"].items())
        if "v6_estimate_600_mhz" in result:
            row["v6_estimate_600_mhz"] = result["v6_estimate_600_mhz"]
        row["xc6v_wall_s"] = result["yosys_wall_s"]
        row["xc6v_verilog_sha"] = result.get("verilog_sha")
        row["xc6v_tool"] = result["tool"]
    else:
        row.update({"fmax_ecp5_mhz": result["fmax_mhz"], "ecp5_lut4": result["lut4"],
                    "ecp5_ff": result["ff"], "ecp5_ccu2c": result["ccu2c"],
                    "ecp5_mult18": result["mult18"],
                    # block RAM (results written before the count had its own key: Yosys's
                    # cell list)
                    "ecp5_dp16kd": result.get("dp16kd",
                                              result.get("yosys_cells", {}).get("DP16KD", 0)),
                    "ecp5_wrapper": result["wrapper"],
                    "ecp5_router": result["router"], "ecp5_seed": result["seed"],
                    "ecp5_wall_s": round(result["yosys_wall_s"] + result["nextpnr_wall_s"], 1),
                    "ecp5_tool": result["tool"], "ecp5_verilog_sha": result.get("verilog_sha")})
        if result.get("place_target_mhz") is not None:
            # the kept run, as synth.ecp5 chose it: its seed, target and Fmax
            kept = next(r for r in result["seed_runs"] if r["seed"] == result["seed"]
                        and r["target_mhz"] == result["place_target_mhz"]
                        and r["fmax_mhz"] == result["fmax_mhz"])
            row["ecp5_place_target_mhz"] = result["place_target_mhz"]
            row["ecp5_tmg_ripup"] = "yes" if kept["tmg_ripup"] else "no"
    nc = result.get("netlist_check")
    if nc:
        prefix = "" if result["target"] == "xc6v" else "ecp5_"
        row[f"{prefix}netlist_samples"] = nc["samples"]
        row[f"{prefix}netlist_mismatches"] = nc["mismatches"]
    return row


def _key(row):
    def cell(k):
        v = row.get(k)
        if k in _DEFAULTS:
            return str(v or _DEFAULTS[k])
        if v in (None, ""):
            return ""
        return f"{float(v):g}" if k == "fmax_target_mhz" else str(v)
    return tuple(cell(k) for k in KEY)


def merge(rows, new):
    """Merge ``new`` into ``rows`` (same configuration: the new cells win); returns a new list."""
    out = [dict(r) for r in rows]
    for r in out:
        if _key(r) == _key(new):
            r.update({k: v for k, v in new.items() if v not in (None, "")})
            return out
    out.append(dict(new))
    return out


def _convert(row):
    out = {}
    for k, v in row.items():
        if v in (None, ""):
            out[k] = _DEFAULTS.get(k)
        elif k in _INT_COLS:
            out[k] = int(float(v))
        elif k in _FLOAT_COLS:
            out[k] = float(v)
        else:
            out[k] = v
    return out


def read_rows(path):
    """Rows of the CSV with numbers converted (missing cells are None); [] if no file."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        rows = [_convert(r) for r in csv.DictReader(f)]
    for r in rows:
        for k, v in _DEFAULTS.items():
            r.setdefault(k, v)
    return rows


def _order(row):
    return ({"tsfimm": 0, "fuzzypi": 1, "fuzzypi3": 2}.get(row["design"], 3),
            {"oneshot": 0, "pipeline": 1}.get(row["arch"], 2), int(row["N"]), int(row["T"]),
            str(row.get("rule_set") or DEFAULT_RULE_SET) != DEFAULT_RULE_SET,
            row.get("fmax_target_device") or "", float(row.get("fmax_target_mhz") or 0),
            row.get("divider") or "", int(row.get("channels") or DEFAULT_CHANNELS),
            str(row.get("tunable") or DEFAULT_TUNABLE) != DEFAULT_TUNABLE)


def write_rows(path, rows):
    """Write rows sorted by design, arch, N, T (atomically: temp file then rename)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        for r in sorted(rows, key=_order):
            r = dict(r, **{k: r.get(k) or v for k, v in _DEFAULTS.items()})
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    os.replace(tmp, path)
