"""``python -m synth.deep_sweep``: the deep-pipeline tables of ``reports/synth.md``.

``--table deep`` (the default) runs ``python -m synth --target D --design X --arch pipeline
--fmax F [--divider fixed] --n N --t 10 --json`` for every selected row (ECP5 at 50 / 100 / 150
MHz, xc6v at 100 / 150 / 200 MHz). ``--table dsp`` runs the rows of the registered-DSP table
(``--rules all|active`` always given): first the goal rows in their order (ECP5 at 200 / 150 MHz,
xc6v at 300 / 250 MHz), then the Fmax curve (ECP5 100..250, xc6v 200..400). Each result is kept
as ``<dir>/<design>_<target>_f<F>_<divider>_n<N>[_<rules>].json`` (an existing file is not
re-run; after an ECP5 run nextpnr's log and report are copied beside it as
``....nextpnr.log`` and ``....nextpnr.json``), then the
results are merged into the CSV with ``python -m synth.report --add``. ``--table channels`` runs the rows of the
many-channels section (:data:`CHANNEL_ROWS`, docs/channels.md): the ``--channels C`` Fuzzy-PI at
N = 16, T = 10, fixed divider, active rules, 150 MHz on ECP5, then the arm's three controllers
on one core (``fuzzypi3``; the side-by-side row of the report was measured before it became one core); ``python -m
synth`` has no ``--design fuzzypi3``, so their Verilog is generated first (``python -m hdl_gen
generate ... -o <dir>/src``) and synthesised with ``--verilog FILE --top NAME`` (no netlist
check: there is no golden model for a Verilog file), and the generator's metadata (design,
channels, latency, state memory, placement) is added to the kept result. A result whose
netlist check found mismatching cycles (exit status 1) is kept and merged like the others
(its mismatches go into the CSV). ``--only`` restricts the
rows (e.g. ``--only n=16,f=100`` or ``--only r=active,t=ecp5``); ``--dry-run`` prints the
commands. Every row of the report is produced by exactly the command printed for it.
"""

import argparse
import concurrent.futures
import itertools
import os
import json
import shutil
import subprocess
import sys
import time

__all__ = ["rows", "command", "generate_command", "result_path", "top_name", "TABLES",
           "DSP_GOAL", "DSP_CURVE", "CHANNEL_ROWS", "CHANNEL_COUNTS", "main"]

FMAX = {"ecp5": (50, 100, 150), "xc6v": (100, 150, 200)}
DESIGNS = ("tsfimm", "fuzzypi")
NS = (16, 8, 12)
DIVIDERS = ("fixed", "binary32")

#: Goal rows of the registered-DSP table, (design, target, fmax, divider, n, rules), in the
#: order they are run: ECP5 >= 200 MHz (active rules) / >= 150 MHz (all rules), the binary32
#: divider at 150 MHz, the Virtex-6 estimate >= 300 / >= 250 MHz.
DSP_GOAL = (
    ("tsfimm", "ecp5", 200, "fixed", 16, "active"),
    ("tsfimm", "ecp5", 150, "fixed", 16, "all"),
    ("fuzzypi", "ecp5", 200, "fixed", 16, "active"),
    ("fuzzypi", "ecp5", 150, "fixed", 16, "all"),
    ("tsfimm", "ecp5", 150, "binary32", 16, "active"),
    ("tsfimm", "xc6v", 300, "fixed", 16, "active"),
    ("tsfimm", "xc6v", 250, "fixed", 16, "all"),
)

#: Requested-vs-achieved curve of the registered-DSP table (after the goal rows).
DSP_CURVE = tuple(
    [("tsfimm", "ecp5", f, "fixed", 16, "active") for f in (100, 150, 250)]
    + [("tsfimm", "ecp5", f, "fixed", 16, "all") for f in (100, 200)]
    + [("tsfimm", "xc6v", f, "fixed", 16, "active") for f in (200, 250, 400)]
    + [("tsfimm", "xc6v", f, "fixed", 16, "all") for f in (200, 300)])

#: Rows of the many-channels table, (design, target, fmax, divider, n, rules, channels), in the
#: order they are run: the ``--channels C`` Fuzzy-PI (C = 64 first, to learn the run time; the
#: goal row C = 1024 next), then the three joints' controllers on one core (``fuzzypi3``).
CHANNEL_COUNTS = (64, 1024, 1, 3, 4096)
CHANNEL_ROWS = tuple(
    [("fuzzypi", "ecp5", 150, "fixed", 16, "active", c) for c in CHANNEL_COUNTS]
    + [("fuzzypi3", "ecp5", 150, "fixed", 16, "active", 3)])

#: --timeout of the many-channels rows (seconds per tool run: Yosys, nextpnr)
CHANNEL_TIMEOUT_S = 1800

