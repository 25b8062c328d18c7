"""``python -m tb.feature_matrix``: every generator option on every kind of system, measured.

For each of four systems (:data:`SYSTEMS`: the paper's controller, a three-input ``prod``
system with two outputs, an imported ``.fis`` with smooth MFs, an imported two-input,
one-output ``.fis`` controller) and every combination of

- ``--arch``: oneshot, pipeline, pipeline placed for ``--fmax 100 --target ecp5``;
- ``--divider``: binary32, fixed;
- ``--rules``: all, active;
- ``--interface``: flat, axis;
- ``--design``: tsfimm, fuzzypi, fuzzypi3

(4 x 3 x 2 x 2 x 2 x 3 = 288 combinations), and the retunable cores of :data:`TUNABLE_GRID`
(``--tunable consequents`` and ``all`` on every system, interface and design, pipelined with
the fixed divider and all rules: 48 more; their AXI4-Lite slave idle, so each must equal the
golden model of its spec), the generator is asked for the design exactly as a
user of ``python -m hdl_gen generate`` would ask (the flags of :mod:`hdl_gen.options`, parsed
and converted by the same code), and the combination is classified:

``bit-exact``
    The Verilog was generated and every compared value equals the golden model's (the golden
    side of the same options, :func:`tb.bulk.golden_side.golden_config`). A flat top runs
    in the bulk harness (:mod:`tb.bulk`: Verilator through ctypes, a random stream with idle
    gaps, ``out_valid`` and every output compared on every cycle). An ``--interface axis`` top
    runs inside :func:`axis_adapter` (see :func:`check_axis`): half the samples at one per clock
    with ``m_axis_tready`` high (no stall allowed; each result exactly ``latency`` clocks after
    its sample), half with random ``tvalid`` gaps and random ``tready`` back-pressure (every
    accepted sample comes out once, in order, with its ``tlast``, equal to the golden model).
``refused``
    The generator (or the importer behind ``--fis``) raised a ``ValueError``/``TypeError``
    of one line from an explicit ``raise`` of the project's own code: an option refused for a
    stated reason.
``FAIL``
    Anything else: a traceback (another exception, or one raised inside a library), a
    refusal of more than one line, a generated design the golden model cannot check
    (:class:`tb.bulk.golden_side.UnknownOption`), a Verilator build that fails, or a mismatch.
    The command then exits with status 1.

The matrix reads the capabilities from the code under test: nothing here lists what is
expected to be refused, so a combination a new option makes possible turns from ``refused``
into ``bit-exact`` (or ``FAIL``) by itself. Each distinct generated design (SHA-256 of its
Verilog and meta data) is built and checked once; the Verilator libraries are cached by
:func:`tb.bulk.verilated.build_library`.

::

    python -m tb.feature_matrix --report reports/feature_matrix.md [--samples 2000] [--jobs 2]
    python -m tb.feature_matrix --systems paper --archs oneshot --designs tsfimm

Exit status: 0 when no combination failed, 1 otherwise, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures as cf
import dataclasses
import hashlib
import itertools
import linecache
import os
import platform
import subprocess
import sys
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

from tb.launch import REPO_ROOT

__all__ = ["System", "SYSTEMS", "ARCH_OPTIONS", "DIVIDERS", "RULES", "INTERFACES", "DESIGNS",
           "TUNABLE", "TUNABLE_GRID",
           "Combination", "Outcome", "combinations", "generate", "check_flat", "check_axis",
           "axis_adapter", "check_generated", "run_matrix", "measured_at", "render_report",
           "build_parser", "main", "DEFAULT_SAMPLES", "DEFAULT_SEED", "AXIS_ADAPTER_TOP",
           "AXIS_FAULTS"]


@dataclasses.dataclass(frozen=True)
class System:
    """One system of the matrix.

    Attributes
    ----------
    key : str
        Short name (the ``--systems`` value and the table's first column).
    label : str
        What it is, for the report.
    flags : tuple of str
        The generator flags that give it (file paths relative to the repository).
    """

    key: str
    label: str
    flags: tuple


#: The systems of the matrix, in report order.
SYSTEMS = (
    System("paper", "the paper's controller (no --spec), N = 8, T = 4", ("--n", "8", "--t", "4")),
    System("prod3x2", "specs/prod_3in_2out.toml: 3 inputs, prod, 2 outputs, 12 rules, N = 10, "
                      "T = 4", ("--spec", "specs/prod_3in_2out.toml")),
    System("smooth3", "tests/data/imp_smooth3.fis: 3 inputs, smooth MFs (gauss, gbell, sig, "
                      "z, s, pi, ...), prod, wtsum, N = 12, T = 8",
           ("--fis", "tests/data/imp_smooth3.fis")),
    System("ctl2", "tests/data/ctl_2in1out.fis: 2 inputs (e, de), 1 output, 3 x 3 rules, min, "
                   "wtaver, N = 12, T = 8", ("--fis", "tests/data/ctl_2in1out.fis")),
)
#: ``--arch`` variants: key -> flags.
ARCH_OPTIONS = {
    "oneshot": ("--arch", "oneshot"),
    "pipeline": ("--arch", "pipeline"),
    "pipeline --fmax 100 --target ecp5": ("--arch", "pipeline", "--fmax", "100",
                                          "--target", "ecp5"),
}
DIVIDERS = ("binary32", "fixed")
RULES = ("all", "active")
INTERFACES = ("flat", "axis")
DESIGNS = ("tsfimm", "fuzzypi", "fuzzypi3")
#: ``--tunable`` values; the main grid is ``none``.
TUNABLE = ("none", "consequents", "all")
#: The retunable cores' part of the matrix: these axes, every system, interface and design.
TUNABLE_GRID = {"arch": ("pipeline",), "divider": ("fixed",), "rules": ("all",),
                "tunable": ("consequents", "all")}
_AXES = ("system", "arch", "divider", "rules", "interface", "design", "tunable")

#: Default samples per checked design.
DEFAULT_SAMPLES = 2000
#: Stimulus seed.
DEFAULT_SEED = 7


@dataclasses.dataclass(frozen=True)
class Combination:
    """One cell of the matrix."""

    system: str
    arch: str
    divider: str
    rules: str
    interface: str
    design: str
    tunable: str = "none"

    def flags(self) -> list:
        """The generator flags of this combination (paths relative to the repository)."""
        system = next(s for s in SYSTEMS if s.key == self.system)
        return (["--design", self.design, *ARCH_OPTIONS[self.arch], *system.flags,
                 "--divider", self.divider, "--rules", self.rules,
                 "--interface", self.interface]
                + ([] if self.tunable == "none" else ["--tunable", self.tunable]))

    @property
    def command(self) -> str:
        """The ``python -m hdl_gen generate`` command line of this combination."""
        return "python -m hdl_gen generate " + " ".join(self.flags())

    def row(self) -> tuple:
        """The table's first cells: system, arch, divider, rules, interface, design,
        tunable."""
        return tuple(getattr(self, a) for a in _AXES)


@dataclasses.dataclass
class Outcome:
    """The classification of one combination.

    Attributes
    ----------
    status : {"bit-exact", "refused", "FAIL"}
    text : str
        The table cell: ``bit-exact (S samples, 0 mismatches, latency L)``, the refusal's one
        line, or what failed.
    samples, latency : int or None
        For a checked design.
    key : str or None
        SHA-256 prefix of the generated Verilog and meta data (designs with the same key are
        checked once).
    stalls : int or None
        An axis top: clocks on which the input waited for ``s_axis_tready``
        (:func:`check_axis`).
    """

    status: str
    text: str
    samples: int | None = None
    latency: int | None = None
    key: str | None = None
    stalls: int | None = None

    @property
    def cell(self) -> str:
        if self.status == "refused":
            return f"refused: {self.text}"
        if self.status == "FAIL":
            return f"FAIL: {self.text}"
        return self.text


def combinations(*, retunable: bool = False, **only) -> list:
    """Every combination, in report order; ``only`` restricts axes (``system=("paper",)``,
    ``arch=...``, ``divider``, ``rules``, ``interface``, ``design``, ``tunable``: sequences of
    values). ``retunable``: the part of :data:`TUNABLE_GRID` instead of the main grid."""
    full = {"system": [s.key for s in SYSTEMS], "arch": list(ARCH_OPTIONS),
            "divider": list(DIVIDERS), "rules": list(RULES), "interface": list(INTERFACES),
            "design": list(DESIGNS), "tunable": list(TUNABLE)}
    axes = dict(full, tunable=["none"])
    if retunable:
        axes.update({k: list(v) for k, v in TUNABLE_GRID.items()})
    for axis, values in only.items():
        if axis not in axes:
            raise ValueError(f"axis must be one of {', '.join(_AXES)}, not {axis!r}")
        if values is None:
            continue
        bad = [v for v in values if v not in full[axis]]
        if bad:
            raise ValueError(f"{axis} must be among {', '.join(full[axis])}, not {bad[0]!r}")
        axes[axis] = [v for v in axes[axis] if v in values]
    return [Combination(*cell) for cell in itertools.product(*(axes[a] for a in _AXES))]


# -- generation and its classification ------------------------------------------------------

_PROJECT = tuple(str(REPO_ROOT / p) + os.sep for p in ("golden", "hdl_gen", "tb", "synth"))


def _refusal(exc) -> str | None:
    """The one-line reason of ``exc`` when it is a refusal (module docstring), else None."""
    if not isinstance(exc, (ValueError, TypeError)):
        return None
    text = str(exc).strip()
    if not text or "\n" in text:
        return None
    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return None
    last = frames[-1]
    line = (linecache.getline(last.filename, last.lineno) or last.line or "").strip()
    if not str(Path(last.filename).resolve()).startswith(_PROJECT) or \
            not line.startswith("raise"):
        return None
    return text


def _failure(exc) -> str:
    """One line for an exception that is not a refusal: its type, message and origin."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    if frames:
        f = frames[-1]
        try:
            name = str(Path(f.filename).resolve().relative_to(REPO_ROOT))
        except ValueError:
            name = Path(f.filename).name
        where = f" at {name}:{f.lineno} ({f.name})"
    message = " ".join(str(exc).split())
    if len(message) > 300:
        message = message[:297] + "..."
    return f"{type(exc).__name__}: {message}{where}"


def _generator_kwargs(combo: Combination) -> dict:
    """Parse the combination's flags as the command lines do and return build's keywords."""
    from hdl_gen.options import add_generator_args, generator_kwargs

    flags = combo.flags()
    for i, flag in enumerate(flags):
        if flag in ("--spec", "--fis", "--fll"):
            flags[i + 1] = str(REPO_ROOT / flags[i + 1])
    parser = argparse.ArgumentParser(prog="python -m hdl_gen generate", exit_on_error=False)
    add_generator_args(parser)
    try:
        args = parser.parse_args(flags)
    except (argparse.ArgumentError, SystemExit) as exc:
        raise RuntimeError(f"the generator options reject the flags {flags}: {exc}") from None
    return generator_kwargs(args)


def generate(combo: Combination):
    """Ask the generator for one combination, as ``python -m hdl_gen generate`` would.

    Parameters
    ----------
    combo : Combination

    Returns
    -------
    tuple
        ``(Generated, kwargs, None)`` when it generated (``kwargs``: the keywords of
        :func:`hdl_gen.generate.build`), else ``(None, None, Outcome)``: refused or FAIL.
    """
    from golden.spec import SpecWarning
    from hdl_gen.generate import build

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpecWarning)
            kwargs = _generator_kwargs(combo)
            gen = build(**kwargs)
    except Exception as exc:                # classified, never raised: this is the measurement
        reason = _refusal(exc)
        if reason is not None:
            return None, None, Outcome("refused", reason)
        return None, None, Outcome("FAIL", _failure(exc))
    return gen, kwargs, None


