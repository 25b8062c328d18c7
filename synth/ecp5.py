"""Yosys ``synth_ecp5`` + nextpnr-ecp5: a real place-and-route on a Lattice ECP5 LFE5U-85F.

Fmax is nextpnr's post-route figure for the clock ``clk``. The design is wrapped with input
registers (:mod:`synth.wrapper`) unless told otherwise, so that the inference from the input ports
to the first register is a timed register-to-register path.

The other pins are left to the placer (``--lpf-allow-unconstrained``). The clock can be put on a
dedicated clock input (``clock_pin``, written to ``clock.lpf``): :data:`CLOCK_PIN` is G2, the
PCLKT6_0 input of the CABGA381 package that boards such as the ULX3S use for their oscillator.
Left unconstrained, the clock pad lands wherever the placer puts it, and from some pads router2
cannot reach the global clock network ("Failed to route arc ... to G_CLKI_TDCC0"), so
``python -m synth`` constrains it for every design placed for a target clock (``--fmax``).
"""

import json
import math
import os
import re
import shutil

from . import tools
from .netlist_check import write_command
from .wrapper import wrap

__all__ = ["yosys_script", "nextpnr_argv", "parse_report", "parse_stat", "critical_path",
           "run_ecp5", "best_of_seeds", "place_within_reach", "ripup_target", "PLACER_TIMING_WEIGHT",
           "RIPUP_REACH", "RIPUP_GRID_MHZ", "DEFAULT_PACKAGE", "DEFAULT_DEVICE_FLAG", "CLOCK_PIN", "clock_lpf"]

DEFAULT_DEVICE_FLAG = "--85k"
DEFAULT_PACKAGE = "CABGA381"
#: A primary clock input (PCLKT6_0) of the LFE5U CABGA381 package.
CLOCK_PIN = "G2"


#: An instance of a parameterised ECP5 primitive (the MULT18X18D of hdl_gen.dsp).
_PRIMITIVE_RE = re.compile(r"^\s*MULT18X18D\s*#", re.M)


def yosys_script(top, *, verilog_file="design.v", primitives=False):
    """Yosys script of the ECP5 flow. ``primitives``: the design instantiates ECP5 primitives
    with parameters (the MULT18X18D of :mod:`hdl_gen.dsp`); it then goes through RTLIL before
    ``synth_ecp5`` (read from Verilog, a module whose submodule the file defines after it keeps
    its source for a second elaboration; once ``abc9`` has derived the primitive, the last
    ``hierarchy`` of ``synth_ecp5`` elaborates the flattened top again from that source and
    fails on its submodules, gone after ``flatten``)."""
    through_rtlil = [f"hierarchy -top {top}", "write_rtlil design.il", "design -reset",
                     "read_rtlil design.il"] if primitives else []
    return "\n".join([
        f"read_verilog {verilog_file}",
        *through_rtlil,
        f"synth_ecp5 -top {top} -json ecp5.json",
        "tee -q -o stat_ecp5.json stat -json",
        # the netlist nextpnr places, as Verilog, for the netlist check (synth.netlist_check)
        write_command(),
        "",
    ])


#: The heap placer's timing weight (``--placer-heap-timingweight``; nextpnr's own default
#: is 10). See synth/README.md, "Seeds and placer options", for what it was chosen on.
PLACER_TIMING_WEIGHT = 30