#: Where the Verilog of the fuzzypi3 rows is generated (under --dir).
SOURCE_DIR = "src"

TABLES = ("deep", "dsp", "channels")


def rows(table="deep"):
    """(design, target, fmax, divider, n, rules) of a table.

    ``deep``: the N = 16, 100 MHz rows first; ``rules`` is None (no ``--rules`` option, the
    full rule set). ``dsp``: :data:`DSP_GOAL` then :data:`DSP_CURVE`.
    """
    if table == "dsp":
        return list(DSP_GOAL + DSP_CURVE)
    if table == "channels":
        return list(CHANNEL_ROWS)
    if table != "deep":
        raise ValueError(f"table must be one of {', '.join(TABLES)}, not {table!r}")
    out = []
    for n, design, target, divider in itertools.product(NS, DESIGNS, ("ecp5", "xc6v"),
                                                        DIVIDERS):
        for f in FMAX[target]:
            out.append((design, target, f, divider, n, None))
    return sorted(out, key=lambda r: (r[4] != 16, r[2] not in (100, 200), NS.index(r[4])))


def top_name(design, target, fmax, divider, n, rules, channels):
    """Top module of a ``fuzzypi3`` row (the generator's default name for its options, given
    with ``--name`` so that the synthesis command is known before the generator runs)."""
    if design != "fuzzypi3":
        raise ValueError(f"only the fuzzypi3 rows are synthesised from a file, not {design!r}")
    tag = {"fixed": "_fx", "binary32": "_b32"}[divider]
    c = f"_c{channels}" if channels != 1 else ""
    return f"{design}_p{fmax}{target}{tag}{c}_n{n}_t10_{rules}"


def _source_path(outdir, row):
    name = top_name(*row)
    return os.path.join(outdir, SOURCE_DIR, name, name + ".v")


def generate_command(row, outdir="build/synth_deep"):
    """argv of ``python -m hdl_gen generate`` writing the Verilog of a ``fuzzypi3`` row."""
    design, target, fmax, divider, n, rules, channels = row
    return [sys.executable, "-m", "hdl_gen", "generate", "--design", design, "--arch",
            "pipeline", "--target", target, "--fmax", str(fmax), "--divider", divider,
            "--rules", rules, "--n", str(n), "--t", "10", "--channels", str(channels),
            "--name", top_name(*row), "-o", os.path.dirname(_source_path(outdir, row))]


def command(design, target, fmax, divider, n, rules=None, channels=None, *,
            outdir="build/synth_deep"):
    """argv of ``python -m synth`` for one row (``--rules`` only when ``rules`` is given;
    ``--channels`` and ``--timeout`` only for a row of the many-channels table, whose
    ``fuzzypi3`` rows synthesise the file of :func:`generate_command`)."""
    if channels is not None:
        row = (design, target, fmax, divider, n, rules, channels)
        cmd = [sys.executable, "-m", "synth", "--target", target]
        if design == "fuzzypi3":
            cmd += ["--verilog", _source_path(outdir, row), "--top", top_name(*row),
                    "--fmax", str(fmax)]
        else:
            cmd += ["--design", design, "--arch", "pipeline", "--fmax", str(fmax),
                    "--divider", divider, "--rules", rules, "--n", str(n), "--t", "10",
                    "--channels", str(channels)]
        return cmd + ["--json", "--timeout", str(CHANNEL_TIMEOUT_S)]
    cmd = [sys.executable, "-m", "synth", "--target", target, "--design", design, "--arch",
           "pipeline"]
    if rules is not None:
        cmd += ["--rules", rules, "--divider", divider, "--fmax", str(fmax)]
    else:
        # the deep table's commands, as they were measured
        cmd += ["--fmax", str(fmax)] + (["--divider", divider] if divider != "binary32" else [])
    return cmd + ["--n", str(n), "--t", "10", "--json"]


def result_path(outdir, row):
    """Where the JSON result of ``row`` is kept."""
    design, target, fmax, divider, n, rules = row[:6]
    tail = "" if rules is None else f"_{rules}"
    if len(row) > 6:
        tail += f"_c{row[6]}"
    return os.path.join(outdir, f"{design}_{target}_f{fmax}_{divider}_n{n}{tail}.json")


def _stamp():
    return time.strftime("%H:%M:%S UTC", time.gmtime())


def _generator_meta(row, outdir):
    """The generator's metadata of a ``fuzzypi3`` row (the JSON beside its Verilog)."""
    with open(_source_path(outdir, row)[:-len(".v")] + ".json") as f:
        return json.load(f)


