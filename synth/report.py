"""``python -m synth.report``: sweep (optional, resumable) and ``reports/synth.md``.

Without ``--sweep`` the report is rebuilt from the existing CSV; no tool runs. With ``--sweep``
the configurations of the paper's Tables 1-4 (read from paper_results.csv) are synthesised for
Virtex-6 (Yosys) and, at N in {8, 16} and T = 10, placed and routed on ECP5, on ``--jobs``
workers; runs already in the CSV are skipped.
"""

import argparse
import json
import datetime
import os
import platform
import sys

from . import paper
from .devices import XC6VLX240T
from .fits import fit_plane, plot_plane
from .results_csv import OPTION_KEY, merge, read_rows, row_from_result, write_rows
from .v6_timing import DSP48E1_FMAX_MHZ, MODEL_NAME, ROUTE_PS_HIGH

__all__ = ["render", "write_report", "main", "DEFAULT_RULES", "stale_placements",
           "is_channel_row"]

_PNG_PREFIX = "synth_plane"

#: Rules of the paper's controller (7 x 7 membership functions), used when a row has none.
DEFAULT_RULES = 49

_TABLES = (("tab1", "tsfimm", "oneshot", "Table 1: TS-FIMM-OS"),
           ("tab2", "tsfimm", "pipeline", "Table 2: TS-FIMM-P"),
           ("tab3", "fuzzypi", "oneshot", "Table 3: Fuzzy-PI-OS (T = 10)"),
           ("tab4", "fuzzypi", "pipeline", "Table 4: Fuzzy-PI-P (T = 10)"))


def _f(v, fmt="{:g}"):
    return "" if v is None else fmt.format(v)


def _ratio(a, b):
    return "" if a is None or b in (None, 0) else f"{a / b:.2f}"


def _msps_v6(row):
    return row.get("v6_estimate_mhz")


def _machine():
    from golden.machine import cpu_model

    return f"{cpu_model()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def _tools(rows, col):
    return sorted({r[col] for r in rows if r.get(col)}) or ["(not run)"]


def _netlist_summary(rows):
    """How many rows the netlist check covers, and their mismatching cycles."""
    parts = []
    for target, prefix, done in (("xc6v", "", "NLUT"), ("ECP5", "ecp5_", "fmax_ecp5_mhz")):
        measured = [r for r in rows if r.get(done) not in (None, "")]
        checked = [r for r in measured if r.get(f"{prefix}netlist_samples") not in (None, "")]
        bad = sum(int(r.get(f"{prefix}netlist_mismatches") or 0) for r in checked)
        parts.append(f"{len(checked)} of {len(measured)} {target} rows checked, {bad} "
                     "mismatching cycles")
    return "; ".join(parts) + " (empty cells: measured before the check existed)"


def _provenance(rows):
    return [
        "## Where each column comes from",
        "",
        "| columns | tool | device | kind |",
        "|---|---|---|---|",
        f"| NR, NLUT, NMULT, CARRY4, PNR, PNLUT, PNMULT | {'; '.join(_tools(rows, 'xc6v_tool'))}"
        f", `synth_xilinx -family xc6v -flatten`, `stat -json` | {XC6VLX240T.name} "
        f"({XC6VLX240T.ff:,} FF, {XC6VLX240T.lut:,} LUT, {XC6VLX240T.mult} DSP48E1) | "
        "Yosys technology mapping (not ISE) |",
        f"| v6 t_s, v6 Rs (ESTIMATE) | `synth.v6_timing` on the same Yosys netlist | "
        f"Virtex-6 cells, delays of Yosys's Xilinx models | **estimate**: {MODEL_NAME} |",
        f"| ECP5 Fmax, LUT4, FF, MULT18X18D | {'; '.join(_tools(rows, 'ecp5_tool'))}, "
        "`synth_ecp5`, `nextpnr-ecp5 --85k --package CABGA381 --router router2 "
        "--timing-allow-fail` | Lattice LFE5U-85F | post-route measurement; inputs "
        "registered by the timing wrapper (`synth/wrapper.py`), wrapper FFs excluded |",
        "| paper columns | `golden/data/paper_results.csv` (read at run time) | xc6vlx240t-1ff1156, ISE | "
        "the paper's Tables 1-4 |",
        "| netlist_samples, netlist_mismatches (xc6v); ecp5_netlist_samples, "
        "ecp5_netlist_mismatches (`synth.netlist_check`) | the netlist Yosys wrote "
        "(`write_verilog -noattr`) with Yosys's cell models (ECP5: and "
        "`hdl_gen/models/MULT18X18D.v`), Verilator, the bulk harness | the mapped netlist | "
        f"cycles that differ from the golden model on random samples; {_netlist_summary(rows)} |",
        "",
        "NLUT counts LUT1-LUT6, INV (a LUT1 in the vendor tools) and LUT-RAM/SRL; NR counts "
        "flip-flops of every FD* kind. Registers that Yosys folds into DSP48E1 slices "
        "(column `dsp_regs`: slices with AREG/BREG/MREG/PREG set) are not FD* cells and are "
        "not in NR.",
        "",
    ]


def _paper_tables(rows, prows):
    out = []
    for table, design, arch, title in _TABLES:
        pr = [r for r in prows if r["table"] == table]
        out += [f"## {title}", "",
                "| N | T | NR | paper | ours/paper | NLUT | paper | ours/paper | NMULT | paper |"
                " CARRY4 | v6 t_s ns (est.) | paper t_s | v6 Rs Msps (est.) | paper Rs |"
                " ours/paper |"
                " ECP5 Fmax MHz |",
                "|" + "---|" * 17]
        for p in pr:
            r = next((x for x in rows if (x["design"], x["arch"], x["N"], x["T"]) ==
                      (design, arch, p["N"], p["T"])), {})
            rs = r.get("v6_estimate_mhz")
            out.append(
                f"| {p['N']} | {p['T']} | {_f(r.get('NR'))} | {p['NR']} | "
                f"{_ratio(r.get('NR'), p['NR'])} | {_f(r.get('NLUT'))} | {p['NLUT']} | "
                f"{_ratio(r.get('NLUT'), p['NLUT'])} | {_f(r.get('NMULT'))} | {p['NMULT']} | "
                f"{_f(r.get('CARRY4'))} | {_f(r.get('v6_estimate_ns'))} | {p['ts_ns']:g} | "
                f"{_f(rs)} | {p['Rs_Msps']:g} | {_ratio(rs, p['Rs_Msps'])} | "
                f"{_f(r.get('fmax_ecp5_mhz'))} |")
        missing = sum(1 for p in pr if not any(
            (x["design"], x["arch"], x["N"], x["T"]) == (design, arch, p["N"], p["T"])
            and x.get("NLUT") is not None for x in rows))
        if missing:
            out.append("")
            out.append(f"{missing} of {len(pr)} configurations not synthesised yet "
                       "(empty cells).")
        out.append("")
    return out


