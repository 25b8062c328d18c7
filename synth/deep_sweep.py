"""``python -m synth.deep_sweep``: the deep-pipeline tables of ``reports/synth.md``.

``--table deep`` (the default) runs ``python -m synth --target D --design X --arch pipeline
--fmax F [--divider fixed] --n N --t 10 --json`` for every selected row (ECP5 at 50 / 100 / 150
MHz, xc6v at 100 / 150 / 200 MHz). ``--table dsp`` runs the rows of the registered-DSP table
(``--rules all|active`` always given): first the goal rows in their order (ECP5 at 200 / 150 MHz,
xc6v at 300 / 250 MHz), then the Fmax curve (ECP5 100..250, xc6v 200..400). Each result is kept
as ``<dir>/<design>_<target>_f<F>_<divider>_n<N>[_<rules>].json`` (an existing file is not
re-run; after an ECP5 run nextpnr's log and report are copied beside it as
``....nextpnr.log`` and ``....nextpnr.json``), then the
results are merged into the CSV with ``python -m synth.report --add``. ``--only`` restricts the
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

__all__ = ["rows", "command", "result_path", "TABLES", "DSP_GOAL", "DSP_CURVE", "main"]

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

TABLES = ("deep", "dsp")


def rows(table="deep"):
    """(design, target, fmax, divider, n, rules) of a table.

    ``deep``: the N = 16, 100 MHz rows first; ``rules`` is None (no ``--rules`` option, the
    full rule set). ``dsp``: :data:`DSP_GOAL` then :data:`DSP_CURVE`.
    """
    if table == "dsp":
        return list(DSP_GOAL + DSP_CURVE)
    if table != "deep":
        raise ValueError(f"table must be one of {', '.join(TABLES)}, not {table!r}")
    out = []
    for n, design, target, divider in itertools.product(NS, DESIGNS, ("ecp5", "xc6v"),
                                                        DIVIDERS):
        for f in FMAX[target]:
            out.append((design, target, f, divider, n, None))
    return sorted(out, key=lambda r: (r[4] != 16, r[2] not in (100, 200), NS.index(r[4])))


def command(design, target, fmax, divider, n, rules=None):
    """argv of ``python -m synth`` for one row (``--rules`` only when ``rules`` is given)."""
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
    design, target, fmax, divider, n, rules = row
    tail = "" if rules is None else f"_{rules}"
    return os.path.join(outdir, f"{design}_{target}_f{fmax}_{divider}_n{n}{tail}.json")


def _stamp():
    return time.strftime("%H:%M:%S UTC", time.gmtime())


def _run(row, outdir):
    path = result_path(outdir, row)
    if os.path.exists(path):
        return path, "exists"
    argv = command(*row)
    print(f"[{_stamp()}] start {os.path.basename(path)}: python " + " ".join(argv[1:]),
          flush=True)
    t0 = time.monotonic()
    r = subprocess.run(argv, capture_output=True, text=True)
    wall = f"{time.monotonic() - t0:.0f} s"
    if r.returncode != 0:
        err = path[:-len(".json")] + ".failed.txt"
        with open(err, "w") as f:
            f.write(r.stderr)
        return path, f"failed after {wall} (exit {r.returncode}): {r.stderr.strip()[-300:]}"
    with open(path, "w") as f:
        f.write(r.stdout)
    try:
        workdir = json.loads(r.stdout).get("workdir")
    except ValueError:
        workdir = None
    for name in ("nextpnr.log", "report.json"):
        # the routed critical path of the run (the work directory is reused by the next run
        # of the same top)
        src = workdir and os.path.join(workdir, name)
        if src and os.path.exists(src):
            shutil.copyfile(src, path[:-len(".json")] + ".nextpnr" + name[name.index("."):])
    return path, f"ok after {wall}"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m synth.deep_sweep", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--table", choices=TABLES, default="deep",
                   help="deep: the deep-pipeline rows (default); dsp: the registered-DSP goal "
                        "rows, then the Fmax curve")
    p.add_argument("--dir", default="build/synth_deep")
    p.add_argument("--jobs", type=int, default=2, help="synthesis runs at once (default 2)")
    p.add_argument("--only", default="",
                   help="filters like n=16,f=100,d=fixed,t=ecp5,r=active (r: --rules; "
                        "'none' for the rows without it)")
    p.add_argument("--dry-run", action="store_true")
    a = p.parse_args(argv)
    sel = rows(a.table)
    for item in filter(None, a.only.split(",")):
        k, _, v = item.partition("=")
        idx = {"design": 0, "t": 1, "f": 2, "d": 3, "n": 4, "r": 5}.get(k)
        if idx is None:
            p.error(f"--only: unknown key {k!r} (design, t, f, d, n, r)")
        sel = [r for r in sel if str(r[idx]).lower() == v.lower()]
    if a.dry_run:
        for r in sel:
            print(" ".join(command(*r)[1:]).replace("-m synth", "python -m synth", 1))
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
