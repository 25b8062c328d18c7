"""Post-synthesis netlist check: the netlist Yosys wrote, simulated against the golden model.

After synthesis each flow writes the mapped design as Verilog (``netlist.v`` in the run's
workdir, ``write_verilog -noattr``: after ``synth_xilinx`` for xc6v, after ``synth_ecp5`` and
before nextpnr for ECP5). :func:`check_netlist` compiles it with Verilator together with the
simulation models of its cells and runs it in the bulk harness (:mod:`tb.bulk`) against the
golden model of the generated design, every output compared with ``==`` on every cycle. What
synthesis may get wrong and RTL simulation cannot see (a ``keep`` lost, a register retimed
wrongly, a cell mapped to the wrong function) shows here as mismatches.

The cell models (:func:`cell_models`):

- xc6v: Yosys's ``share/xilinx/cells_sim.v`` (LUTs, CARRY4, FD*, DSP48E1, the I/O buffers);
- ECP5: Yosys's ``share/ecp5/cells_sim.v`` (LUT4, PFUMX, L6MUX21, CCU2C, TRELLIS_FF, ...) and
  :data:`MODELS_DIR` ``/MULT18X18D.v`` and ``/DP16KD.v``: Yosys ships only blackboxes of the
  multiplier (it maps every multiplication to it) and of the block RAM (the state memories of
  a channel core, :mod:`hdl_gen.bram`, and any memory Yosys maps to it).

A netlist that instantiates a cell none of them defines with a body is refused with a
one-line error naming the cells: a blackbox would simulate as nothing, not as the hardware.

The ECP5 netlist is that of the timing wrapper (:mod:`synth.wrapper`, one register on every
input) unless ``--no-wrapper``: it is what nextpnr places, and its latency is one cycle more.
"""

import os
import re
import time
from pathlib import Path

import hdl_gen

__all__ = ["DEFAULT_SAMPLES", "GATE_LEVEL_RATE", "MODELS_DIR", "NETLIST_FILE", "VERILATOR_FLAGS", "CELL_LIBRARIES",
           "write_command", "cell_models", "instantiated_cells", "defined_modules", "simulation_source",
           "NetlistCheck", "plan_check", "check_netlist"]

#: Samples of the check when a design is generated and ``--netlist-check`` is not given.
DEFAULT_SAMPLES = 100_000
#: Our simulation models of primitives Yosys ships no model of (package data of hdl_gen).
MODELS_DIR = Path(hdl_gen.__file__).resolve().parent / "models"
#: Samples per second of a gate-level netlist in the bulk harness (the estimate shown before
#: the stream; the TS-FIMM-OS N = 4, T = 2 xc6v netlist runs at about 30,000 on two cores).
GATE_LEVEL_RATE = 20_000
#: Verilator options of a netlist build: no DFG optimisation (on a Yosys xc6v netlist of the
#: TS-FIMM-OS N = 4, T = 2, Verilator 5's DFG pass stops with "Internal Error ...
#: V3DfgRegularize.cpp: Mismatched vertices"; at gate level it gains little anyway), and the
#: run-once code (constructors, initial values: megabytes of C++ for a netlist) compiled
#: without optimisation, which shortens the build by about a third.
VERILATOR_FLAGS = ("-fno-dfg", "-MAKEFLAGS", "OPT_SLOW=-O0")
#: The netlist's file name in the run's workdir.
NETLIST_FILE = "netlist.v"
#: Per flow: Yosys's cell libraries (relative to its share directory) and our models.
CELL_LIBRARIES = {"xc6v": (("xilinx/cells_sim.v",), ()),
                  "ecp5": (("ecp5/cells_sim.v",), ("MULT18X18D.v", "DP16KD.v"))}

_INCLUDE = re.compile(r'^\s*`include\s+"([^"]+)"\s*$', re.M)
_MODULE = re.compile(r"^\s*((?:\(\*[^*]*\*\)\s*)*)module\s+(\\\S+|[A-Za-z_][\w$]*)", re.M)
_KEYWORDS = frozenset({"module", "endmodule", "input", "output", "inout", "wire", "reg",
                       "assign", "always", "initial", "begin", "end", "if", "else", "case",
                       "endcase", "parameter", "localparam", "integer", "genvar", "generate",
                       "endgenerate", "function", "endfunction", "task", "endtask", "signed"})
# write_verilog puts each cell instance at two spaces: ``  TYPE #(`` or ``  TYPE \name (``
_INSTANCE = re.compile(r"^  (\\\S+|[A-Za-z_][\w$]*)\s+(?:#\s*\(|\\\S+\s*\(|[A-Za-z_][\w$]*\s*\()",
                       re.M)