def nextpnr_argv(*, freq_mhz, seed, router, lpf=None, tmg_ripup=True,
                 timing_weight=PLACER_TIMING_WEIGHT, report="report.json"):
    """nextpnr-ecp5 command line (85k device, CABGA381, report in ``report``; the
    constraints file ``lpf`` when given; the heap placer's ``timing_weight``, None for
    nextpnr's default; with router2 and ``tmg_ripup``, its timing-driven rip-up,
    ``--tmg-ripup``)."""
    if timing_weight is not None and (isinstance(timing_weight, bool)
                                      or not isinstance(timing_weight, int)
                                      or not 0 <= timing_weight <= 1000):
        raise ValueError(f"timing_weight must be an integer from 0 to 1000 or None, "
                         f"not {timing_weight!r}")
    return [tools.NEXTPNR_ECP5, DEFAULT_DEVICE_FLAG, "--package", DEFAULT_PACKAGE,
            "--json", "ecp5.json", *(["--lpf", lpf] if lpf else []),
            "--lpf-allow-unconstrained", "--timing-allow-fail",
            "--freq", f"{freq_mhz:g}", "--seed", str(seed), "--router", router,
            *(["--placer-heap-timingweight", str(timing_weight)]
              if timing_weight is not None else []),
            *(["--tmg-ripup"] if tmg_ripup and router == "router2" else []),
            "--report", report]


#: How far router2's timing-driven rip-up (``--tmg-ripup``) is taken to reach beyond the best
#: placement routed without it. Measured, the best with it over the best without it: 1.13 on
#: the active-rule TS-FIMM at ``--fmax 200`` (200.76 / 177.9 MHz, seeds 1 to 3) and 1.11 on
#: the active Fuzzy-PI (189.14 / 170.16, seeds 1 to 4); one seed's gain was up to 1.18.
RIPUP_REACH = 1.2
#: The rip-up's target clock out of reach of a request is a multiple of this (MHz), so that
#: one design asked for two clocks out of its reach is routed for the same one.
RIPUP_GRID_MHZ = 25


def best_of_seeds(place, seeds, *, freq_mhz, **tags):
    """Place and route with each of ``seeds`` in turn until one meets ``freq_mhz``; return
    ``(best, runs)``.

    ``place(seed)`` runs the tool and returns ``(fmax_mhz, wall_s)``. ``runs`` lists every
    run made (``seed``, ``fmax_mhz``, ``nextpnr_wall_s`` and the ``tags``) in order; ``best``
    is the run of the highest Fmax (the first of equal ones). The sweep stops at the first
    seed whose Fmax is at least ``freq_mhz``, so a request that the first seed meets costs one
    run.
    """
    seeds = list(seeds)
    if not seeds or any(not isinstance(s, int) or isinstance(s, bool) or s < 0 for s in seeds):
        raise ValueError(f"seeds must be a non-empty list of integers >= 0, not {seeds!r}")
    runs = []
    for seed in seeds:
        fmax, wall = place(seed)
        runs.append({"seed": seed, **tags, "fmax_mhz": fmax, "nextpnr_wall_s": round(wall, 1)})
        if fmax >= freq_mhz:
            break
    return max(runs, key=lambda r: r["fmax_mhz"]), runs


def ripup_target(freq_mhz, probe_mhz, *, reach=RIPUP_REACH, grid=RIPUP_GRID_MHZ):
    """The clock the rip-up is aimed at after runs without it reached ``probe_mhz`` at best:
    ``freq_mhz`` if ``probe_mhz · reach`` gets there, else that bound rounded down to a
    multiple of ``grid`` (at least ``probe_mhz``, which is met already)."""
    bound = probe_mhz * reach
    if bound >= freq_mhz:
        return freq_mhz
    return max(grid * math.floor(bound / grid), math.floor(probe_mhz))