def _with_meta(result, row, meta):
    """A ``--verilog`` result of a ``fuzzypi3`` row with the fields the generator's metadata
    gives a generated design (``synth.cli.meta_fields``) and the CSV's key columns."""
    from .cli import meta_fields

    params = meta.get("parameters", {})
    out = dict(result, **meta_fields(meta))
    out.update(design=meta["design"], arch=params["arch"], N=params["n"], T=params["t"],
               generator_meta=os.path.basename(_source_path(".", row))[:-len(".v")] + ".json")
    return out


def _run(row, outdir):
    path = result_path(outdir, row)
    if os.path.exists(path):
        return path, "exists"
    t0 = time.monotonic()
    if row[0] == "fuzzypi3":
        gen = generate_command(row, outdir)
        print(f"[{_stamp()}] generate {top_name(*row)}: python " + " ".join(gen[1:]),
              flush=True)
        g = subprocess.run(gen, capture_output=True, text=True)
        if g.returncode != 0:
            return path, f"generation failed (exit {g.returncode}): {g.stderr.strip()[-300:]}"
    argv = command(*row, outdir=outdir)
    print(f"[{_stamp()}] start {os.path.basename(path)}: python " + " ".join(argv[1:]),
          flush=True)
    r = subprocess.run(argv, capture_output=True, text=True)
    wall = f"{time.monotonic() - t0:.0f} s"
    try:
        result = json.loads(r.stdout)
    except ValueError:
        result = None
    # exit status 1 with a result: the netlist check found mismatching cycles (kept, so that
    # they are reported)
    mismatches = (result or {}).get("netlist_check") or {}
    kept = r.returncode == 0 or (r.returncode == 1 and result is not None
                                 and mismatches.get("mismatches"))
    if not kept:
        err = path[:-len(".json")] + ".failed.txt"
        with open(err, "w") as f:
            f.write(r.stderr)
        return path, f"failed after {wall} (exit {r.returncode}): {r.stderr.strip()[-300:]}"
    if row[0] == "fuzzypi3":
        result = _with_meta(result, row, _generator_meta(row, outdir))
        text = json.dumps(result, sort_keys=True) + "\n"
    else:
        text = r.stdout
    with open(path, "w") as f:
        f.write(text)
    workdir = result.get("workdir")
    for name in ("nextpnr.log", "report.json"):
        # the routed critical path of the run (the work directory is reused by the next run
        # of the same top)
        src = workdir and os.path.join(workdir, name)
        if src and os.path.exists(src):
            shutil.copyfile(src, path[:-len(".json")] + ".nextpnr" + name[name.index("."):])
    if r.returncode == 1:
        return path, (f"ok after {wall}, NETLIST MISMATCH: {mismatches['mismatches']} "
                      "mismatching cycles")
    return path, f"ok after {wall}"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m synth.deep_sweep", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--table", choices=TABLES, default="deep",
                   help="deep: the deep-pipeline rows (default); dsp: the registered-DSP goal "
                        "rows, then the Fmax curve; channels: the --channels C rows and the "
                        "fuzzypi3 comparison (docs/channels.md)")
    p.add_argument("--dir", default="build/synth_deep")
    p.add_argument("--jobs", type=int, default=2, help="synthesis runs at once (default 2)")
    p.add_argument("--only", default="",
                   help="filters like n=16,f=100,d=fixed,t=ecp5,r=active,c=1024 (r: --rules; "
                        "'none' for the rows without it; c: --channels, channels table)")
    p.add_argument("--dry-run", action="store_true")
    a = p.parse_args(argv)
    sel = rows(a.table)
    for item in filter(None, a.only.split(",")):
        k, _, v = item.partition("=")
        idx = {"design": 0, "t": 1, "f": 2, "d": 3, "n": 4, "r": 5, "c": 6}.get(k)
        if idx is None:
            p.error(f"--only: unknown key {k!r} (design, t, f, d, n, r, c)")
        sel = [r for r in sel if len(r) > idx and str(r[idx]).lower() == v.lower()]
    if a.dry_run:
        for r in sel:
            if r[0] == "fuzzypi3":
                print("python " + " ".join(generate_command(r, a.dir)[1:]))
            print(" ".join(command(*r, outdir=a.dir)[1:]).replace("-m synth", "python -m synth",
                                                                  1))
        return 0
    os.makedirs(a.dir, exist_ok=True)
    done = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        for path, status in pool.map(lambda r: _run(r, a.dir), sel):
            print(f"[{_stamp()}] {path}: {status}", flush=True)
            if status == "exists" or status.startswith("ok"):
                done.append(path)
    if done:
        # python -m synth.report --add (a process of its own: synth.report reads this module's
        # rows, so importing it here would be an import cycle)
        return subprocess.run([sys.executable, "-m", "synth.report", "--add", *done]).returncode
    return 0


if __name__ == "__main__":
    sys.exit(main())