def _active(active, rows, prows):
    """The active-rule rows (``--rules active``) beside the full machine and the paper."""
    if not active:
        return []
    out = ["## Active-rule TS-FIMM (`--rules active`) beside the full machine and the paper", "",
           "`--rules active` computes only the (at most 4) rules that can fire "
           "(`hdl_gen.general_active.ActiveGeneralTSFIM`); its output is the full machine's, bit for bit. "
           "`all` is the full machine with the same options (this CSV), `paper` the paper's "
           "Tables 1-4 (binary32, no `--fmax`). Each row comes from the `python -m synth` "
           "command of its configuration with `--rules active` added.", "",
           "| design | arch | N | T | divider | requested MHz | latency | NR | NLUT | NLUT all | "
           "NLUT paper | NLUT / all | NLUT / paper | NMULT | NMULT all | v6 MHz (est.) | "
           "ECP5 Fmax MHz | ECP5 LUT4 | ECP5 Fmax all |", "|" + "---|" * 19]
    opts = ("design", "arch", "N", "T", "divider", "fmax_target_mhz", "fmax_target_device",
            "stages")
    for r in active:
        full = next((x for x in rows if all((x.get(k) or None) == (r.get(k) or None)
                                            for k in opts)), {})
        plain = not is_deep(r)
        p = (paper.paper_row(prows, r["design"], r["arch"], r["N"], r["T"]) or {}) if plain \
            else {}
        pl = int(p["NLUT"]) if p.get("NLUT") not in (None, "") else None
        req = r.get("fmax_target_mhz")
        out.append(f"| {r['design']} | {r['arch']} | {r['N']} | {r['T']} | "
                   f"{r.get('divider') or 'binary32'} | "
                   f"{'' if req is None else f'{req:g} ' + str(r.get('fmax_target_device'))} | "
                   f"{_f(r.get('latency'))} | {_f(r.get('NR'))} | {_f(r.get('NLUT'))} | "
                   f"{_f(full.get('NLUT'))} | {_f(pl)} | "
                   f"{_ratio(r.get('NLUT'), full.get('NLUT'))} | {_ratio(r.get('NLUT'), pl)} | "
                   f"{_f(r.get('NMULT'))} | {_f(full.get('NMULT'))} | "
                   f"{_f(_msps_v6(r))} | {_f(r.get('fmax_ecp5_mhz'))} | "
                   f"{_f(r.get('ecp5_lut4'))} | {_f(full.get('fmax_ecp5_mhz'))} |")
    return out + [""]


def _others(rows, prows):
    extra = [r for r in rows if paper.paper_row(prows, r["design"], r["arch"], r["N"], r["T"])
             is None]
    if not extra:
        return []
    out = ["## Configurations outside the paper's tables", "",
           "| design | arch | N | T | NR | NLUT | NMULT | CARRY4 | v6 t_s ns (est.) | "
           "v6 Rs Msps (est.) | ECP5 Fmax MHz |", "|" + "---|" * 11]
    for r in extra:
        out.append(f"| {r['design']} | {r['arch']} | {r['N']} | {r['T']} | {_f(r.get('NR'))} | "
                   f"{_f(r.get('NLUT'))} | {_f(r.get('NMULT'))} | {_f(r.get('CARRY4'))} | "
                   f"{_f(r.get('v6_estimate_ns'))} | {_f(r.get('v6_estimate_mhz'))} | "
                   f"{_f(r.get('fmax_ecp5_mhz'))} |")
    return out + [""]