def place_within_reach(place, seeds, *, freq_mhz, reach=RIPUP_REACH, grid=RIPUP_GRID_MHZ):
    """Place for ``freq_mhz``, with the rip-up aimed within reach; return ``(best, runs)`` as
    :func:`best_of_seeds`.

    ``place(seed, target_mhz, tmg_ripup)`` runs the tool and returns ``(fmax_mhz, wall_s)``.
    First the seeds are placed without the rip-up at ``freq_mhz`` (a minute or two each),
    stopping at the first that meets it: that run is then the result. Otherwise the seeds
    are placed again with the rip-up, in turn, until one meets ``freq_mhz``. The first is
    aimed at :func:`ripup_target` of the best Fmax so far (``freq_mhz`` if that Fmax times
    ``reach`` gets there); a run that meets its target raises the next one's the same way,
    one that misses it leaves it. Asked for a clock far out of reach, router2's rip-up keeps
    iterating for tens of minutes per seed and ends below what a smaller request gives (the
    active-rule TS-FIMM at ``--fmax 250``: seed 1 still routing after 17 minutes); aimed
    within reach it converges in minutes. The result is the best of all runs; each records
    its ``target_mhz`` and ``tmg_ripup``.
    """
    seeds = list(seeds)
    probe, runs = best_of_seeds(lambda s: place(s, freq_mhz, False), seeds,
                                freq_mhz=freq_mhz, target_mhz=freq_mhz, tmg_ripup=False)
    if probe["fmax_mhz"] >= freq_mhz:
        return probe, runs
    target = ripup_target(freq_mhz, probe["fmax_mhz"], reach=reach, grid=grid)
    for seed in seeds:
        _, (run,) = best_of_seeds(lambda s: place(s, target, True), [seed], freq_mhz=target,
                                  target_mhz=target, tmg_ripup=True)
        runs.append(run)
        if run["fmax_mhz"] >= freq_mhz:
            break
        if run["fmax_mhz"] >= target:
            target = ripup_target(freq_mhz, run["fmax_mhz"], reach=reach, grid=grid)
    return max(runs, key=lambda r: r["fmax_mhz"]), runs


def clock_lpf(clock, site):
    """LPF text that puts the port ``clock`` on the package pin ``site``."""
    return (f'LOCATE COMP "{clock}" SITE "{site}";\n'
            f'IOBUF PORT "{clock}" IO_TYPE=LVCMOS33;\n')


def parse_stat(stat):
    """LUT4, flip-flop, carry, multiplier and block RAM counts from Yosys ``stat -json`` after
    synth_ecp5."""
    cells = {k: int(v) for k, v in stat["design"]["num_cells_by_type"].items()}
    return {"lut4": cells.get("LUT4", 0), "ff": cells.get("TRELLIS_FF", 0),
            "ccu2c": cells.get("CCU2C", 0), "mult18": cells.get("MULT18X18D", 0),
            "dp16kd": cells.get("DP16KD", 0),
            "alu54": cells.get("ALU54B", 0), "yosys_cells": dict(sorted(cells.items()))}


def parse_report(report, *, clock="clk"):
    """Post-route Fmax (MHz) and utilisation from nextpnr's ``--report`` JSON.

    Returns
    -------
    dict
        ``fmax_mhz`` (achieved), ``constraint_mhz``, ``utilization``
        ({bel type: [used, available]}).
    """
    fmax = report.get("fmax", {})
    key = next((k for k in fmax if k == clock or f"${clock}$" in k), None)
    if key is None:
        if len(fmax) != 1:
            raise ValueError(f"no Fmax for clock {clock!r} in the report (clocks: {list(fmax)})")
        key = next(iter(fmax))
    util = {k: [v["used"], v["available"]] for k, v in report.get("utilization", {}).items()
            if v.get("used")}
    return {"fmax_mhz": round(float(fmax[key]["achieved"]), 3),
            "constraint_mhz": float(fmax[key]["constraint"]), "utilization": util}