def write_command(path=NETLIST_FILE):
    """The Yosys command that writes the netlist the check simulates."""
    return f"write_verilog -noattr {path}"


def _inline(path, seen=()):
    """The text of ``path`` with its ``include`` directives replaced by the files' text."""
    path = Path(path)
    if path in seen:
        raise ValueError(f"{path.name} includes itself")
    text = path.read_text()

    def repl(m):
        return _inline(path.parent / m.group(1), seen + (path,)) + "\n"
    return _INCLUDE.sub(repl, text)


def cell_models(target):
    """``[(name, text)]``: the cell libraries of ``target``'s netlist, includes inlined.

    ``name`` is ``yosys:<path under share>`` or ``hdl_gen/models/<file>`` (never an absolute
    path: it goes into the JSON).
    """
    from .tools import yosys_share_dir

    if target not in CELL_LIBRARIES:
        raise ValueError(f"target must be one of {', '.join(CELL_LIBRARIES)}, not {target!r}")
    share = Path(yosys_share_dir())
    yosys, ours = CELL_LIBRARIES[target]
    out = [(f"yosys:{rel}", _inline(share / rel)) for rel in yosys]
    out += [(f"hdl_gen/models/{name}", (MODELS_DIR / name).read_text()) for name in ours]
    return out


def defined_modules(text):
    """``{module name: True when it has a body, False for a (* blackbox *)}``."""
    out = {}
    for m in _MODULE.finditer(text):
        out[m.group(2).lstrip("\\")] = "blackbox" not in m.group(1)
    return out


def instantiated_cells(netlist):
    """Names of the cell types a ``write_verilog`` netlist instantiates (sorted)."""
    return sorted({m.group(1).lstrip("\\") for m in _INSTANCE.finditer(netlist)
                   if m.group(1) not in _KEYWORDS})


def simulation_source(netlist, target):
    """One Verilog text: the netlist, then the cell models of ``target``.

    Raises
    ------
    ValueError
        A cell of the netlist has no model with a body, or two libraries define one module.
    """
    libs = cell_models(target)
    defined = {}
    for name, text in libs:
        for mod, body in defined_modules(text).items():
            if mod in defined and body and defined[mod][1]:
                raise ValueError(f"the cell models {defined[mod][0]} and {name} both define "
                                 f"{mod}")
            if body or mod not in defined:
                defined[mod] = (name, body)
    own = defined_modules(netlist)
    missing = [c for c in instantiated_cells(netlist)
               if c not in own and not defined.get(c, ("", False))[1]]
    if missing:
        raise ValueError(f"the {target} netlist instantiates {', '.join(missing)}, which no "
                         f"simulation model defines (a blackbox is not a model); the netlist "
                         f"check cannot simulate it (give --netlist-check 0)")
    parts = [netlist.rstrip() + "\n"]
    for name, text in libs:
        # a library's blackbox of a cell another library models is left out (two definitions
        # of one module: a simulator may take the empty one)
        for mod, (where, body) in defined.items():
            if body and where != name:
                text = _drop_blackbox(text, mod)
        parts.append(f"\n// ---- cell models: {name}\n{text.rstrip()}\n")
    return "".join(parts)


def _drop_blackbox(text, module):
    """``text`` without its ``(* blackbox *)`` definition of ``module``, if it has one."""
    return re.sub(r"\(\*\s*blackbox\s*\*\)\s*module\s+\\?" + re.escape(module)
                  + r"\b.*?\bendmodule\b", "", text, flags=re.S)


class NetlistCheck:
    """What the check of one run needs, found before synthesis (:func:`plan_check`).

    Attributes
    ----------
    samples : int
    kwargs : dict
        Generator keywords (those of :func:`hdl_gen.generate.build`).
    meta : dict
        The generator's metadata (ports, latency).
    golden : tb.bulk.golden_side.GoldenConfig
    """

    def __init__(self, samples, kwargs, meta, golden, seed=1):
        self.samples = samples
        self.kwargs = kwargs
        self.meta = meta
        self.golden = golden
        self.seed = seed


