"""``python -m synth.explore.speed``: one grid serially and in parallel, wall times compared.

Runs ``python -m synth.explore GRID --workers 1`` and then ``--workers W`` (default 2), each
into a fresh folder under ``--out`` (nothing resumed), and writes the two wall times, the load
averages before and after each run and their ratio to ``--json`` (default ``OUT/speed.json``),
which ``python -m synth.explore --report --speed-json FILE`` puts into the report. A benchmark,
not a test: the figures depend on what else the machine runs.

    python -m synth.explore.speed --workers 2 -- --design tsfimm --arch oneshot,pipeline \\
        --n 4,5 --t 4 --target xc6v
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import time

from .engine import load_average

__all__ = ["main", "timed_run"]


def timed_run(grid, *, out, workers) -> dict:
    """Run the sweep of ``grid`` (explore arguments) into a fresh ``out``; wall time and load."""
    shutil.rmtree(out, ignore_errors=True)
    argv = [sys.executable, "-m", "synth.explore", *grid, "--out", out,
            "--workers", str(workers)]
    load_start = load_average()
    t0 = time.monotonic()
    proc = subprocess.run(argv)
    wall = round(time.monotonic() - t0, 1)
    return {"workers": workers, "wall_s": wall, "exit": proc.returncode,
            "load_start": load_start, "load_end": load_average(), "out": out}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    grid = []
    if "--" in argv:
        i = argv.index("--")
        argv, grid = argv[:i], argv[i + 1:]
    p = argparse.ArgumentParser(prog="python -m synth.explore.speed", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="build/explore_speed", metavar="DIR")
    p.add_argument("--json", metavar="FILE", help="default OUT/speed.json")
    a = p.parse_args(argv)
    if not grid:
        p.exit(2, f"{p.prog}: error: give the grid after '--' (explore arguments)\n")
    if a.workers < 2:
        p.exit(2, f"{p.prog}: error: --workers must be >= 2, not {a.workers}\n")
    serial = timed_run(grid, out=os.path.join(a.out, "serial"), workers=1)
    parallel = timed_run(grid, out=os.path.join(a.out, "parallel"), workers=a.workers)
    points = sum(1 for _ in open(os.path.join(parallel["out"], "results.csv"))) - 1 \
        if os.path.exists(os.path.join(parallel["out"], "results.csv")) else 0
    result = {"grid": grid, "points": points, "serial": serial, "parallel": parallel,
              "ratio": parallel["wall_s"] / serial["wall_s"],
              "command": shlex.join(["python", "-m", "synth.explore.speed", "--workers",
                                     str(a.workers), "--", *grid]),
              "cpu_count": os.cpu_count(), "utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    path = a.json or os.path.join(a.out, "speed.json")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)
    print(f"serial {serial['wall_s']} s, {a.workers} workers {parallel['wall_s']} s, "
          f"ratio {result['ratio']:.2f}; {path}")
    return 0 if serial["exit"] == parallel["exit"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