def critical_path(report, *, largest=5):
    """The routed critical path of nextpnr's ``--report`` JSON (its first ``critical_paths``
    entry, the clock's own path).

    Returns
    -------
    dict or None
        ``total_ns``, ``logic_ns`` (clock-to-out, cell and setup delays), ``routing_ns``,
        ``cells`` (the cells on the path in order, each with its location), ``largest`` (the
        ``largest`` biggest steps: delay, type, from cell.port, to cell.port), or None if the
        report has no path.
    """
    paths = report.get("critical_paths") or []
    if not paths or not paths[0].get("path"):
        return None
    steps = paths[0]["path"]

    def end(x):
        return f"{x.get('cell', '?')}.{x.get('port', '?')}"

    cells = []
    for st in steps:
        for side in ("from", "to"):
            c = st.get(side, {})
            name = f"{c.get('cell', '?')} @({','.join(str(v) for v in c.get('loc', ()))})"
            if not cells or cells[-1] != name:
                cells.append(name)
    routing = sum(float(st.get("delay", 0)) for st in steps if st.get("type") == "routing")
    total = sum(float(st.get("delay", 0)) for st in steps)
    big = sorted(steps, key=lambda st: -float(st.get("delay", 0)))[:largest]
    return {"total_ns": round(total, 3), "logic_ns": round(total - routing, 3),
            "routing_ns": round(routing, 3), "cells": cells,
            "largest": [(round(float(st.get("delay", 0)), 3), st.get("type"),
                         end(st.get("from", {})), end(st.get("to", {}))) for st in big]}