def _explain(rows):
    out = ["## Why NMULT and NR are what they are", "",
           "**NMULT.** A DSP48E1 multiplies a 25-bit by an 18-bit signed operand. Each rule's "
           "product a_g = o_g x z_g (o_g unsigned N+1 bits, i.e. N+2 bits as a signed operand; "
           "z_g signed) is one `$mul` cell of the RTL (`rtl_mul`) and maps to one DSP48E1 while "
           "both operands fit those ports, to several slices beyond. Multiplications by "
           "constants (the membership slopes, A_g, B_g) are shift-and-add logic in LUTs and "
           "carry chains; the binary32 divider and the conversions use no multiplier. So "
           "NMULT = rules as long as each product fits one slice.", "",
           "**NR.** `rtl_reg_bits` counts the flip-flop bits of the RTL before mapping: the "
           "output register (vd, out_valid) in a one-shot variant, plus the stage registers "
           "of the pipelined one and the Fuzzy-PI state e(n-1), r(n-1). NR is what is left as "
           "FD* cells after Yosys folds registers that feed or leave a multiplier into its "
           "DSP48E1 (AREG/BREG/MREG/PREG, column `dsp_regs`) and removes constant or "
           "duplicate bits. ISE counts the same registers differently (it also packs some "
           "into DSP48E1 and IOBs), so NR is the column least comparable with the paper.", "",
           "**Fuzzy-PI at small N.** x0 = sat(Kp ed) with Kp = 2000 and ed a multiple of "
           "2^-N: when 2000 2^-N >= 1 (N <= 10) every nonzero ed saturates x0, so x0 takes "
           "three values and Yosys removes most of the x0 membership logic. A Fuzzy-PI can then "
           "map to fewer LUTs than the TS-FIMM alone at the same N.", "",
           "| design | arch | N | T | NMULT | rtl_mul | NMULT / rules | NR | rtl_reg_bits | "
           "dsp_regs | latency | cells on the v6 critical path (est.) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.get("NMULT") is None:
            continue
        rules = r.get("rules") or DEFAULT_RULES
        out.append(f"| {r['design']} | {r['arch']} | {r['N']} | {r['T']} | {r['NMULT']} | "
                   f"{_f(r.get('rtl_mul'))} | {r['NMULT'] / rules:.2f} | {r['NR']} | "
                   f"{_f(r.get('rtl_reg_bits'))} | {r.get('dsp_regs') or ''} | "
                   f"{_f(r.get('latency'))} | {r.get('v6_path') or ''} |")
    out.append("")
    return out


def _fits(rows, prows, outdir, png_prefix):
    out = ["## Plane fits (paper eqs. 16-19) on our data", "",
           "z = a + b N + c T by least squares over the TS-FIMM rows. The rows marked paper "
           "are the same fit recomputed from paper_results.csv; they differ from the "
           "coefficients printed in the paper (whose T coefficients are ~0 although its NLUT "
           "grows with T).", "",
           "| variant | quantity | source | a | b | c | R² | points | PNG |",
           "|---|---|---|---|---|---|---|---|---|"]
    for arch in ("oneshot", "pipeline"):
        ours = [r for r in rows if r["design"] == "tsfimm" and r["arch"] == arch]
        theirs = [p for p in prows if p["design"] == "tsfimm" and p["arch"] == arch]
        series = [
            ("NLUT", "Yosys xc6v", ours, "NLUT"),
            ("Rs (Msps)", "v6 ESTIMATE", ours, "v6_estimate_mhz"),
            ("Rs (Msps)", "ECP5 post-route", ours, "fmax_ecp5_mhz"),
            ("NLUT", "paper", theirs, "NLUT"),
            ("Rs (Msps)", "paper", theirs, "Rs_Msps"),
        ]
        for qty, source, data, col in series:
            pts = [(d["N"], d["T"], d[col]) for d in data if d.get(col) is not None]
            fit = fit_plane(*zip(*pts)) if pts else None
            png = ""
            if fit is not None and source != "paper":
                name = (f"{png_prefix}_{arch}_{col}.png")
                plot_plane(os.path.join(outdir, name), *zip(*pts), fit,
                           title=f"TS-FIMM {arch}: {qty} ({source})", zlabel=qty)
                png = f"![]({name})"
            if fit is None:
                out.append(f"| TS-FIMM {arch} | {qty} | {source} | | | | | {len(pts)} | "
                           "not enough points for a plane |")
            else:
                out.append(f"| TS-FIMM {arch} | {qty} | {source} | {fit['a']:.4g} | "
                           f"{fit['b']:.4g} | {fit['c']:.4g} | {fit['r2']:.4f} | "
                           f"{fit['points']} | {png} |")
    flat = _t_independent(rows)
    if flat:
        out += ["", f"Our NLUT does not change with T at N = {', '.join(map(str, flat))}: the "
                "paper's controller has constants that are exact from T = 2 (docs/spec.md §3), so T "
                "does not change its hardware and c is ~0."]
    out.append("")
    return out


def _t_independent(rows):
    """N values where NLUT is the same for every T synthesised (at least two T)."""
    by_n = {}
    for r in rows:
        if r["design"] == "tsfimm" and r.get("NLUT") is not None:
            by_n.setdefault((r["arch"], r["N"]), set()).add((r["T"], r["NLUT"]))
    flat = sorted({n for (_, n), v in by_n.items()
                   if len(v) >= 2 and len({nl for _, nl in v}) == 1})
    return flat


def _throughput(rows, prows):
    out = ["## Throughput", "",
           "Every variant takes one sample per clock (II = 1), so Msps = Fmax and Mflips = "
           "rules x Msps (paper §7.1). Speed-up = P over OS of the same design, N and T, on "
           "the same device (v6: estimate; ECP5: post-route; paper: its Tables).", "",
           "| design | N | T | arch | v6 Msps (est.) | v6 Mflips (est.) | ECP5 Msps | "
           "ECP5 Mflips | paper Msps | paper Mflips |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    speed = []
    keys = sorted({(r["design"], r["N"], r["T"]) for r in rows},
                  key=lambda k: ({"tsfimm": 0}.get(k[0], 1), k[1], k[2]))
    for d, n, t in keys:
        byarch = {}
        for arch in ("oneshot", "pipeline"):
            r = next((x for x in rows if (x["design"], x["arch"], x["N"], x["T"]) ==
                      (d, arch, n, t)), None)
            p = paper.paper_row(prows, d, arch, n, t)
            if r is None:
                continue
            rules = r.get("rules") or DEFAULT_RULES
            v6, ec = r.get("v6_estimate_mhz"), r.get("fmax_ecp5_mhz")
            pm = p["Rs_Msps"] if p else None
            byarch[arch] = (v6, ec, pm)
            out.append(f"| {d} | {n} | {t} | {arch} | {_f(v6)} | "
                       f"{_f(None if v6 is None else rules * v6, '{:.1f}')} | {_f(ec)} | "
                       f"{_f(None if ec is None else rules * ec, '{:.1f}')} | {_f(pm)} | "
                       f"{_f(None if pm is None else rules * pm, '{:.1f}')} |")
        if len(byarch) == 2:
            os_, p_ = byarch["oneshot"], byarch["pipeline"]
            speed.append(f"| {d} | {n} | {t} | {_ratio(p_[0], os_[0])} | "
                         f"{_ratio(p_[1], os_[1])} | {_ratio(p_[2], os_[2])} |")
    out += ["", "The pipelined variant registers the inputs, the MFM and the OM outputs; its "
            "last segment still holds the WM products, the adder trees, FP2F, the "
            "combinational binary32 divider and F2FP (the cells of the critical path are in "
            "the NR/NMULT table above), so P over OS stays small where that segment dominates.",
            "", "| design | N | T | P/OS v6 (est.) | P/OS ECP5 | P/OS paper |",
            "|---|---|---|---|---|---|"] + speed + [""]
    return out


def _power(rows, prows):
    refs = paper.load_power_references()
    out = ["## Dynamic-power saving S_d (paper §7.3, recomputed)", "",
           "S_d = N_g,ref F_ref^3 / (N_g,work F_work^3) with N_g = NLC + NMULT and F_work = "
           "Rs (II = 1). The reference works' N_g,ref and F_ref are read from the paper's "
           "dynamic-power table. Our N_g uses NLUT (Yosys xc6v) + NMULT in place of NLC; "
           "F_work is the v6 ESTIMATE or the ECP5 post-route Fmax; the paper column applies "
           "the same formula to its own Tables (NLUT + NMULT, Rs). S_d compares different "
           "devices and processes, as the paper does; it is a rough figure of merit, not a "
           "power measurement. The paper's printed S_d values do not all follow from its own "
           "formula and Tables (its F_work column holds the reference works' Msps); the last "
           "column shows what the formula gives.", "",
           "| reference | FPGA | N_g,ref | F_ref MHz | variant | N | T | N_g ours | "
           "S_d (v6 est.) | S_d (ECP5) | N_g paper | S_d (paper numbers) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for ref in refs:
        for (design, arch), variant in paper.VARIANTS.items():
            for n in (8, 16):
                t = 10
                r = next((x for x in rows if (x["design"], x["arch"], x["N"], x["T"]) ==
                          (design, arch, n, t)), None)
                p = paper.paper_row(prows, design, arch, n, t)
                num = ref["Ng_ref"] * ref["Fclk_ref_mhz"] ** 3

                def sd(ng, f):
                    return "" if ng is None or not f else f"{num / (ng * f ** 3):.3g}"
                ng = None if r is None or r.get("NLUT") is None else r["NLUT"] + r["NMULT"]
                png = None if p is None else p["NLUT"] + p["NMULT"]
                out.append(f"| {ref['ref']} | {ref['fpga']} | {ref['Ng_ref']:g} | "
                           f"{ref['Fclk_ref_mhz']:g} | {variant} | {n} | {t} | {_f(ng)} | "
                           f"{sd(ng, r and r.get('v6_estimate_mhz'))} | "
                           f"{sd(ng, r and r.get('fmax_ecp5_mhz'))} | {_f(png)} | "
                           f"{sd(png, p and p['Rs_Msps'])} |")
    out.append("")
    return out


def is_deep(row):
    """A row measured with the deep-pipeline options (divider, fmax, target, stages)."""
    return any(row.get(k) not in (None, "") for k in OPTION_KEY)


def synth_command(row, target):
    """The ``python -m synth`` command that produces the ``target`` cells of a deep row."""
    cmd = [f"python -m synth --target {target} --design {row['design']} --arch {row['arch']}"]
    if row.get("fmax_target_mhz") not in (None, ""):
        if row.get("fmax_target_device") != target:
            return None
        cmd.append(f"--fmax {float(row['fmax_target_mhz']):g}")
    elif row.get("stages"):
        cmd.append(f"--stages {','.join(str(row['stages']).split())}")
    if row.get("divider") not in (None, "", "binary32"):
        cmd.append(f"--divider {row['divider']}")
    cmd.append(f"--n {row['N']} --t {row['T']} --json")
    return " ".join(cmd)


def stale_placements(rows):
    """The rows measured with ``--fmax`` whose cuts are no longer the ones the generator
    places for their command (the delay model changed since they were measured)."""
    from hdl_gen.generate import place_controller

    out = []
    for r in rows:
        if r.get("fmax_target_mhz") in (None, ""):
            continue
        pl = place_controller(r["design"], n=int(r["N"]), t=int(r["T"]),
                              rules=r.get("rule_set") or "all",
                              divider=r.get("divider") or "binary32",
                              target=r["fmax_target_device"], fmax=float(r["fmax_target_mhz"]))
        if " ".join(pl.stages) != str(r.get("stages") or ""):
            out.append(r)
    return out


def _oneshot_of(rows, row, col):
    r = next((x for x in rows if not is_deep(x) and x["arch"] == "oneshot" and
              (x["design"], x["N"], x["T"]) == (row["design"], row["N"], row["T"])), None)
    return None if r is None else r.get(col)


def _deep(rows):
    deep = [r for r in rows if is_deep(r)]
    out = ["## Deep pipeline", "",
           "Rows generated with `--arch pipeline --fmax F --target D` (the generator places the "
           "register cuts from its own per-target delay model, `hdl_gen.timing`; the placement, "
           "latency and estimated slowest stage are in the generated JSON) and `--divider "
           "binary32|fixed`. Each row is produced by exactly the `python -m synth` command "
           "shown (default router and placer options; on ECP5 `--fmax` is also nextpnr's target "
           "clock, and rows measured since the seed sweep are the best of nextpnr seeds 1 to 4 "
           "tried until one met the clock, the `ecp5_seed` column naming it; rows measured "
           "since the rip-up was aimed within reach place the seeds without `--tmg-ripup` "
           "first: synth/README.md, \"Seeds and placer options\"). "
           "Requested = the `--fmax` the cuts were placed for; achieved = the ECP5 post-route "
           "Fmax (measured) or the Virtex-6 ESTIMATE at 300 and at "
           f"{ROUTE_PS_HIGH} ps per net, capped at the DSP48E1 limit {DSP48E1_FMAX_MHZ:g} MHz "
           "(Xilinx DS152, speed grade -1). Speed-up = achieved Fmax over the one-shot row of "
           "the same design, N and T on the same device and flow (one sample per clock in both, "
           "so Msps = MHz). Machine: a shared, loaded 2-core x86_64 Linux machine (rows "
           "measured over several runs; the CPU model is not recorded per row); tools in the "
           "provenance table above.", ""]
    if not deep:
        return out + ["(no deep-pipeline row measured yet)", ""]
    ec = [r for r in deep if r.get("fmax_ecp5_mhz") is not None]
    out += ["### ECP5 (LFE5U-85F), post-route", "",
            "| design | N | T | divider | requested MHz | achieved MHz | achieved / requested | "
            "latency | LUT4 | FF | MULT18 | speed-up over OS | command |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in ec:
        req = r.get("fmax_target_mhz")
        got = r.get("fmax_ecp5_mhz")
        os_ = _oneshot_of(rows, r, "fmax_ecp5_mhz")
        out.append(f"| {r['design']} | {r['N']} | {r['T']} | {r.get('divider') or 'binary32'} "
                   f"| {_f(req)} | {_f(got)} | {_ratio(got, req)} | {_f(r.get('latency'))} | "
                   f"{_f(r.get('ecp5_lut4'))} | {_f(r.get('ecp5_ff'))} | "
                   f"{_f(r.get('ecp5_mult18'))} | {_ratio(got, os_)} | "
                   f"`{synth_command(r, 'ecp5') or ''}` |")
    v6 = [r for r in deep if r.get("NLUT") is not None]
    out += ["", "### Virtex-6 (xc6vlx240t): Yosys area and the timing ESTIMATE", "",
            "| design | N | T | divider | requested MHz | est. MHz 300 ps | est. MHz "
            f"{ROUTE_PS_HIGH} ps | NLUT | NR | NMULT | DSP regs | latency | "
            "speed-up over OS (est., 300 ps) | command |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in v6:
        got = r.get("v6_estimate_mhz")
        os_ = _oneshot_of(rows, r, "v6_estimate_mhz")
        out.append(f"| {r['design']} | {r['N']} | {r['T']} | {r.get('divider') or 'binary32'} "
                   f"| {_f(r.get('fmax_target_mhz'))} | {_f(got)} | "
                   f"{_f(r.get('v6_estimate_600_mhz'))} | {_f(r.get('NLUT'))} | "
                   f"{_f(r.get('NR'))} | {_f(r.get('NMULT'))} | {r.get('dsp_regs') or ''} | "
                   f"{_f(r.get('latency'))} | {_ratio(got, os_)} | "
                   f"`{synth_command(r, 'xc6v') or ''}` |")
    notes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reports",
                         "synth_deep_notes.md")
    if os.path.exists(notes):
        # the hand-written reading of the rows (goals, limits, missing rows)
        with open(notes) as f:
            out += ["", f.read().rstrip()]
    return out + [""]


def _dsp_key(row):
    return (row["design"], row.get("fmax_target_device"), row.get("fmax_target_mhz"),
            row.get("divider") or "binary32", row["N"], row.get("rule_set") or "all")


def _dsp(rows):
    """The rows of ``python -m synth.deep_sweep --table dsp`` (registered DSP blocks)."""
    from .deep_sweep import DSP_CURVE, DSP_GOAL

    goals = {"ecp5": {("active", "fixed"): 200, ("all", "fixed"): 150,
                      ("active", "binary32"): 150},
             "xc6v": {("active", "fixed"): 300, ("all", "fixed"): 250}}
    goal_keys = {(d, t, float(f), v, n, r) for d, t, f, v, n, r in DSP_GOAL}
    order = {(d, t, float(f), v, n, r): i for i, (d, t, f, v, n, r)
             in enumerate(DSP_GOAL + DSP_CURVE)}
    placed = [r for r in rows if r.get("fmax_target_mhz") is not None]
    stale = stale_placements(placed)
    # rows whose cuts the generator still places for their command: these measurements;
    # the others were measured before (the older ECP5 rows compared below)
    sel = sorted((r for r in placed if _dsp_key(r) in order
                  and all(r is not x for x in stale)), key=lambda r: order[_dsp_key(r)])
    out = ["## Deep pipeline through registered DSP blocks", "",
           "The rows of `python -m synth.deep_sweep --table dsp` (ECP5: each rule's product in "
           "a MULT18X18D with its input, pipeline and output registers (`hdl_gen/dsp.py`), the cuts placed by the "
           "generator's delay model for the requested clock). Each row is produced by exactly "
           "the command shown; on ECP5 `--fmax` is also nextpnr's target clock (default router "
           "and placer options and seed sweep, synth/README.md: the rows measured since the "
           "sweep are the best of nextpnr seeds 1 to 4, tried until one met the clock; "
           "100,000-sample netlist check of the mapped netlist). Achieved = ECP5 "
           "post-route Fmax (measured) or, on Virtex-6, the timing ESTIMATE at 300 ps per net "
           "(no Virtex-6 place-and-route). Slowest stage = the generator's own ESTIMATE "
           "(`placement` in the design's JSON: the cut that closes the slowest stage, and "
           "1000 / its delay). Goal rows are marked with their goal; the others are the "
           "Fmax curve.", ""]
    if not sel:
        return out + ["(no row measured yet)", ""]

    def goal(r):
        if _dsp_key(r) not in goal_keys:
            return ""
        g = goals[r["fmax_target_device"]].get((r.get("rule_set") or "all",
                                               r.get("divider") or "binary32"))
        return "" if g is None else g

    def met(got, g):
        return "" if g == "" or got is None else ("yes" if got >= g else "no")

    def nl(r, prefix):
        n = r.get(f"{prefix}netlist_samples")
        return "" if n is None else f"{n:,} / {r.get(f'{prefix}netlist_mismatches')}"

    def cmd(r, target):
        from .deep_sweep import command
        f = float(r["fmax_target_mhz"])
        argv = command(r["design"], target, int(f) if f.is_integer() else f,
                       r.get("divider") or "binary32", r["N"], r.get("rule_set") or "all")
        return "python " + " ".join(argv[1:])

    def limit(r):
        # the generator's estimate: the cut that closes the slowest stage
        return ("" if r.get("est_slowest_after") is None else
                f"closed by `{r['est_slowest_after']}`, {_f(r.get('est_fmax_mhz'))} MHz")

    ec = [r for r in sel if r["fmax_target_device"] == "ecp5"]
    if ec:
        out += ["### ECP5 (LFE5U-85F), post-route", "",
                "| design | rules | divider | requested MHz | achieved MHz | goal MHz | met | "
                "latency | LUT4 | FF | CCU2C | MULT18X18D | DP16KD | netlist samples / "
                "mismatches | slowest stage (est.) | command |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in ec:
            got, g = r.get("fmax_ecp5_mhz"), goal(r)
            lim = limit(r)
            out.append(f"| {r['design']} | {r.get('rule_set')} | {r.get('divider')} | "
                       f"{_f(r.get('fmax_target_mhz'))} | {_f(got)} | {_f(g or None)} | "
                       f"{met(got, g)} | {_f(r.get('latency'))} | {_f(r.get('ecp5_lut4'))} | "
                       f"{_f(r.get('ecp5_ff'))} | {_f(r.get('ecp5_ccu2c'))} | "
                       f"{_f(r.get('ecp5_mult18'))} | {_f(r.get('ecp5_dp16kd'))} | "
                       f"{nl(r, 'ecp5_')} | {lim} | `{cmd(r, 'ecp5')}` |")
        out.append("")
        older = [x for x in stale if x["fmax_target_device"] == "ecp5"
                 and x.get("fmax_ecp5_mhz") is not None]
        cmp_ = []
        for r in ec:
            same = sorted((x for x in older if (x["design"], x["N"], x.get("rule_set") or "all",
                                                x.get("divider") or "binary32")
                           == (r["design"], r["N"], r.get("rule_set") or "all",
                               r.get("divider") or "binary32")),
                          key=lambda x: float(x["fmax_target_mhz"]))
            if not same or r.get("fmax_ecp5_mhz") is None:
                continue
            best = max(same, key=lambda x: x["fmax_ecp5_mhz"])
            was = ", ".join(f"{x['fmax_target_mhz']:g} → {x['fmax_ecp5_mhz']:g}" for x in same)
            cmp_.append(f"| {r['design']} | {r.get('rule_set')} | {r.get('divider')} | "
                        f"{_f(r['fmax_target_mhz'])} → {_f(r['fmax_ecp5_mhz'])} | {was} | "
                        f"{_ratio(r['fmax_ecp5_mhz'], best['fmax_ecp5_mhz'])} | "
                        f"{_f(r.get('latency'))} / {_f(best.get('latency'))} | "
                        f"{_f(r.get('ecp5_lut4'))} / {_f(best.get('ecp5_lut4'))} | "
                        f"{_f(r.get('ecp5_ff'))} / {_f(best.get('ecp5_ff'))} | "
                        f"{_f(r.get('ecp5_mult18'))} / {_f(best.get('ecp5_mult18'))} |")
        if cmp_:
            out += ["Against the older ECP5 rows of this CSV (same design, N, rules and "
                    "divider, measured before the multipliers were registered; their cuts are "
                    "no longer the ones the generator places, see the deep-pipeline tables "
                    "above). Requested → achieved MHz; ratio = this row over the best older "
                    "row; the last four columns: this row / that best older row.", "",
                    "| design | rules | divider | this row | older rows | ratio | latency | "
                    "LUT4 | FF | MULT18X18D |",
                    "|---|---|---|---|---|---|---|---|---|---|", *cmp_, ""]
    v6 = [r for r in sel if r["fmax_target_device"] == "xc6v"]
    if v6:
        out += ["### Virtex-6 (xc6vlx240t): Yosys area and the timing ESTIMATE", "",
                "| design | rules | divider | requested MHz | est. MHz 300 ps | est. MHz "
                f"{ROUTE_PS_HIGH} ps | goal MHz (est.) | met (est.) | latency | NLUT | NR | "
                "CARRY4 | NMULT | DSP regs | netlist samples / mismatches | slowest stage "
                "(est.) | command |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in v6:
            got, g = r.get("v6_estimate_mhz"), goal(r)
            lim = limit(r)
            out.append(f"| {r['design']} | {r.get('rule_set')} | {r.get('divider')} | "
                       f"{_f(r.get('fmax_target_mhz'))} | {_f(got)} | "
                       f"{_f(r.get('v6_estimate_600_mhz'))} | {_f(g or None)} | "
                       f"{met(got, g)} | {_f(r.get('latency'))} | {_f(r.get('NLUT'))} | "
                       f"{_f(r.get('NR'))} | {_f(r.get('CARRY4'))} | {_f(r.get('NMULT'))} | "
                       f"{r.get('dsp_regs') or ''} | {nl(r, '')} | {lim} | "
                       f"`{cmd(r, 'xc6v')}` |")
        out.append("")
    # the hand-written reading of the rows (critical paths, the older rows)
    return out + _notes("synth_dsp_notes.md")


#: Goal of the many-channels table at C = 1024: (column, bound, at least?) per quantity.
CHANNEL_GOAL_C = 1024
CHANNEL_GOAL = (("fmax_ecp5_mhz", 150, True), ("ecp5_lut4", 2500, False),
                ("ecp5_mult18", 8, False), ("ecp5_dp16kd", 4, False))
#: Goal of LUT4(fuzzypi3 --channels 3) / LUT4(fuzzypi3 --channels 1, side by side).
FUZZYPI3_LUT_RATIO_GOAL = 0.45
#: The side-by-side three-controller top the ratio is taken against: its row in synth.csv,
#: measured at this commit, before the generator's fuzzypi3 became the three-channel core.
SIDE_BY_SIDE_ROW = ("fuzzypi3", "ecp5", 150, "fixed", 16, "active", 1)
SIDE_BY_SIDE_COMMIT = "616b2db"

_MEMORY = {"lutram": "LUT RAM", "bram": "block RAM"}


def is_channel_row(row):
    """A row of the many-channels table only: C > 1, or the fuzzypi3 tops."""
    return int(row.get("channels") or 1) != 1 or row["design"] not in ("tsfimm", "fuzzypi")


def _channel_key(row):
    return (row["design"], row.get("fmax_target_device"), row.get("fmax_target_mhz"),
            row.get("divider") or "binary32", row["N"], row.get("rule_set") or "all",
            int(row.get("channels") or 1))


def _channels(rows):
    """The rows of ``python -m synth.deep_sweep --table channels`` (docs/channels.md)."""
    from .deep_sweep import CHANNEL_ROWS, command

    found = {}
    for r in rows:
        if r.get("fmax_target_mhz") is not None:
            found[_channel_key(r)] = r

    def row_of(spec):
        d, t, f, v, n, rules, c = spec
        return found.get((d, t, float(f), v, n, rules, c))

    def cmd(spec):
        return "python " + " ".join(command(*spec)[1:])

    def memory(r):
        m = r.get("state_memory")
        return _MEMORY.get(m, m or "registers (no state memory)")

    def nl(r):
        n = r.get("ecp5_netlist_samples")
        if n is not None:
            return f"{n:,} / {r.get('ecp5_netlist_mismatches')}"
        # the check skips a netlist with block RAM (no DP16KD simulation model)
        return "not run (DP16KD: no model)" if r.get("ecp5_dp16kd") else "not run"

    def num(v):
        return "" if v is None else f"{v:,}"

    def share(a, b):
        return "" if a is None or not b else f"{a / b:.3g}"

    fp = [s for s in CHANNEL_ROWS if s[0] == "fuzzypi"]
    one = next((row_of(s) for s in fp if s[6] == 1), None)
    out = ["## Many controllers on one core (`--channels C`)", "",
           "The rows of `python -m synth.deep_sweep --table channels`: the time-multiplexed "
           "Fuzzy-PI (`hdl_gen.channels.ChannelFuzzyPI`, docs/channels.md) at N = 16, T = 10, "
           "fixed divider, active rules, cuts placed for 150 MHz on ECP5; Yosys `synth_ecp5` + "
           "nextpnr-ecp5 `--85k` (LFE5U-85F, default speed grade, seed and router), post-route. "
           "Each row is produced by exactly the command shown; `--fmax` is also nextpnr's "
           "target clock. Memory = where the per-channel state (E_prev, R_prev) is kept, from "
           "the generator's meta `state_memory`. The columns marked *computed* are C times the "
           "C = 1 row (C separate one-channel cores), not a measurement; ratio = measured LUT4 "
           "over that computed LUT4. Netlist check = samples / mismatching cycles of the "
           "100,000-sample check of the mapped netlist (the timing wrapper's). Tools s = the "
           "Yosys and nextpnr wall time of the run.", ""]
    out += ["| C | LUT4 | FF | CCU2C | MULT18X18D | DP16KD | Fmax MHz | latency | memory | "
            "netlist check | tools s | C x LUT4 (computed) | C x FF (computed) | C x "
            "MULT18X18D (computed) | C x DP16KD (computed) | LUT4 / C x LUT4 | command |",
            "|" + "---|" * 17]
    for spec in sorted(fp, key=lambda s: s[6]):
        c, r = spec[6], row_of(spec)
        if r is None:
            out.append(f"| {c} | not measured | | | | | | | | | | | | | | | `{cmd(spec)}` |")
            continue

        def times(col):
            v = None if one is None else one.get(col)
            return "" if v is None else f"{c * v:,}"
        sep = None if one is None or one.get("ecp5_lut4") is None else c * one["ecp5_lut4"]
        out.append(f"| {c} | {num(r.get('ecp5_lut4'))} | {num(r.get('ecp5_ff'))} | "
                   f"{num(r.get('ecp5_ccu2c'))} | {num(r.get('ecp5_mult18'))} | "
                   f"{num(r.get('ecp5_dp16kd'))} | {_f(r.get('fmax_ecp5_mhz'))} | "
                   f"{_f(r.get('latency'))} | {memory(r)} | {nl(r)} | "
                   f"{_f(r.get('ecp5_wall_s'))} | {times('ecp5_lut4')} | "
                   f"{times('ecp5_ff')} | {times('ecp5_mult18')} | {times('ecp5_dp16kd')} | "
                   f"{share(r.get('ecp5_lut4'), sep)} | `{cmd(spec)}` |")
    out.append("")
    goal_spec = next(s for s in fp if s[6] == CHANNEL_GOAL_C)
    g = row_of(goal_spec)
    names = {"fmax_ecp5_mhz": "Fmax MHz", "ecp5_lut4": "LUT4", "ecp5_mult18": "MULT18X18D",
             "ecp5_dp16kd": "DP16KD"}
    out += [f"Goal at C = {CHANNEL_GOAL_C}:", "", "| quantity | goal | measured | met |",
            "|---|---|---|---|"]
    for col, bound, at_least in CHANNEL_GOAL:
        got = None if g is None else g.get(col)
        met = "" if got is None else ("yes" if (got >= bound if at_least else got <= bound)
                                      else "no")
        shown = ("not measured" if got is None else
                 _f(got) if isinstance(got, float) else num(got))
        out.append(f"| {names[col]} | {'>=' if at_least else '<='} {bound:,} | {shown} | "
                   f"{met} |")
    out.append("")
    f3 = [SIDE_BY_SIDE_ROW] + [s for s in CHANNEL_ROWS if s[0] == "fuzzypi3"]
    out += ["### The arm's three controllers: side by side against one core", "",
            "`fuzzypi3` is the three controllers (each joint's torque limits in the core's "
            "table) on one `ChannelFuzzyPI`. The side-by-side row is three `FuzzyPI`, as "
            f"`fuzzypi3 --channels 1` built them at commit {SIDE_BY_SIDE_COMMIT}, where it was "
            "measured; the generator no longer builds that top. `python -m synth` has no "
            "`--design fuzzypi3`: the Verilog is generated by the first command, synthesised "
            "by the second (`--verilog`), so the netlist check does not run (no golden model "
            "for a Verilog file); design, latency and memory come from the generator's JSON "
            "beside the Verilog.", "",
            "| top | channels | LUT4 | FF | CCU2C | MULT18X18D | DP16KD | Fmax MHz | latency | "
            "memory | tools s | commands |", "|" + "---|" * 12]
    from .deep_sweep import generate_command
    got3 = {}
    for spec in f3:
        r = row_of(spec)
        got3[spec[6]] = r
        what = "side by side" if spec[6] == 1 else "one core"
        cmds = (f"measured at commit {SIDE_BY_SIDE_COMMIT}" if spec == SIDE_BY_SIDE_ROW else
                f"`python {' '.join(generate_command(spec)[1:])}`; `{cmd(spec)}`")
        if r is None:
            out.append(f"| {what} | {spec[6]} | not measured | | | | | | | | | {cmds} |")
            continue
        out.append(f"| {what} | {spec[6]} | {num(r.get('ecp5_lut4'))} | "
                   f"{num(r.get('ecp5_ff'))} | {num(r.get('ecp5_ccu2c'))} | "
                   f"{num(r.get('ecp5_mult18'))} | {num(r.get('ecp5_dp16kd'))} | "
                   f"{_f(r.get('fmax_ecp5_mhz'))} | {_f(r.get('latency'))} | {memory(r)} | "
                   f"{_f(r.get('ecp5_wall_s'))} | {cmds} |")
    a, b = got3.get(3), got3.get(1)
    ratio = _ratio(a and a.get("ecp5_lut4"), b and b.get("ecp5_lut4"))
    met = "" if not ratio else ("met" if float(ratio) <= FUZZYPI3_LUT_RATIO_GOAL else "not met")
    out += ["", f"LUT4(channels 3) / LUT4(side by side) = {ratio or 'not measured'} (goal <= "
            f"{FUZZYPI3_LUT_RATIO_GOAL:g}{': ' + met if met else ''}).", ""]
    # the hand-written reading of the rows (critical paths, the netlist check, run times)
    return out + _notes("synth_channels_notes.md")


def is_tunable_row(row):
    """A row of a retunable core (``--tunable`` other than ``none``): its own section only."""
    return (row.get("tunable") or "none") != "none"


def _tunable_key(row):
    return (row["design"], row["arch"], row["N"], row["T"], row.get("rule_set") or "all",
            row.get("divider") or "", row.get("fmax_target_mhz"), row.get("fmax_target_device"))


def _tunable(rows, fixed):
    """Each retunable core beside the core of the same options with every constant fixed
    (``--tunable none``), measured as it was (docs/tunable.md)."""
    if not rows:
        return []
    twins = {_tunable_key(r): r for r in fixed}

    def cells(r):
        if r is None:
            return ["not measured"] + [""] * 6
        nl = r.get("ecp5_netlist_samples")
        return [f"{r['fmax_ecp5_mhz']:.1f}" if r.get("fmax_ecp5_mhz") else "",
                f"{r['ecp5_lut4']:,}" if r.get("ecp5_lut4") else "",
                f"{r['ecp5_ff']:,}" if r.get("ecp5_ff") else "",
                str(r.get("ecp5_mult18") or ""), str(r.get("latency") or ""),
                "" if nl is None else f"{nl:,} / {r.get('ecp5_netlist_mismatches')}",
                f"{r['v6_estimate_mhz']:.1f}" if r.get("v6_estimate_mhz") else ""]

    out = ["## Retunable cores (`--tunable`)", "",
           "A retunable core keeps its rules' consequent coefficients and weights in an "
           "AXI4-Lite register bank (shadow, active and previous copies; docs/tunable.md), with "
           "every stage sized for any value the fields can take. Each row beside the core of the "
           "same options with every constant fixed (`--tunable none`). ECP5: Yosys "
           "`synth_ecp5` + nextpnr-ecp5 `--85k`, post-route; the netlist check compares the "
           "mapped netlist with the golden model of the generating spec.", "",
           "| design | rules | divider | N | T | request | tunable | MHz | LUT4 | FF | "
           "MULT18X18D | latency | netlist check | xc6v est. MHz |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: _tunable_key(r)[:6]):
        req = (f"{r['fmax_target_mhz']:g} {r.get('fmax_target_device')}"
               if r.get("fmax_target_mhz") else r["arch"])
        head = [r["design"], r.get("rule_set") or "all", r.get("divider") or "binary32",
                str(r["N"]), str(r["T"]), req]
        for name, row in ((r["tunable"], r), ("none", twins.get(_tunable_key(r)))):
            out.append("| " + " | ".join(head + [name] + cells(row)) + " |")
    return out + ["", *_notes("synth_tunable_notes.md")]


def _notes(name) -> list:
    """The lines of the hand-written notes ``reports/<name>`` (none when it is missing)."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reports", name)
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [f.read().rstrip(), ""]


def render(rows, prows, *, outdir, png_prefix=None, csv_name="synth.csv"):
    """Markdown text of the report (PNGs are written into ``outdir``)."""
    png_prefix = png_prefix or _PNG_PREFIX
    # the many-channels rows (C > 1, fuzzypi3) have a section of their own only
    tunable_rows = [r for r in rows if is_tunable_row(r)]
    rows = [r for r in rows if not is_tunable_row(r)]
    channel_rows = rows
    rows = [r for r in rows if not is_channel_row(r)]
    all_rows = rows
    # the paper's tables and fits read the rows of the generator's default options only
    rows = [r for r in rows if not is_deep(r)]
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = ["# Synthesis results beside the paper's Tables 1-4", "",
             f"Generated by `python -m synth.report` on {now}; machine: {_machine()}.",
             f"{len(channel_rows) + len(tunable_rows)} configurations in {csv_name}.", "",
             "**The Virtex-6 timing columns are ESTIMATES** from a static timing analysis of "
             "the Yosys netlist with an assumed delay model; no Virtex-6 place-and-route ran. "
             "The only measured timing is the ECP5 post-route Fmax.", ""]
    # the active-rule rows (any options) have a table of their own beside the full machine
    active = [r for r in all_rows if (r.get("rule_set") or "all") != "all"]
    full = [r for r in all_rows if (r.get("rule_set") or "all") == "all"]
    rows = [r for r in rows if (r.get("rule_set") or "all") == "all"]
    lines += _provenance(rows + active + [r for r in channel_rows if is_channel_row(r)])
    lines += _active(active, full, prows)
    lines += _paper_tables(rows, prows)
    lines += _others(rows, prows)
    lines += _explain(rows)
    lines += _fits(rows, prows, outdir, png_prefix)
    lines += _throughput(rows, prows)
    lines += _power(rows, prows)
    lines += _deep(full)
    lines += _dsp(all_rows)
    lines += _channels(channel_rows)
    lines += _tunable(tunable_rows, all_rows)
    return "\n".join(lines) + "\n"


def write_report(*, csv_path, md_path, paper_csv=None):
    """Rebuild ``md_path`` (and the PNGs beside it) from ``csv_path``; no synthesis."""
    rows = read_rows(csv_path)
    prows = paper.load_results(paper_csv)
    outdir = os.path.dirname(os.path.abspath(md_path))
    os.makedirs(outdir, exist_ok=True)
    for name in os.listdir(outdir):      # plane PNGs of an earlier build may no longer apply
        if name.startswith(_PNG_PREFIX + "_") and name.endswith(".png"):
            os.remove(os.path.join(outdir, name))
    text = render(rows, prows, outdir=outdir, csv_name=os.path.basename(csv_path))
    # the AXI4-Stream wrapper's cost, when measured (python -m synth.axis_cost)
    from .axis_cost import markdown as axis_markdown
    axis = axis_markdown(os.path.join(os.path.dirname(os.path.abspath(csv_path)),
                                      "synth_axis.csv"))
    if axis:
        text = text.rstrip("\n") + "\n\n" + axis
    with open(md_path, "w") as f:
        f.write(text)
    return text


def _configs(spec, prows):
    if spec == "paper":
        return paper.paper_sweep_configs(prows)
    out = []
    for item in spec.split(","):
        d, a, n, t = item.split(":")
        out.append((d, a, int(n), int(t)))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m synth.report", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--csv", default="reports/synth.csv")
    p.add_argument("--md", default="reports/synth.md")
    p.add_argument("--sweep", action="store_true", help="run the missing configurations first")
    p.add_argument("--add", nargs="+", metavar="RESULT.json", default=(),
                   help="merge these `python -m synth ... --json` results into the CSV first "
                        "(e.g. --rules active or --fmax rows)")
    p.add_argument("--configs", default="paper",
                   help="'paper' (Tables 1-4) or design:arch:N:T,... (default paper)")
    p.add_argument("--targets", default="xc6v,ecp5", help="comma list of xc6v, ecp5")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on the Dask cluster at ADDRESS instead of --jobs local workers")
    p.add_argument("--timeout", type=float, default=3600.0, help="limit per tool run (s)")
    p.add_argument("--force", action="store_true", help="re-run configurations already in the CSV")
    p.add_argument("--dry-run", action="store_true", help="list the runs and stop")
    p.add_argument("--no-stale-check", action="store_true",
                   help="resume without elaborating the configurations to detect rows whose "
                        "Verilog has changed since they were measured")
    p.add_argument("--prune-stale-placements", action="store_true",
                   help="drop the --fmax rows whose cuts the generator no longer places for "
                        "their command (after a change of the delay model), before --add")
    a = p.parse_args(argv)
    prows = paper.load_results()
    if a.prune_stale_placements:
        rows = read_rows(a.csv)
        stale = stale_placements(rows)
        for r in stale:
            print(f"dropped (cuts no longer placed so): {r['design']} N={r['N']} "
                  f"{r.get('rule_set') or 'all'} {r.get('divider') or 'binary32'} "
                  f"--fmax {r['fmax_target_mhz']} --target {r['fmax_target_device']}")
        write_rows(a.csv, [r for r in rows if all(r is not x for x in stale)])
    if a.add:

        rows = read_rows(a.csv)
        for path in a.add:
            with open(path) as f:
                result = json.load(f)
            rows = merge(rows, row_from_result(result, rules=result.get("rules")))
        write_rows(a.csv, rows)
    if a.sweep or a.dry_run:
        from .sweep import plan, run_sweep
        targets = tuple(x for x in a.targets.split(",") if x)
        bad = [x for x in targets if x not in ("xc6v", "ecp5")]
        if bad:
            p.error(f"--targets must be xc6v and/or ecp5, not {bad}")
        configs = _configs(a.configs, prows)
        rows = read_rows(a.csv)
        current = None
        if rows and not (a.force or a.no_stale_check):
            from .sweep import current_shas
            print(f"checking {len(configs)} configurations for changed Verilog", flush=True)
            current = current_shas(configs, log=lambda s: print(s, flush=True))
        tasks = plan(configs, targets=targets, rows=rows, force=a.force, current=current)
        if a.dry_run:
            for k in tasks:
                print(k)
            print(f"{len(tasks)} runs")
            return 0
        failures = run_sweep(tasks, csv_path=a.csv, jobs=a.jobs, timeout_s=a.timeout,
                             log=lambda s: print(s, flush=True), scheduler=a.scheduler)
        for task, err in failures:
            print(f"failed: {task}: {err}", file=sys.stderr)
    write_report(csv_path=a.csv, md_path=a.md)
    print(f"wrote {a.md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