def _design_key(gen) -> str:
    return hashlib.sha256((gen.verilog + gen.meta_json).encode()).hexdigest()[:16]


# -- the checks -------------------------------------------------------------------------------

def _golden(kwargs, meta):
    from tb.bulk.golden_side import golden_config

    flat = {k: v for k, v in kwargs.items() if k != "interface"}
    return golden_config(flat, meta)


def check_flat(gen, kwargs, *, samples: int, seed: int, verilog: str | None = None,
               top: str | None = None) -> Outcome:
    """The bulk harness on a flat top: a random stream with gaps, every cycle compared.

    Parameters
    ----------
    gen : hdl_gen.generate.Generated
        The generated design (its meta data gives the ports and the latency).
    kwargs : dict
        Its :func:`hdl_gen.generate.build` keywords (the golden side's options).
    samples, seed : int
        Valid samples of the stream and its seed.
    verilog, top : str, optional
        Simulate this netlist (top module ``top``) instead of ``gen.verilog``.
    """
    from tb.bulk.check import check_stream
    from tb.bulk.verilated import build_library, ports_of

    cfg = _golden(kwargs, gen.meta)
    latency = int(gen.meta["latency"])
    inputs, outputs = ports_of(gen.meta)
    lib = build_library(verilog or gen.verilog, top=top or gen.name, inputs=inputs,
                        outputs=outputs)
    res = check_stream(lib, cfg, latency=latency, samples=samples, kind="random", seed=seed,
                       gaps=True, jobs=0)
    # a channel core's stream also has samples it does not take (while it clears its
    # memories after the resets in mid-stream, or of a channel tag >= C): most are taken
    taken = res.samples == samples if cfg.channels == 1 else res.samples >= 0.9 * samples
    if res.mismatches or not taken:
        first = res.first[0].describe() if res.first else "no valid output compared"
        return Outcome("FAIL", f"{res.mismatches} mismatching cycles of {res.cycles} "
                               f"({res.samples} samples); first: {first}",
                       samples=res.samples, latency=latency)
    return Outcome("bit-exact", f"bit-exact ({res.samples:,} samples, 0 mismatches, latency "
                                f"{latency})", samples=res.samples, latency=latency)