def run_ecp5(source, *, workdir, timeout_s=3600.0, freq_mhz=25.0, seeds=(1,), router="router2",
             wrapper=True, clock_pin=None, tmg_ripup=True, timing_weight=PLACER_TIMING_WEIGHT):
    """Synthesise and route ``source`` on an LFE5U-85F; return the result dictionary.

    Parameters
    ----------
    source : synth.source.Source
        Design.
    workdir : str or os.PathLike
        Directory for all files of the run.
    timeout_s : float
        Limit for each of the two tool runs.
    freq_mhz : float
        Target clock given to nextpnr (the placer and router optimise towards it; with
        ``--timing-allow-fail`` the achieved Fmax is reported whatever it is).
    seeds : sequence of int
        nextpnr seeds, tried in turn until one meets ``freq_mhz`` (:func:`best_of_seeds`;
        with ``tmg_ripup``, after a first run without it, :func:`place_within_reach`);
        the result is the best run's (its report and log become ``report.json`` and
        ``nextpnr.log``), and ``seed_runs`` lists every run. Fmax varies with the seed, for
        the deep pipelines by up to 20 % (docs/deep_pipeline.md).
    router : {"router1", "router2"}
        nextpnr router; router2 converges on the large one-shot designs.
    wrapper : bool
        Add input registers (:func:`synth.wrapper.wrap`).
    clock_pin : str or None
        Package pin of the clock (for example :data:`CLOCK_PIN`); None leaves it to the placer.
    tmg_ripup : bool
        With router2, its timing-driven rip-up (``--tmg-ripup``).
    timing_weight : int or None
        The heap placer's timing weight (``--placer-heap-timingweight``); None: nextpnr's.
    """
    if router not in ("router1", "router2"):
        raise ValueError(f"router must be 'router1' or 'router2', not {router!r}")
    if not freq_mhz > 0:
        raise ValueError(f"freq_mhz must be > 0, not {freq_mhz!r}")
    # the clock port: aclk for the AXI4-Stream tops (--interface axis), else clk
    clock = "aclk" if any(p.name == "aclk" for p in source.ports) else "clk"
    design = wrap(source, clock=clock) if wrapper else source
    os.makedirs(workdir, exist_ok=True)
    with open(os.path.join(workdir, "design.v"), "w") as f:
        f.write(design.verilog)
    with open(os.path.join(workdir, "ecp5.ys"), "w") as f:
        f.write(yosys_script(design.top, primitives=_PRIMITIVE_RE.search(design.verilog)
                             is not None))
    t_syn = tools.run_tool([tools.YOSYS, "-q", "-l", "ecp5_yosys.log", "ecp5.ys"], cwd=workdir,
                           log_path=os.path.join(workdir, "ecp5_yosys.stdout"),
                           timeout_s=timeout_s)
    lpf = None
    if clock_pin is not None:
        if not isinstance(clock_pin, str) or not clock_pin.isalnum():
            raise ValueError(f"clock_pin must be a package pin name such as {CLOCK_PIN!r}, "
                             f"not {clock_pin!r}")
        lpf = "clock.lpf"
        with open(os.path.join(workdir, lpf), "w") as f:
            f.write(clock_lpf(clock, clock_pin))
    def name_of(seed, ripup):
        return f"s{seed}" if ripup or not tmg_ripup else f"s{seed}_probe"

    def argv_of(seed, target, ripup):
        return nextpnr_argv(freq_mhz=target, seed=seed, router=router, lpf=lpf,
                            tmg_ripup=ripup, timing_weight=timing_weight,
                            report=f"report_{name_of(seed, ripup)}.json")

    def place(seed, target, ripup):
        name = name_of(seed, ripup)
        wall = tools.run_tool(argv_of(seed, target, ripup) + ["--log", f"nextpnr_{name}.log"],
                              cwd=workdir, log_path=os.path.join(workdir, f"nextpnr_{name}.stdout"),
                              timeout_s=timeout_s)
        with open(os.path.join(workdir, f"report_{name}.json")) as f:
            fmax = parse_report(json.load(f), clock=clock)["fmax_mhz"]
        tools.progress(f"nextpnr seed {seed}{'' if ripup else ' (without --tmg-ripup)'}: "
                       f"{fmax:g} MHz ({'meets' if fmax >= target else 'below'} {target:g})")
        return fmax, wall

    if tmg_ripup and router == "router2":
        best, runs = place_within_reach(place, seeds, freq_mhz=freq_mhz)
    else:
        best, runs = best_of_seeds(lambda s: place(s, freq_mhz, False), seeds,
                                   freq_mhz=freq_mhz, target_mhz=freq_mhz, tmg_ripup=False)
    seed, ripup = best["seed"], best["tmg_ripup"]
    for name in ("report", "nextpnr"):
        ext = "json" if name == "report" else "log"
        shutil.copyfile(os.path.join(workdir, f"{name}_{name_of(seed, ripup)}.{ext}"),
                        os.path.join(workdir, f"{name}.{ext}"))
    argv = argv_of(seed, best["target_mhz"], ripup)
    argv[argv.index("--report") + 1] = "report.json"
    t_pnr = sum(r["nextpnr_wall_s"] for r in runs)
    with open(os.path.join(workdir, "stat_ecp5.json")) as f:
        stat = parse_stat(json.load(f))
    with open(os.path.join(workdir, "report.json")) as f:
        rep = parse_report(json.load(f), clock=clock)
    wff = design.meta.get("timing_wrapper", {}).get("ff", 0) if wrapper else 0
    result = {"target": "ecp5", "top": source.top, **source.config,
              "fmax_mhz": rep["fmax_mhz"], "constraint_mhz": rep["constraint_mhz"],
              "lut4": stat["lut4"], "ff": stat["ff"] - wff, "ff_with_wrapper": stat["ff"],
              "ccu2c": stat["ccu2c"], "mult18": stat["mult18"], "dp16kd": stat["dp16kd"],
              "utilization": rep["utilization"], "yosys_cells": stat["yosys_cells"],
              "wrapper": "input registers" if wrapper else "none", "wrapper_ff": wff,
              "clock_pin": clock_pin,
              "device": "LFE5U-85F CABGA381 (nextpnr --85k)", "router": router, "seed": seed,
              "place_target_mhz": best["target_mhz"], "seed_runs": runs,
              "tool": f"{tools.yosys_version()}; nextpnr-ecp5 {tools.nextpnr_ecp5_version()}",
              "flow": f"synth_ecp5 -top {design.top}; nextpnr-ecp5 " + " ".join(argv[1:]),
              "yosys_wall_s": round(t_syn, 1), "nextpnr_wall_s": round(t_pnr, 1)}
    return result
