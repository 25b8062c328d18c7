"""Cost of the AXI4-Stream wrapper (``--interface axis``): area and Fmax, for reports/synth.md.

``python -m synth.axis_cost`` measures, with the same flows as ``python -m synth``:

1. the real designs with ``--interface flat`` and ``--interface axis`` on xc6v (Yosys NR, NLUT
   and the Virtex-6 timing ESTIMATE), so the difference is the wrapper's area in context;
2. the wrapper alone, around a stand-in core that is only a register delay line of the core's
   latency (:class:`DelayCore`, TS-FIMM port widths at N = 8), at latency 4 (TS-FIMM-P) and 48
   (the deepest pipelines expected): xc6v area and estimate, and an ECP5 place-and-route whose
   Fmax is that of the wrapper's own paths (the delay line adds none: register to register).

Results go to ``reports/synth_axis.csv`` (merged by key, so a run can be resumed or
partial); :func:`markdown` renders the section that :mod:`synth.report` appends to
``reports/synth.md`` when that CSV exists. ``--render-only`` skips the tool runs.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["DelayCore", "REAL_CONFIGS", "REAL_ECP5_CONFIGS", "STANDIN_LATENCIES", "COLUMNS", "standin_verilog",
           "read_rows", "markdown", "main"]

#: (design, arch, N, T) measured flat and axis on xc6v.
REAL_CONFIGS = (("tsfimm", "pipeline", 8, 4), ("fuzzypi", "pipeline", 8, 10))
#: (design, arch, N, T) placed and routed flat and axis on ECP5 (no input-register wrapper: the
#: pipelined cores register their inputs themselves).
REAL_ECP5_CONFIGS = (("tsfimm", "pipeline", 8, 10),)
#: Latencies of the stand-in core (TS-FIMM-P; the deepest --fmax pipelines).
STANDIN_LATENCIES = (4, 48)
#: Columns of reports/synth_axis.csv.
COLUMNS = ("key", "kind", "design", "arch", "N", "T", "interface", "core_latency", "fifo_depth",
           "target", "NR", "NLUT", "NMULT", "CARRY4", "LUTRAM", "v6_estimate_mhz",
           "fmax_mhz", "lut4", "ff", "tool", "verilog_sha")


def _delay_core_class():
    from amaranth.hdl import Module, Signal, signed
    from amaranth.lib import wiring
    from amaranth.lib.wiring import In, Out

    class DelayCore(wiring.Component):
        """A stand-in core: ``vd`` = ``x0`` delayed by ``latency`` registers (x1 unused).

        Only for measuring :class:`hdl_gen.axis.AxisWrapper` alone: it has the TS-FIMM's ports
        and latency but no logic. Latency ``latency``; cost ``latency·(width + 1)`` flip-flops.
        """

        def __init__(self, *, width, latency):
            self._width = int(width)
            self._latency = int(latency)
            super().__init__({"in_valid": In(1), "x0": In(signed(width)),
                              "x1": In(signed(width)), "out_valid": Out(1),
                              "vd": Out(signed(width))})

        @property
        def latency(self):
            return self._latency

        def elaborate(self, platform):
            m = Module()
            valid, data = self.in_valid, self.x0
            for k in range(self._latency):
                v = Signal(name=f"d{k}_valid")
                d = Signal(signed(self._width), name=f"d{k}_x")
                m.d.sync += [v.eq(valid), d.eq(data)]
                valid, data = v, d
            m.d.comb += [self.out_valid.eq(valid), self.vd.eq(data)]
            return m

    return DelayCore


def __getattr__(name):
    if name == "DelayCore":
        return _delay_core_class()
    raise AttributeError(name)


def standin_verilog(latency: int, width: int = 9):
    """``(top, verilog)`` of the wrapper around a :class:`DelayCore`."""
    from amaranth.back import verilog

    from hdl_gen.axis import AxisWrapper

    core = _delay_core_class()(width=width, latency=latency)
    top = AxisWrapper(core=core, inputs=("x0", "x1"), outputs=("vd",))
    name = f"axis_standin_l{latency}_w{width}"
    return name, verilog.convert(top, name=name, emit_src=False)


def read_rows(path) -> list:
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _merge(path, row):
    rows = [r for r in read_rows(path) if r["key"] != row["key"]] + [row]
    rows.sort(key=lambda r: r["key"])
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in COLUMNS})


def _synth(args, workdir):
    env = dict(os.environ, SYNTH_WORKDIR=str(workdir))
    proc = subprocess.run([sys.executable, "-m", "synth", *args, "--json"], capture_output=True,
                          text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"python -m synth {' '.join(args)} failed: {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def _lutram(r):
    return r.get("LUTRAM", "")


def _real_row(r):
    """The CSV row of a ``python -m synth --target xc6v --design ... --json`` result."""
    from hdl_gen.generate import build

    itf = r.get("interface", "flat")
    g = build(r["design"], r["arch"], n=int(r["N"]), t=int(r["T"]), interface=itf)
    if r.get("verilog_sha") and r["verilog_sha"] != _sha(g.verilog):
        raise ValueError(f"{r['top']}: the result is for other Verilog than today's generator's")
    lat = g.meta["axis"]["core_latency"] if itf == "axis" else g.meta["latency"]
    key = f"real:{r['design']}:{r['arch']}:{r['N']}:{r['T']}:{itf}:{r['target']}"
    return _row(key, "design", r, design=r["design"], arch=r["arch"], N=r["N"], T=r["T"],
                interface=itf, core_latency=lat,
                fifo_depth=g.meta.get("axis", {}).get("fifo_depth", ""))


def _sha(text):
    from .cli import verilog_sha

    return verilog_sha(text)


def _row(key, kind, r, **cfg):
    row = {"key": key, "kind": kind, **cfg, "target": r["target"],
           "verilog_sha": r.get("verilog_sha", "")}
    if r["target"] == "xc6v":
        row.update(NR=r["NR"], NLUT=r["NLUT"], NMULT=r["NMULT"], CARRY4=r["CARRY4"],
                   LUTRAM=_lutram(r), v6_estimate_mhz=r.get("v6_estimate_mhz", ""),
                   tool=r["tool_versions"]["yosys"])
    else:
        row.update(fmax_mhz=r["fmax_mhz"], lut4=r["lut4"], ff=r["ff"],
                   tool=f"{r['tool_versions']['yosys']}; nextpnr-ecp5 "
                        f"{r['tool_versions']['nextpnr-ecp5']}")
    return row


def run(csv_path, *, workdir, real=True, standin=True, ecp5=True, log=print):
    """Run the measurements (see the module docstring), merging each into ``csv_path``."""
    workdir = Path(workdir)
    if real:
        for design, arch, n, t in REAL_CONFIGS:
            for itf in ("flat", "axis"):
                log(f"{design} {arch} N={n} T={t} {itf} on xc6v ...")
                r = _synth(["--target", "xc6v", "--design", design, "--arch", arch, "--n",
                            str(n), "--t", str(t), "--interface", itf], workdir)
                _merge(csv_path, _real_row(r))
        for design, arch, n, t in REAL_ECP5_CONFIGS if ecp5 else ():
            for itf in ("flat", "axis"):
                log(f"{design} {arch} N={n} T={t} {itf} on ECP5 ...")
                r = _synth(["--target", "ecp5", "--no-wrapper", "--design", design, "--arch",
                            arch, "--n", str(n), "--t", str(t), "--interface", itf], workdir)
                _merge(csv_path, _real_row(r))
    if standin:
        from hdl_gen.axis import fifo_depth

        for lat in STANDIN_LATENCIES:
            top, text = standin_verilog(lat)
            vdir = workdir / top
            vdir.mkdir(parents=True, exist_ok=True)
            vfile = vdir / f"{top}.v"
            vfile.write_text(text)
            for target in ("xc6v", "ecp5") if ecp5 else ("xc6v",):
                key = f"standin:{lat}:{target}"
                log(f"{key} ...")
                extra = ["--no-wrapper"] if target == "ecp5" else []
                r = _synth(["--target", target, "--verilog", str(vfile), "--top", top, *extra],
                           workdir)
                _merge(csv_path, _row(key, "wrapper alone", r, design="delay line", arch="",
                                      N=8, T="", interface="axis", core_latency=lat,
                                      fifo_depth=fifo_depth(lat)))


def _i(v):
    return int(float(v)) if v not in ("", None) else None


def markdown(csv_path) -> str:
    """The section of reports/synth.md (empty when the CSV does not exist)."""
    rows = {r["key"]: r for r in read_rows(csv_path)}
    if not rows:
        return ""
    out = ["## AXI4-Stream wrapper (`--interface axis`)", "",
           "Measured by `python -m synth.axis_cost` (`make synth-axis`), rows in "
           f"`{Path(csv_path).name}`; same flows and tools as above. The wrapper keeps the core "
           "free-running and adds a credit counter and an output FIFO of latency + 2 entries "
           "(`hdl_gen/axis.py`, `docs/axis.md`); the core's registers get no clock enable.", ""]
    real = [r for r in rows.values() if r["kind"] == "design"]
    if real:
        out += ["Whole designs on xc6v (Yosys `synth_xilinx`; Fmax is the Virtex-6 ESTIMATE):",
                "", "| design | N | T | core latency | FIFO | NR flat | NR axis | ΔNR | NLUT flat "
                "| NLUT axis | ΔNLUT | NMULT flat / axis | est. MHz flat | est. MHz axis |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for design, arch, n, t in REAL_CONFIGS:
            f = rows.get(f"real:{design}:{arch}:{n}:{t}:flat:xc6v")
            a = rows.get(f"real:{design}:{arch}:{n}:{t}:axis:xc6v")
            if not (f and a):
                continue
            out.append(f"| {design} {arch} | {n} | {t} | {a['core_latency']} | "
                       f"{a['fifo_depth']} | {f['NR']} | {a['NR']} | "
                       f"{_i(a['NR']) - _i(f['NR']):+d} | {f['NLUT']} | {a['NLUT']} | "
                       f"{_i(a['NLUT']) - _i(f['NLUT']):+d} | {f['NMULT']} / {a['NMULT']} | "
                       f"{f['v6_estimate_mhz']} | {a['v6_estimate_mhz']} |")
        out.append("")
    ecp = [(c, rows.get(f"real:{c[0]}:{c[1]}:{c[2]}:{c[3]}:flat:ecp5"),
            rows.get(f"real:{c[0]}:{c[1]}:{c[2]}:{c[3]}:axis:ecp5")) for c in REAL_ECP5_CONFIGS]
    ecp = [x for x in ecp if x[1] and x[2]]
    if ecp:
        out += ["Whole designs placed and routed on ECP5 (LFE5U-85F, nextpnr post-route Fmax, "
                "no input-register wrapper on either):", "",
                "| design | N | T | LUT4 flat | LUT4 axis | FF flat | FF axis | Fmax flat MHz | "
                "Fmax axis MHz |", "|---|---|---|---|---|---|---|---|---|"]
        for (design, arch, n, t), f, a in ecp:
            out.append(f"| {design} {arch} | {n} | {t} | {f['lut4']} | {a['lut4']} | {f['ff']} | "
                       f"{a['ff']} | {f['fmax_mhz']} | {a['fmax_mhz']} |")
        out.append("")
        for (design, arch, n, t), f, a in ecp:
            pct = 100.0 * (float(a["fmax_mhz"]) / float(f["fmax_mhz"]) - 1.0)
            out.append(f"{design} {arch} N = {n}: Fmax {pct:+.1f} % with the wrapper, one "
                       "nextpnr seed (1) each. nextpnr's Fmax moves by a few percent from seed "
                       "to seed (synth/README.md), so this is of that order; more seeds were not "
                       "run. The critical path is the core's in both.")
        out.append("")
    alone = [r for r in rows.values() if r["kind"] == "wrapper alone"]
    if alone:
        out += ["The wrapper alone, around a stand-in core that is only a register delay line of "
                "the same latency (TS-FIMM ports at N = 8: 32-bit `s_axis_tdata`, 16-bit "
                "`m_axis_tdata`); NR here excludes the delay line's latency × 10 flip-flops. "
                "The ECP5 Fmax is post-route (nextpnr, LFE5U-85F) and is that of the wrapper's "
                "own paths; the xc6v figure is the estimate:", "",
                "| core latency | FIFO | xc6v NR | xc6v NLUT | xc6v est. MHz | ECP5 LUT4 | "
                "ECP5 FF | ECP5 Fmax MHz |", "|---|---|---|---|---|---|---|---|"]
        for lat in STANDIN_LATENCIES:
            x = rows.get(f"standin:{lat}:xc6v")
            e = rows.get(f"standin:{lat}:ecp5")
            if not x:
                continue
            delay_ff = lat * 10
            ecp = (f"{e['lut4']} | {_i(e['ff']) - delay_ff} | {e['fmax_mhz']}" if e
                   else "– | – | –")
            out.append(f"| {lat} | {x['fifo_depth']} | {_i(x['NR']) - delay_ff} | {x['NLUT']} | "
                       f"{x['v6_estimate_mhz']} | {ecp} |")
        out.append("")
    out += ["Reading: the wrapper's flip-flops are the `tlast` delay line (one per clock of core "
            "latency), the credit counter, the FIFO pointers and level and an out-of-reset flag; "
            "its FIFO is LUT-RAM (`LUTRAM` in the CSV). In the whole designs the critical path "
            "stays in the core (the binary32 OFM), so the wrapper moves the Fmax only when the "
            "core itself is faster than the wrapper's own paths in the last table; the NLUT "
            "differences of the whole designs include Yosys/ABC mapping noise beyond the "
            "wrapper's own LUTs.", ""]
    tools = sorted({part for r in rows.values() if r.get("tool")
                    for part in r["tool"].split("; ")})
    out += ["Tools: " + "; ".join(tools) + ". Machine: a shared, loaded 2-core x86_64 Linux machine (rows "
           "measured over several runs; the CPU model is not recorded per row).", ""]
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m synth.axis_cost", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--csv", default="reports/synth_axis.csv")
    p.add_argument("--workdir", default=None, help="tool files (default: a temp dir)")
    p.add_argument("--only", choices=("real", "standin"), default=None)
    p.add_argument("--no-ecp5", action="store_true", help="skip the ECP5 runs of the stand-in")
    p.add_argument("--render-only", action="store_true", help="print the section, run nothing")
    p.add_argument("--add-json", nargs="+", metavar="FILE", default=(),
                   help="merge results of 'python -m synth --target xc6v --design ... "
                        "--interface ... --json' runs instead of running them")
    a = p.parse_args(argv)
    for path in a.add_json:
        _merge(a.csv, _real_row(json.loads(Path(path).read_text())))
    if not a.render_only and not a.add_json:
        workdir = a.workdir or os.path.join(tempfile.gettempdir(), "synth_runs", "axis_cost")
        run(a.csv, workdir=workdir, real=a.only in (None, "real"),
            standin=a.only in (None, "standin"), ecp5=not a.no_ecp5,
            log=lambda s: print(s, flush=True))
    print(markdown(a.csv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