#: Top module of :func:`axis_adapter`.
AXIS_ADAPTER_TOP = "feature_matrix_axis"
#: Faults :func:`axis_adapter` can insert (for the test that the check can fail).
AXIS_FAULTS = ("flip_lsb",)


def _decl(kind, name, width, signed=False, reg=False):
    rng = f"[{width - 1}:0] " if width > 1 else ""
    init = f" = {width}'d0" if reg else ""
    return (f"  {kind} {'reg ' if reg else ''}{'signed ' if signed else ''}{rng}{name}{init};")


def axis_adapter(gen) -> tuple:
    """Verilog of a flat-port shell around an ``--interface axis`` top, for the bulk library.

    The shell (module :data:`AXIS_ADAPTER_TOP`) drives the AXI4-Stream top from ports the bulk
    harness can drive, using only the ``tdata`` layout of ``meta["axis"]``:

    - inputs ``clk``, ``rst`` (``aresetn = ~rst``), ``in_valid`` (``s_axis_tvalid``), one
      port per ``s_axis_tdata`` field (sign-extended into its bytes), ``m_ready``
      (``m_axis_tready``), ``last_in`` (``s_axis_tlast``), ``inject`` (while 1, the shell
      flips the LSB of the first output field: a wrong netlist from the same build, which
      :func:`check_axis` must report; 0 in a real check);
    - outputs, registered at the rising edge from the values before it: ``accepted``
      (``s_axis_tvalid & s_axis_tready``: the edge took a sample), ``out_valid``
      (``m_axis_tvalid & m_axis_tready``: the edge popped a result), ``last_out``
      (``m_axis_tlast``) and one port per ``m_axis_tdata`` field, the whole byte field (so
      its sign extension is checked too).

    Parameters
    ----------
    gen : hdl_gen.generate.Generated
        An ``interface="axis"`` design.
    Returns
    -------
    (verilog, inputs, outputs)
        The Verilog (the design's, then the shell) and the data ports of the shell
        (:class:`tb.bulk.verilated.Port` tuples).
    """
    from tb.bulk.verilated import Port

    ax = gen.meta["axis"]
    s_fields, m_fields = ax["s_axis_tdata"], ax["m_axis_tdata"]
    s_bits = sum(f["bits"] for f in s_fields)
    m_bits = sum(f["bits"] for f in m_fields)
    # a channel core: the channel on TID, in as in_ch, out (registered) as out_ch
    tid = next((p["width"] for p in gen.meta["ports"] if p["name"] == "s_axis_tid"), 0)
    # a retunable core's AXI4-Lite slave, idle: its inputs 0 (the power-up parameters)
    tied = "".join(f", .{p['name']}({p['width']}'d0)" for p in gen.meta["ports"]
                   if p.get("format") == "axi4-lite" and p["direction"] == "in")
    ins = ([Port("in_ch", tid, False)] if tid else []) + \
        [Port(f["name"], f["width"], True) for f in s_fields] + \
        [Port("m_ready", 1, False), Port("last_in", 1, False), Port("inject", 1, False)]
    outs = [Port("accepted", 1, False), Port("last_out", 1, False)] + \
        ([Port("out_ch", tid, False)] if tid else []) + \
        [Port(f["name"], f["bits"], True) for f in m_fields]
    if tid:
        tied += ", .s_axis_tid(in_ch), .m_axis_tid(m_tid)"
    names = ["clk", "rst", "in_valid"] + [p.name for p in ins] + ["out_valid"] + \
        [p.name for p in outs]
    lines = [f"module {AXIS_ADAPTER_TOP}({', '.join(names)});",
             _decl("input", "clk", 1), _decl("input", "rst", 1), _decl("input", "in_valid", 1)]
    lines += [_decl("input", p.name, p.width, p.signed) for p in ins]
    lines += [_decl("output", "out_valid", 1, reg=True)]
    lines += [_decl("output", p.name, p.width, p.signed, reg=True) for p in outs]
    parts = []
    for f in reversed(s_fields):
        pad = f["bits"] - f["width"]
        sign = f"{f['name']}[{f['width'] - 1}]"
        parts.append(f"{{{pad}{{{sign}}}}}, {f['name']}" if pad else f["name"])
    lines += [f"  wire [{s_bits - 1}:0] s_tdata = {{{', '.join(parts)}}};",
              f"  wire [{m_bits - 1}:0] m_tdata;", "  wire s_ready, m_valid, m_last;"]
    if tid:
        lines.append(f"  wire [{tid - 1}:0] m_tid;")
    lines += [
              f"  {gen.name} u_axis(.aclk(clk), .aresetn(~rst), .s_axis_tdata(s_tdata), "
              ".s_axis_tvalid(in_valid), .s_axis_tready(s_ready), .s_axis_tlast(last_in), "
              ".m_axis_tdata(m_tdata), .m_axis_tvalid(m_valid), .m_axis_tready(m_ready), "
              f".m_axis_tlast(m_last){tied});",
              "  always @(posedge clk) begin",
              "    accepted <= in_valid & s_ready;",
              "    out_valid <= m_valid & m_ready;",
              "    last_out <= m_last;"] + (["    out_ch <= m_tid;"] if tid else [])
    for i, f in enumerate(m_fields):
        field = f"m_tdata[{f['lsb'] + f['bits'] - 1}:{f['lsb']}]"
        if i == 0:
            field += f" ^ {{{f['bits'] - 1}'d0, inject}}"
        lines.append(f"    {f['name']} <= {field};")
    lines += ["  end", "endmodule"]
    return gen.verilog + "\n" + "\n".join(lines) + "\n", tuple(ins), tuple(outs)


