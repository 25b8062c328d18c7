"""``python -m synth.deep_sweep``: the deep-pipeline table of ``reports/synth.md``.

Runs ``python -m synth --target D --design X --arch pipeline --fmax F [--divider fixed] --n N
--t 10 --json`` for every selected row (ECP5 at 50 / 100 / 150 MHz, xc6v at 100 / 150 / 200 MHz),
keeps each result as ``<dir>/<design>_<target>_f<F>_<divider>_n<N>.json`` (an existing file is
not re-run), then merges them into the CSV with ``python -m synth.report --add``. ``--only``
restricts the rows (e.g. ``--only n=16,f=100``); ``--dry-run`` prints the commands. Every row of
the report is produced by exactly the command printed for it.
"""

import argparse
import concurrent.futures
import itertools
import os
import subprocess
import sys

__all__ = ["rows", "command", "main"]

FMAX = {"ecp5": (50, 100, 150), "xc6v": (100, 150, 200)}
DESIGNS = ("tsfimm", "fuzzypi")
NS = (16, 8, 12)
DIVIDERS = ("fixed", "binary32")


def rows():
    """(design, target, fmax, divider, n) of the table, the N = 16, 100 MHz rows first."""
    out = []
    for n, design, target, divider in itertools.product(NS, DESIGNS, ("ecp5", "xc6v"),
                                                        DIVIDERS):
        for f in FMAX[target]:
            out.append((design, target, f, divider, n))
    return sorted(out, key=lambda r: (r[4] != 16, r[2] not in (100, 200), NS.index(r[4])))


def command(design, target, fmax, divider, n):
    cmd = [sys.executable, "-m", "synth", "--target", target, "--design", design, "--arch",
           "pipeline", "--fmax", str(fmax)]
    if divider != "binary32":
        cmd += ["--divider", divider]
    return cmd + ["--n", str(n), "--t", "10", "--json"]


def _run(row, outdir):
    design, target, fmax, divider, n = row
    path = os.path.join(outdir, f"{design}_{target}_f{fmax}_{divider}_n{n}.json")
    if os.path.exists(path):
        return path, "exists"
    r = subprocess.run(command(*row), capture_output=True, text=True)
    if r.returncode != 0:
        return path, f"failed: {r.stderr.strip()[-300:]}"
    with open(path, "w") as f:
        f.write(r.stdout)
    return path, "ok"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m synth.deep_sweep", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dir", default="build/synth_deep")
    p.add_argument("--jobs", type=int, default=2, help="synthesis runs at once (default 2)")
    p.add_argument("--only", default="", help="filters like n=16,f=100,d=fixed,t=ecp5")
    p.add_argument("--dry-run", action="store_true")
    a = p.parse_args(argv)
    sel = rows()
    for item in filter(None, a.only.split(",")):
        k, _, v = item.partition("=")
        idx = {"design": 0, "t": 1, "f": 2, "d": 3, "n": 4}.get(k)
        if idx is None:
            p.error(f"--only: unknown key {k!r} (design, t, f, d, n)")
        sel = [r for r in sel if str(r[idx]) == v]
    if a.dry_run:
        for r in sel:
            print(" ".join(command(*r)[1:]).replace("-m synth", "python -m synth", 1))
        return 0
    os.makedirs(a.dir, exist_ok=True)
    done = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        for path, status in pool.map(lambda r: _run(r, a.dir), sel):
            print(f"{path}: {status}", flush=True)
            if status in ("ok", "exists"):
                done.append(path)
    if done:
        from .report import main as report_main
        return report_main(["--add", *done])
    return 0


if __name__ == "__main__":
    sys.exit(main())
