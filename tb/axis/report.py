"""``python -m tb.axis.report``: run every AXI4-Stream configuration, write ``reports/axis.md``.

Runs :data:`tb.axis.configs.CI_CONFIGS` and :data:`~tb.axis.configs.SLOW_CONFIGS` (or
``--ci`` only), checks each as the pytest launcher does, and tabulates per configuration and
stream the samples sent, accepted and received, the mismatches and the samples lost at the
resets. ``--jobs`` runs configurations in parallel processes.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import sys
import time
from pathlib import Path

from golden.machine import machine

__all__ = ["main"]


def _one(cfg):
    from tb.axis.configs import check_streams, run_config
    from tb.launch import put_verilator_on_path

    put_verilator_on_path()
    design, handle, result, streams = run_config(cfg)
    error = None
    try:
        check_streams(result, streams)
    except AssertionError as exc:
        error = str(exc) or "check failed"
    return {"cfg": cfg, "latency": design.meta["latency"],
            "fifo": design.meta["axis"]["fifo_depth"], "streams": streams,
            "seconds": result.seconds, "error": error}


def _from_build(cfg):
    """The last run of ``cfg`` as recorded in its build directory (no simulation)."""
    import json

    from tb.axis.configs import build_dir_of, check_streams
    from tb.launch import RunResult, _parse_results

    d = build_dir_of(cfg)
    summary = d / "summary.jsonl"
    metas = sorted(d.glob("*.json"))
    if not summary.exists() or not metas:
        return None
    meta = json.loads(metas[0].read_text())
    streams = {s["stream"]: s for s in (json.loads(x) for x in summary.read_text().splitlines()
                                          if x)}
    tests = _parse_results(d / "results.xml")
    result = RunResult(build_dir=d, tests=tests, summaries=list(streams.values()), seconds=0.0)
    error = None
    try:
        assert not result.failed, result.failed
        check_streams(result, streams)
    except AssertionError as exc:
        error = str(exc) or "check failed"
    return {"cfg": cfg, "latency": meta["latency"], "fifo": meta["axis"]["fifo_depth"],
            "streams": streams, "seconds": 0.0, "error": error}


def _table(rows) -> str:
    lines = ["| configuration | latency | FIFO | stream | sent | accepted | received | absent "
             "| lost at reset | mismatches | cycles |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        for name, s in r["streams"].items():
            lines.append(f"| {r['cfg'].id} | {r['latency']} | {r['fifo']} | {name} | {s['sent']} "
                         f"| {s['accepted']} | {s['received']} | {s.get('absent', 0)} | "
                         f"{s.get('lost_at_reset', 0)} | {s['mismatches']} | {s.get('cycles', '')} |")
    return "\n".join(lines)


def _simulators() -> str:
    import subprocess

    from tb.launch import verilator_bin_dir

    out = []
    for argv in (["iverilog", "-V"], [str(verilator_bin_dir() / "verilator"), "--version"]):
        try:
            line = subprocess.run(argv, capture_output=True, text=True,
                                  timeout=60).stdout.splitlines()[0]
        except (OSError, IndexError, subprocess.SubprocessError):
            line = f"{argv[0]} (version unknown)"
        out.append(line.strip())
    from importlib import metadata

    out[1] = f"Verilator {metadata.version('verilator')} (PyPI wheel, {out[1]})"
    return "; ".join(out)


def _wall(args, wall, count):
    if args.from_build:
        return f"tabulated from the last runs in tb/sim_build/ ({count} configurations)"
    return f"wall time {wall / 60:.1f} min for {count} configurations"


def main(argv=None) -> int:
    from tb.axis.configs import CI_CONFIGS, SLOW_CONFIGS

    p = argparse.ArgumentParser(prog="python -m tb.axis.report", description=__doc__)
    p.add_argument("--ci", action="store_true", help="only the CI configurations")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--report", default="reports/axis.md")
    p.add_argument("--from-build", action="store_true",
                   help="tabulate the last runs recorded in tb/sim_build/ instead of running "
                        "(configurations never run are listed as missing)")
    args = p.parse_args(argv)
    cfgs = list(CI_CONFIGS) + ([] if args.ci else list(SLOW_CONFIGS))
    t0 = time.monotonic()
    missing = []
    if args.from_build:
        rows = [r for r in map(_from_build, cfgs) if r is not None]
        missing = [c for c in cfgs if c not in [r["cfg"] for r in rows]]
        cfgs = [r["cfg"] for r in rows]
    else:
        with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            rows = list(pool.map(_one, cfgs))
    wall = time.monotonic() - t0
    failed = [r for r in rows if r["error"]]
    totals = {k: sum(s[k] for r in rows for s in r["streams"].values())
              for k in ("sent", "accepted", "received", "mismatches")}
    absent = sum(s.get("absent", 0) for r in rows for s in r["streams"].values())
    lost = sum(s.get("lost_at_reset", 0) for r in rows for s in r["streams"].values())
    import cocotb
    import cocotbext.axi

    text = f"""# AXI4-Stream interface: cocotbext-axi benches

Generated by `make axis-all` (`python -m tb.axis.report`). Every configuration is generated with
`--interface axis` and driven by cocotbext-axi {cocotbext.axi.__version__} (`AxiStreamSource`
with pause generators for random `tvalid` gaps, `AxiStreamSink` with pause generators for random
`tready` back-pressure, `AxiStreamMonitor` on `s_axis` for what the core accepted) under
cocotb {cocotb.__version__}; each result is compared in order with the golden model
(`golden.general.model.evaluate`, `golden.fuzzypi.run`, per channel for a channel core). Streams:
`one_per_clock` (no pause on either side: the samples must be accepted and the results leave on
consecutive clocks),
`valid_gaps`, `backpressure`, `bursty` (stalls of up to three FIFO depths on both sides),
`long_random` (both sides random), `reset_mid_stream` (four `aresetn` pulses with samples in
flight: the results of the samples accepted before a reset come out as a prefix, at most a FIFO
depth is lost, the rest matches the model from reset). A channel core's stream carries some
tags >= C on `s_axis_tid`: such a sample is accepted and gives no result (`absent`; accepted =
received + absent + lost at reset). `cycles` is the length of the stream in clocks.

Machine: {machine()}, shared with other jobs; {_wall(args, wall, len(cfgs))}. Simulators:
{_simulators()}.

**Totals: {totals['sent']} samples sent, {totals['accepted']} accepted, {totals['received']}
received, {absent} absent (channel tags >= C), {lost} lost at the resets (accepted minus received
and absent, all in `reset_mid_stream`),
{totals['mismatches']} mismatches; {len(failed)} configuration(s) failed a check.**

{_table(rows)}
"""
    if missing:
        text += ("\n## Not run\n\n" + "\n".join(f"- {c.id}" for c in missing) + "\n")
    if failed:
        text += "\n## Failed checks\n\n" + "\n".join(f"- {r['cfg'].id}: {r['error']}"
                                                   for r in failed) + "\n"
    Path(args.report).write_text(text)
    print(f"{args.report}: {len(cfgs)} configurations, {len(failed)} failed, "
          f"{totals['mismatches']} mismatches")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