def _axis_stimulus(cfg, ports, samples, seed):
    """``samples`` input samples of the golden side's kind (corners, then random; a channel
    core's with their channel tags, only tags below C: a sample of another tag is accepted and
    gives no result, docs/axis.md)."""
    from tb.bulk.stimulus import chunks

    data = {p.name: [] for p in ports}
    count = 0
    for chunk in chunks(inputs=ports, samples=2 * samples, latency=1, kind="random",
                        design=cfg.design, seed=seed, gaps=False, channels=cfg.channels):
        keep = (chunk.valid == 1) & (chunk.rst == 0)
        if cfg.channels > 1:
            keep &= chunk.inputs["in_ch"] < cfg.channels
        for p in ports:
            data[p.name].append(chunk.inputs[p.name][keep])
        count += int(keep.sum())
        if count >= samples:
            break
    return {k: np.concatenate(v)[:samples] for k, v in data.items()}


def _run_cycles(lib, rst, valid, inputs, record):
    got = lib.run(np.asarray(rst, np.uint8), np.asarray(valid, np.uint8), inputs)
    record["valid"].append(np.asarray(valid, bool))
    for name, col in inputs.items():
        record["in"].setdefault(name, []).append(np.asarray(col, np.int64))
    for name, col in got.items():
        record["out"].setdefault(name, []).append(col)
    return got