def plan_check(samples, *, kwargs, meta, requested):
    """The :class:`NetlistCheck` of a run, or None when there is none to do.

    Parameters
    ----------
    samples : int
        Random samples (0: no check).
    kwargs : dict or None
        Generator keywords; None when the Verilog was not generated (no golden model).
    meta : dict
        The generator's metadata.
    requested : bool
        ``--netlist-check`` was given: a check that cannot be done is then an error (one line,
        ValueError), not a silent null.

    Returns
    -------
    (NetlistCheck or None, str or None)
        The check and, when there is none, why (``None`` when it was turned off).
    """
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 0:
        raise ValueError(f"--netlist-check must be an integer >= 0 (samples), not {samples!r}")
    if samples == 0:
        return None, None
    if kwargs is None or not meta:
        why = "the Verilog was not generated (--verilog): there is no golden model to compare with"
        if requested:
            raise ValueError(f"--netlist-check: {why}; give --design ... or --netlist-check 0")
        return None, why
    from tb.bulk.golden_side import UnknownOption, golden_config
    from tb.bulk.verilated import ports_of

    try:
        names = {p["name"] for p in meta["ports"]}
        strobes = {"clk", "rst", "in_valid", "out_valid"}
        if not strobes <= names:
            raise UnknownOption(f"the top lacks the ports {sorted(strobes - names)} the bulk "
                                f"harness drives")
        ports_of(meta)
        cfg = golden_config(kwargs, meta)
    except (UnknownOption, TypeError, ValueError, KeyError) as exc:
        why = f"the bulk harness cannot check this design ({exc})"
        if requested:
            raise ValueError(f"--netlist-check: {why}; give --netlist-check 0") from None
        return None, why
    return NetlistCheck(samples, kwargs, meta, cfg), None


def check_netlist(check, *, netlist_path, top, target, latency, input_delay=0, build_root=None, jobs=None,
                  log=None):
    """Simulate the netlist in the bulk harness against the golden model.

    Parameters
    ----------
    check : NetlistCheck
        From :func:`plan_check`.
    netlist_path : str or os.PathLike
        The ``write_verilog`` netlist.
    top : str
        Its top module (the generated top, or the ECP5 timing wrapper's).
    target : {"xc6v", "ecp5"}
        The flow (chooses the cell models).
    latency : int
        Clock edges from a sample to its result at the netlist's ports.
    input_delay : int
        Registers between the ports and the core (1 for the ECP5 timing wrapper): the core
        sees a reset that many cycles late (``in_ready`` of a channel core follows it).
    build_root : str or os.PathLike, optional
        Where Verilator builds the harness (default: ``netlist_sim`` beside the netlist).
    jobs : int, optional
        Golden-model threads (as ``python -m tb.bulk --jobs``).
    log : callable, optional
        Progress lines (the Verilator build, the samples checked).

    Returns
    -------
    dict
        ``samples``, ``mismatches`` (mismatching cycles), ``cycles``, ``first_mismatch``,
        ``seed``, ``top``, ``latency``, ``cells`` (the cell types simulated), ``models``,
        ``build_s`` (Verilator, 0 when the build was up to date), ``sim_s`` (stimulus,
        simulation and comparison), ``samples_per_s`` and ``wall_s``.
    """
    from tb.bulk.check import check_stream, duration
    from tb.bulk.verilated import build_library, ports_of

    t0 = time.monotonic()
    netlist_path = Path(netlist_path)
    netlist = netlist_path.read_text()
    text = simulation_source(netlist, target)
    inputs, outputs = ports_of(check.meta)
    root = Path(build_root) if build_root else netlist_path.parent / "netlist_sim"
    cells = instantiated_cells(netlist)
    if log:
        log(f"netlist check: {netlist_path.name} ({os.path.getsize(netlist_path) / 1e6:.1f} MB, "
            f"{len(cells)} cell types), Verilator build of {top} with its cell models")
    lib = build_library(text, top=top, inputs=inputs, outputs=outputs, lint_waive_all=True,
                        build_root=root, log=log, extra_flags=VERILATOR_FLAGS)
    if log:
        built = f"built in {lib.build_seconds:.1f} s" if lib.build_seconds else "up to date"
        log(f"netlist check: harness {built}; {check.samples:,} random samples, latency "
            f"{latency} (about {duration(check.samples / GATE_LEVEL_RATE)} at "
            f"{GATE_LEVEL_RATE:,} samples/s)")
    res = check_stream(lib, check.golden, latency=latency, samples=check.samples,
                       kind="random", seed=check.seed, gaps=False, jobs=jobs, progress=log,
                       input_delay=input_delay)
    out = {"samples": res.samples, "mismatches": res.mismatches, "cycles": res.cycles,
           "first_mismatch": res.first[0].as_dict() if res.first else None,
           "seed": check.seed, "top": top, "latency": latency, "cells": cells,
           "models": [name for name, _ in cell_models(target)],
           "build_s": round(lib.build_seconds, 1), "sim_s": round(res.seconds, 1),
           "samples_per_s": round(res.samples_per_s, 1),
           "wall_s": round(time.monotonic() - t0, 1)}
    if log:
        log(f"netlist check: {res.samples:,} samples in {res.cycles:,} cycles, "
            f"{res.mismatches} mismatching cycles ({res.samples_per_s:,.0f} samples/s)")
        for m in res.first:
            log("  MISMATCH " + m.describe())
    return out