def check_axis(gen, kwargs, *, samples: int, seed: int, fault: str | None = None) -> Outcome:
    """An ``--interface axis`` top in :func:`axis_adapter`, against the golden model.

    The stream: 2 reset cycles, 1 idle cycle (``s_axis_tready`` rises one clock after reset);
    part A, ``samples // 2`` samples on consecutive clocks with ``m_axis_tready`` high, then
    ``latency + 2`` idle clocks; part B, the other samples, clock by clock as an AXI4-Stream
    master sends them (``tvalid`` raised on 70 % of the clocks and then held, with its data and
    ``tlast``, until the edge accepts the sample) while ``m_axis_tready`` is high on 60 % of
    the clocks (the FIFO fills, the credits stop the input); then idle clocks with ``tready``
    high until everything is out. Checked: in part A every sample is accepted on its clock and
    its result pops exactly ``latency`` (meta data) clocks later; over the whole stream every
    sample is accepted once and its result pops once, in order, equal to the golden model's
    (a controller's state carried from sample to sample), with the sample's ``tlast``.

    Parameters
    ----------
    gen : hdl_gen.generate.Generated
        An ``interface="axis"`` design.
    kwargs : dict
        Its :func:`hdl_gen.generate.build` keywords (the golden side's options).
    samples, seed : int
        Samples sent and the seed of the stream.
    fault : str, optional
        ``"flip_lsb"``: drive the shell's ``inject`` (a wrong netlist, to show the check fails).

    Returns
    -------
    Outcome
        ``stalls`` counts the clocks of part B on which ``tvalid`` was high and the slave not
        ready.
    """
    from tb.bulk.golden_side import respond
    from tb.bulk.verilated import build_library

    cfg = _golden(kwargs, gen.meta)
    latency = int(gen.meta["latency"])
    depth = int(gen.meta["axis"]["fifo_depth"])
    if fault is not None and fault not in AXIS_FAULTS:
        raise ValueError(f"fault must be one of {', '.join(AXIS_FAULTS)} or None, not {fault!r}")
    inject = int(fault == "flip_lsb")
    verilog, ins, outs = axis_adapter(gen)
    data_in = [p for p in ins if p.name not in ("m_ready", "last_in", "inject")]
    data_out = [p for p in outs if p.name not in ("accepted", "last_out")]
    lib = build_library(verilog, top=AXIS_ADAPTER_TOP, inputs=ins, outputs=outs)
    rng = np.random.default_rng([seed, 17])
    stim = _axis_stimulus(cfg, data_in, samples, seed)
    last = rng.integers(0, 2, samples, dtype=np.int64)
    half = samples // 2
    gap = latency + 2

    def idle(count, ready=1):
        cols = {p.name: rng.integers(p.min_int, p.max_int + 1, count, dtype=np.int64)
                for p in data_in}
        cols["m_ready"] = np.full(count, ready, np.int64)
        cols["last_in"] = rng.integers(0, 2, count, dtype=np.int64)
        cols["inject"] = np.full(count, inject, np.int64)
        return cols

    record = {"valid": [], "in": {}, "out": {}}
    lib.reset()
    # reset, then one clock (and a channel core's clearing, s_axis_tready low meanwhile)
    start = 3 + int(gen.meta.get("clear_cycles", 0))
    _run_cycles(lib, [1, 1] + [0] * (start - 2), [0] * start, idle(start), record)
    part_a = {p.name: stim[p.name][:half] for p in data_in}
    part_a.update(m_ready=np.ones(half, np.int64), last_in=last[:half],
                  inject=np.full(half, inject, np.int64))
    _run_cycles(lib, np.zeros(half), np.ones(half), part_a, record)
    _run_cycles(lib, np.zeros(gap), np.zeros(gap), idle(gap), record)
    problems = []
    i, offering, budget, stalls = half, False, 50 * (samples - half) + 1000, 0
    while i < samples:
        budget -= 1
        if budget < 0:
            problems.append(f"sample {i} not accepted after {50 * (samples - half) + 1000} "
                            "clocks of part B")
            break
        offering = offering or bool(rng.random() < 0.7)
        cols = idle(1, ready=int(rng.random() < 0.6))
        if offering:
            for p in data_in:
                cols[p.name][0] = stim[p.name][i]
            cols["last_in"][0] = last[i]
        got = _run_cycles(lib, [0], [int(offering)], cols, record)
        if got["accepted"][0]:
            i, offering = i + 1, False
        elif offering:
            stalls += 1
    drain = 2 * (latency + depth) + 8
    _run_cycles(lib, np.zeros(drain), np.zeros(drain), idle(drain), record)
    valid = np.concatenate(record["valid"])
    inputs = {k: np.concatenate(v) for k, v in record["in"].items()}
    got = {k: np.concatenate(v) for k, v in record["out"].items()}
    acc = got["accepted"].astype(bool)
    pop = got["out_valid"].astype(bool)
    a_cycles = np.arange(start, start + half)
    if not acc[a_cycles].all():
        problems.append(f"s_axis_tready low at full throughput (cycle "
                        f"{int(a_cycles[~acc[a_cycles]][0])})")
    if (acc & ~valid).any():
        problems.append("a sample accepted without tvalid")
    acc_idx, pop_idx = np.flatnonzero(acc), np.flatnonzero(pop)
    if len(acc_idx) >= half and len(pop_idx) >= half and \
            not np.array_equal(pop_idx[:half], acc_idx[:half] + latency):
        k = int(np.flatnonzero(pop_idx[:half] != acc_idx[:half] + latency)[0])
        problems.append(f"result {k} popped {int(pop_idx[k] - acc_idx[k])} clocks after its "
                        f"sample, the meta data says latency {latency}")
    if len(pop_idx) != len(acc_idx) or (not problems and len(acc_idx) != samples):
        problems.append(f"{samples} samples sent, {len(acc_idx)} accepted, {len(pop_idx)} "
                        "results popped")
    accepted = {p.name: inputs[p.name][acc_idx] for p in data_in}
    expected, _ = respond(cfg, np.ones(len(acc_idx), bool), accepted)
    n = min(len(acc_idx), len(pop_idx))
    bad = np.zeros(n, bool)
    for p in data_out:
        bad |= got[p.name][pop_idx[:n]] != expected[p.name][:n]
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        ins_k = ", ".join(f"{name}={int(v[k])}" for name, v in accepted.items())
        exp_k = ", ".join(f"{p.name}={int(expected[p.name][k])}" for p in data_out)
        got_k = ", ".join(f"{p.name}={int(got[p.name][pop_idx[k]])}" for p in data_out)
        problems.append(f"{int(bad.sum())} of {n} results differ; first: sample {k} "
                        f"({ins_k}): expected {exp_k}, got {got_k}")
    bad_last = got["last_out"][pop_idx[:n]] != inputs["last_in"][acc_idx[:n]]
    if bad_last.any():
        problems.append(f"tlast of {int(bad_last.sum())} results differs from their samples'")
    if problems:
        return Outcome("FAIL", "; ".join(problems), samples=len(acc_idx), latency=latency,
                       stalls=stalls)
    return Outcome("bit-exact", f"bit-exact ({len(acc_idx):,} samples, 0 mismatches, latency "
                                f"{latency}, AXI4-Stream with back-pressure)",
                   samples=len(acc_idx), latency=latency, stalls=stalls)


def check_generated(gen, kwargs, *, samples: int, seed: int) -> Outcome:
    """Check a generated design (flat or axis); any exception is a FAIL, never raised.

    Parameters
    ----------
    gen : hdl_gen.generate.Generated
    kwargs : dict
        Its :func:`hdl_gen.generate.build` keywords.
    samples, seed : int
        Samples and seed of the stream (:func:`check_flat`, :func:`check_axis`).
    """
    try:
        if "axis" in gen.meta:
            out = check_axis(gen, kwargs, samples=samples, seed=seed)
        else:
            out = check_flat(gen, kwargs, samples=samples, seed=seed)
    except Exception as exc:                # classified, never raised: this is the measurement
        from tb.bulk.golden_side import UnknownOption

        prefix = "generated, but the golden model cannot check it: " \
            if isinstance(exc, UnknownOption) else ""
        return Outcome("FAIL", prefix + _failure(exc))
    return out


# -- the matrix -------------------------------------------------------------------------------

def _quiet():
    """Leave out amaranth's notes on the components a refused design left unused."""
    from amaranth.hdl import UnusedElaboratable

    warnings.filterwarnings("ignore", category=UnusedElaboratable)


def _generate_one(combo):
    _quiet()
    gen, kwargs, outcome = generate(combo)
    return combo, outcome, gen


def _check_one(combo, gen, samples, seed):
    from tb.launch import put_verilator_on_path

    put_verilator_on_path()
    t0 = time.perf_counter()
    try:
        kwargs = _generator_kwargs(combo)
    except Exception as exc:                # classified, never raised: this is the measurement
        return combo, Outcome("FAIL", _failure(exc)), time.perf_counter() - t0
    out = check_generated(gen, kwargs, samples=samples, seed=seed)
    return combo, out, time.perf_counter() - t0


def _pool(jobs):
    if jobs <= 1:
        return None
    import multiprocessing

    return cf.ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))


def _map(pool, func, items):
    if pool is None:
        for item in items:
            yield func(*item)
        return
    futures = [pool.submit(func, *item) for item in items]
    for fut in cf.as_completed(futures):
        yield fut.result()


def run_matrix(combos, *, samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
               jobs: int = 1, log=None) -> dict:
    """Classify every combination of ``combos``.

    Parameters
    ----------
    combos : sequence of Combination
    samples, seed : int
        Samples and seed of each check.
    jobs : int
        Worker processes (1: in this process).
    log : callable, optional
        Progress messages.

    Returns
    -------
    dict
        Combination -> :class:`Outcome`.
    """
    if samples < 2:
        raise ValueError(f"samples must be at least 2, not {samples}")
    log = log or (lambda msg: None)
    _quiet()
    outcomes = {}
    designs = collections.defaultdict(list)     # key -> [(combo, gen)]
    pool = _pool(jobs)
    try:
        for combo, outcome, gen in _map(pool, _generate_one, [(c,) for c in combos]):
            if outcome is not None:
                outcomes[combo] = outcome
                log(f"{outcome.status:9s} {combo.command}: {outcome.text}")
            else:
                designs[_design_key(gen)].append((combo, gen))
        log(f"{len(designs)} distinct designs to check ({sum(map(len, designs.values()))} "
            f"combinations)")
        items = [(group[0][0], group[0][1], samples, seed) for group in designs.values()]
        keys = {group[0][0]: key for key, group in designs.items()}
        for done, (combo, out, seconds) in enumerate(_map(pool, _check_one, items), 1):
            key = keys[combo]
            out.key = key
            for other, _ in designs[key]:
                outcomes[other] = dataclasses.replace(out)
            log(f"[{done}/{len(items)}] {out.status:9s} {combo.command}: {out.text} "
                f"({seconds:.0f} s)")
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return {c: outcomes[c] for c in combos}


# -- the report -------------------------------------------------------------------------------

def _git(*args) -> str:
    try:
        return subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    parts = [f"Python {platform.python_version()}"]
    for pkg in ("amaranth", "numpy", "verilator"):
        try:
            parts.append(f"{pkg} {version(pkg)}")
        except PackageNotFoundError:
            parts.append(f"{pkg} (not installed)")
    return ", ".join(parts)


def _machine() -> str:
    from golden.machine import cpu_model

    cpu = cpu_model()
    return f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPU(s) ({cpu})"


def measured_at() -> dict:
    """What the header states about the code and the machine, taken when the run starts:
    ``commit``, ``dirty`` (uncommitted changes in the measured directories), ``load`` (the
    1-minute load average)."""
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", "golden", "hdl_gen",
                 "tb", "specs", "tests/data")
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return {"commit": _git("rev-parse", "--short=12", "HEAD") or "unknown",
            "dirty": bool(dirty), "load": load}


def render_report(outcomes: dict, *, samples: int, seed: int, jobs: int,
                  wall_seconds: float | None = None, command: str | None = None,
                  at: dict | None = None) -> str:
    """The markdown report of :func:`run_matrix`'s outcomes.

    Parameters
    ----------
    outcomes : dict
        :func:`run_matrix`'s result.
    samples, seed, jobs : int
        The run's settings, for the header.
    wall_seconds : float, optional
        The run's wall time.
    command : str, optional
        The command line shown.
    at : dict, optional
        :func:`measured_at` of the start of the run (default: now).
    """
    at = measured_at() if at is None else at
    counts = collections.Counter(o.status for o in outcomes.values())
    commit, dirty = at["commit"], at["dirty"]
    load = "" if at.get("load") is None else f", load average {at['load']:.1f} at the start"
    lines = ["# Feature matrix: every option on every kind of system", "",
             "Generated by `" + (command or "python -m tb.feature_matrix") + "` "
             "(`make feature-matrix`; module `tb/feature_matrix.py`, which documents the "
             "classification).", "",
             f"- commit: `{commit}`" + (" with uncommitted changes (golden/, hdl_gen/, tb/, "
                                         "specs/, tests/data/)" if dirty else ""),
             f"- machine: {_machine()}{load}",
             f"- tools: {_versions()}",
             f"- samples per checked design: {samples:,} (seed {seed}); jobs: {jobs}"
             + (f"; wall time {wall_seconds / 60:.1f} min" if wall_seconds is not None else ""),
             "", "Systems:", ""]
    lines += [f"- `{s.key}`: {s.label}" for s in SYSTEMS]
    lines += ["", "A cell is `bit-exact` (generated; every value compared equals the golden "
              "model's: flat tops in the bulk harness, every cycle; axis tops through the "
              "AXI4-Stream check of `tb/feature_matrix.py`, with back-pressure), `refused` "
              "(the generator's one-line reason) or `FAIL` (a traceback, a mismatch, or a "
              "design the golden model cannot check).", "", "## Summary", "",
              f"{len(outcomes)} combinations: **{counts['bit-exact']} bit-exact, "
              f"{counts['refused']} refused, {counts['FAIL']} FAIL**.", "",
              "| system | bit-exact | refused | FAIL |", "|---|---|---|---|"]
    by_system = collections.defaultdict(collections.Counter)
    for combo, o in outcomes.items():
        by_system[combo.system][o.status] += 1
    for s in SYSTEMS:
        if s.key in by_system:
            c = by_system[s.key]
            lines.append(f"| {s.key} | {c['bit-exact']} | {c['refused']} | {c['FAIL']} |")
    reasons = collections.Counter(o.text for o in outcomes.values() if o.status == "refused")
    if reasons:
        lines += ["", "Refusals by reason:", "", "| combinations | reason |", "|---|---|"]
        lines += [f"| {n} | {_md(r)} |" for r, n in sorted(reasons.items(),
                                                            key=lambda kv: (-kv[1], kv[0]))]
    designs = {o.key for o in outcomes.values() if o.key}
    lines += ["", f"Distinct designs built and checked: {len(designs)}.", "",
              "## Every combination", "",
              "| system | arch | divider | rules | interface | design | tunable | result |",
              "|---|---|---|---|---|---|---|---|"]
    for combo, o in outcomes.items():
        lines.append("| " + " | ".join(combo.row()) + f" | {_md(o.cell)} |")
    return "\n".join(lines) + "\n"


def _md(text: str) -> str:
    return text.replace("|", "\\|")


def _csv(value: str | None):
    return None if value is None else tuple(v.strip() for v in value.split(",") if v.strip())


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m tb.feature_matrix",
                                 description="every generator option on four systems: "
                                             "bit-exact, refused in one line, or FAIL")
    ap.add_argument("--report", metavar="FILE", default=None,
                    help="write the markdown report here (default: stdout)")
    ap.add_argument("--samples", type=int, default=DEFAULT_SAMPLES,
                    help=f"samples per checked design (default {DEFAULT_SAMPLES})")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED,
                    help=f"stimulus seed (default {DEFAULT_SEED})")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    for axis, values in (("systems", [s.key for s in SYSTEMS]), ("archs", list(ARCH_OPTIONS)),
                         ("dividers", DIVIDERS), ("rules", RULES), ("interfaces", INTERFACES),
                         ("designs", DESIGNS)):
        ap.add_argument(f"--{axis}", default=None, metavar="A,B",
                        help="only these, comma-separated, of: " + ", ".join(values))
    ap.add_argument("--no-retunable", dest="retunable", action="store_false",
                    help="leave out the retunable cores (TUNABLE_GRID)")
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.samples < 2:
        print(f"{ap.prog}: error: --samples must be at least 2, not {args.samples}",
              file=sys.stderr)
        return 2
    if args.jobs < 1:
        print(f"{ap.prog}: error: --jobs must be at least 1, not {args.jobs}", file=sys.stderr)
        return 2
    try:
        only = dict(system=_csv(args.systems), arch=_csv(args.archs),
                    divider=_csv(args.dividers), rules=_csv(args.rules),
                    interface=_csv(args.interfaces), design=_csv(args.designs))
        combos = combinations(**only)
        if args.retunable:
            combos += combinations(retunable=True, **only)
    except ValueError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    at = measured_at()
    t0 = time.perf_counter()
    outcomes = run_matrix(combos, samples=args.samples, seed=args.seed, jobs=args.jobs, log=log)
    wall = time.perf_counter() - t0
    shown = " ".join(["python -m tb.feature_matrix"] + (argv if argv is not None
                                                       else sys.argv[1:]))
    text = render_report(outcomes, samples=args.samples, seed=args.seed, jobs=args.jobs,
                         wall_seconds=wall, command=shown, at=at)
    if args.report:
        Path(args.report).parent.mkdir(parents=True, exist_ok=True)
        Path(args.report).write_text(text)
    else:
        sys.stdout.write(text)
    counts = collections.Counter(o.status for o in outcomes.values())
    log(f"{len(outcomes)} combinations: {counts['bit-exact']} bit-exact, {counts['refused']} "
        f"refused, {counts['FAIL']} FAIL; {wall / 60:.1f} min")
    return 1 if counts["FAIL"] else 0


if __name__ == "__main__":
    sys.exit(main())
