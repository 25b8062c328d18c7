"""FuseSoC CAPI2 core and a self-checking Verilog testbench for a generated controller.

``python -m hdl_gen generate`` writes, beside ``<name>.v`` and ``<name>.json`` of a tsfimm,
fuzzypi or fuzzypi3 top:

- ``<name>.core``: VLNV ``tsfuzzy:ip:<name>:<version>``, fileset ``rtl`` (the Verilog),
  ``models`` (the simulation models written beside it, e.g. ``MULT18X18D.v`` of a design placed
  for ECP5, :mod:`hdl_gen.dsp`; only when it has some) and ``tb`` (the testbench), targets ``lint`` (Verilator ``--lint-only -Wall`` with the waivers of
  :data:`hdl_gen.lint.VERILATOR_WAIVERS`), ``sim`` (Icarus, the testbench) and ``synth``
  (Yosys ``synth_xilinx``);
- ``<name>_tb.v``: a testbench that drives :data:`VECTORS` samples with a pseudo-random valid
  pattern (and, for ``--interface axis``, pseudo-random ``m_axis_tready`` back-pressure and
  ``tlast`` every :data:`FRAME` samples), compares every result in order with golden vectors
  computed here by the bit-exact model (``golden.general.model.evaluate``, ``golden.fuzzypi.run``),
  prints ``PASS`` and calls ``$finish`` when all came out, and ends with ``$fatal`` (non-zero
  exit) on a mismatch, an extra result or a timeout.

Both files are deterministic (fixed seed) and hold no path.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

__all__ = ["VECTORS", "FRAME", "SEED", "CONTROLLERS", "vlnv", "golden_vectors", "testbench",
           "core_file", "write_core"]

#: Samples in the generated testbench.
VECTORS = 64
#: tlast on every FRAME-th sample (``--interface axis``).
FRAME = 7
#: Seed of the vectors and of the testbench's LFSR.
SEED = 20260515
#: Designs that get a core.
CONTROLLERS = ("tsfimm", "fuzzypi", "fuzzypi3")


def vlnv(meta) -> str:
    """``tsfuzzy:ip:<module>:<version>``."""
    return f"tsfuzzy:ip:{meta['name']}:{meta['version']}"


def _plans(meta):
    import warnings

    from golden.general.plan import make_general_plan
    from golden.general.spec_toml import load_system
    from golden.spec import SpecWarning

    if "general" not in meta and "system" not in meta:
        raise ValueError("meta must have a 'general' entry (a TS-FIMM) or a 'system' entry (a "
                         "Fuzzy-PI), as every generator sidecar has")
    from golden.general.plan import make_channel_plans

    channels = int(meta.get("channels", 1))
    if "general" in meta:
        make = make_general_plan
    elif channels > 1:
        # one plan per channel, with its own constants ([[fuzzypi.channels]])
        make = lambda system: make_channel_plans(system, channels)      # noqa: E731
    else:
        # a one-entry [[fuzzypi.channels]] is this controller's
        make = lambda system: make_channel_plans(system)[0]             # noqa: E731
    plans = []
    with tempfile.TemporaryDirectory() as tmp:
        for j, text in enumerate(meta["spec_toml"]):
            path = Path(tmp) / f"spec{j}.toml"
            path.write_text(text)
            with warnings.catch_warnings():     # the user saw them for the spec itself
                warnings.simplefilter("ignore", SpecWarning)
                plans.append(make(load_system(path)))
    return list(plans[0]) if channels > 1 else plans


def _data_ports(meta):
    """(inputs, outputs): the data-port meta in tdata order (from the flat or axis layout)."""
    if "axis" in meta:
        return meta["axis"]["s_axis_tdata"], meta["axis"]["m_axis_tdata"]
    skip = {"clk", "rst", "in_valid", "out_valid", "in_ready"}
    # a retunable core's AXI4-Lite slave is not a data port (the testbench ties it idle)
    ports = [p for p in meta["ports"] if p["name"] not in skip and p["format"] != "axi4-lite"]
    return ([p for p in ports if p["direction"] == "in"],
            [p for p in ports if p["direction"] == "out"])


def golden_vectors(meta, count: int = VECTORS, seed: int = SEED) -> tuple:
    """Inputs and golden results of ``count`` samples, from reset.

    Returns
    -------
    (dict, dict)
        Port name -> list of int (raw two's-complement values), inputs then outputs.
    """
    from golden import fuzzypi as golden_fuzzypi

    design = meta["design"]
    if design not in CONTROLLERS:
        raise ValueError(f"a testbench is written for {', '.join(CONTROLLERS)}, not {design}")
    plans = _plans(meta)
    divider = meta["parameters"].get("divider", "binary32")
    rng = np.random.default_rng(seed)
    inputs, _ = _data_ports(meta)
    cols = {}
    channels = int(meta.get("channels", 1))
    if channels > 1:
        # runs of one channel (a channel following itself) and random channels
        run = rng.integers(0, channels, size=count)
        same = rng.random(count) < 0.4
        cols["in_ch"] = np.where(same, np.repeat(run[::4], 4)[:count], run).astype(np.int64)
    for p in inputs:
        if p["name"] == "in_ch":
            continue
        w = p["width"]
        lo, hi = -(1 << (w - 1)), (1 << (w - 1)) - 1
        full = rng.integers(lo, hi + 1, size=count)
        span = max(1, (hi - lo) // 64)
        small = rng.integers(-span, span + 1, size=count)
        cols[p["name"]] = np.where(rng.random(count) < 0.5, full, small).astype(np.int64)
    if "general" in meta:
        from golden.general.model import evaluate as evaluate_general

        raw = np.stack([cols[p["name"]] for p in inputs], axis=1)
        vd = evaluate_general(plans[0], raw, divider=meta["general"]["divider"] or "fixed")["vd"]
        outs = {o["port"]: vd[:, j] for j, o in enumerate(meta["general"]["outputs"])}
    elif channels > 1:
        out = golden_fuzzypi.run_channels(plans, cols["in_ch"], cols["ysp"], cols["y"],
                                          channels=channels, divider=divider)
        outs = {"out_ch": out["ch"], "r": out["r"]}
    else:
        outs = {"r": golden_fuzzypi.run(plans[0], cols["ysp"], cols["y"],
                                        divider=divider)["r"]}
    return ({k: [int(v) for v in a] for k, a in cols.items()},
            {k: [int(v) for v in a] for k, a in outs.items()})


def _hex(value: int, bits: int) -> str:
    return f"{bits}'h{value & ((1 << bits) - 1):0{(bits + 3) // 4}x}"


def _pack(fields, cols, i) -> int:
    word = 0
    for f in fields:
        word |= (cols[f["name"]][i] & ((1 << f["bits"]) - 1)) << f["lsb"]
    return word


_LFSR = """\
  // 16-bit Fibonacci LFSR (x^16 + x^14 + x^13 + x^11 + 1): the valid and ready patterns
  reg [15:0] lfsr = 16'h{seed:04x};
  always @(posedge {clk}) lfsr <= {{lfsr[14:0], lfsr[15] ^ lfsr[13] ^ lfsr[12] ^ lfsr[10]}};
"""


def _axis_declarations(name, in_ports, out_ports, ins, outs, count, tid=0, tied=()) -> list:
    """The AXI4-Stream DUT, its packed vector memories and their contents (``tid``: the bits
    of a channel core's TID, packed above the data; ``tied``: a retunable core's AXI4-Lite
    inputs, held at 0)."""
    lines = []
    sw = sum(f["bits"] for f in in_ports)
    mw = sum(f["bits"] for f in out_ports)
    if tid:
        in_ports = list(in_ports) + [{"name": "in_ch", "lsb": sw, "bits": tid}]
        out_ports = list(out_ports) + [{"name": "out_ch", "lsb": mw, "bits": tid}]
    lines += [
        "  reg aclk = 1'b0, aresetn = 1'b0;",
        f"  reg [{sw - 1}:0] s_axis_tdata = {sw}'d0;",
        "  reg s_axis_tvalid = 1'b0, s_axis_tlast = 1'b0, m_axis_tready = 1'b0;",
        "  wire s_axis_tready, m_axis_tvalid, m_axis_tlast;",
        f"  wire [{mw - 1}:0] m_axis_tdata;"]
    tid_conns = ""
    if tid:
        lines += [f"  reg [{tid - 1}:0] s_axis_tid = {tid}'d0;", f"  wire [{tid - 1}:0] m_axis_tid;"]
        tid_conns = ", .s_axis_tid(s_axis_tid), .m_axis_tid(m_axis_tid)"
    # a retunable core's AXI4-Lite slave, idle: its inputs 0 (the power-up parameters)
    tid_conns += "".join(f", .{p['name']}({p['width']}'d0)" for p in tied)
    lines += [
        f"  {name} dut (.aclk(aclk), .aresetn(aresetn), .s_axis_tdata(s_axis_tdata), "
        ".s_axis_tvalid(s_axis_tvalid), .s_axis_tready(s_axis_tready), "
        ".s_axis_tlast(s_axis_tlast), .m_axis_tdata(m_axis_tdata), "
        ".m_axis_tvalid(m_axis_tvalid), .m_axis_tready(m_axis_tready), "
        f".m_axis_tlast(m_axis_tlast){tid_conns});",
        f"  reg [{sw + tid - 1}:0] vin [0:K-1];", f"  reg [{mw + tid - 1}:0] vout [0:K-1];",
        "  initial begin"]
    for i in range(count):
        lines.append(f"    vin[{i}] = {_hex(_pack(in_ports, ins, i), sw + tid)}; "
                     f"vout[{i}] = {_hex(_pack(out_ports, outs, i), mw + tid)};")
    lines.append("  end")
    return lines


def _flat_declarations(name, in_ports, out_ports, ins, outs, count, ready=False,
                       tied=()) -> list:
    """The flat-port DUT, one vector memory per port and their contents (``ready``: the DUT
    has ``in_ready``)."""
    lines = []
    lines += ["  reg clk = 1'b0, rst = 1'b1, in_valid = 1'b0;",
              "  wire out_valid" + (", in_ready;" if ready else ";")]
    conns = [".clk(clk)", ".rst(rst)", ".in_valid(in_valid)", ".out_valid(out_valid)"]
    if ready:
        conns.append(".in_ready(in_ready)")
    for p in in_ports:
        lines.append(f"  reg signed [{p['width'] - 1}:0] {p['name']} = {p['width']}'sd0;")
    for p in out_ports:
        lines.append(f"  wire signed [{p['width'] - 1}:0] {p['name']};")
    conns += [f".{p['name']}({p['name']})" for p in in_ports + out_ports]
    # a retunable core's AXI4-Lite slave, idle: its inputs 0 (the power-up parameters)
    conns += [f".{p['name']}({p['width']}'d0)" for p in tied]
    lines.append(f"  {name} dut ({', '.join(conns)});")
    for p in in_ports + out_ports:
        lines.append(f"  reg [{p['width'] - 1}:0] v_{p['name']} [0:K-1];")
    lines.append("  initial begin")
    for i in range(count):
        lines.append("    " + " ".join(
            f"v_{p['name']}[{i}] = {_hex((ins | outs)[p['name']][i], p['width'])};"
            for p in in_ports + out_ports))
    lines.append("  end")
    return lines


def _axis_process(lat, sw, tid=0) -> list:
    """Send the samples with random gaps and back-pressure; check every result in order
    (``sw``: bits of ``s_axis_tdata``; ``tid``: of a channel core's TID, checked with the
    data)."""
    got = "{m_axis_tid, m_axis_tdata}" if tid else "m_axis_tdata"
    send = f" s_axis_tdata <= vin[k][{sw - 1}:0];" + \
        (f" s_axis_tid <= vin[k][{sw + tid - 1}:{sw}];" if tid else "")
    lines = []
    lines += [
        "  always @(posedge aclk) if (aresetn) begin",
        "    // results, in order",
        "    if (m_axis_tvalid && m_axis_tready) begin",
        "      if (got >= K) $fatal(1, \"extra result after %0d\", K);",
        f"      if ({got} !== vout[got] || m_axis_tlast !== (got % "
        f"{FRAME} == {FRAME - 1}))",
        "        $fatal(1, \"result %0d: m_axis_tdata = %h tlast = %b, golden %h tlast = %b\","
        f" got, {got}, m_axis_tlast, vout[got], got % {FRAME} == {FRAME - 1});",
        "      got <= got + 1;",
        "    end",
        "    // samples: tvalid held until accepted, random gaps between them",
        "    k = sent + (s_axis_tvalid && s_axis_tready);",
        "    sent <= k;",
        "    if (!s_axis_tvalid || s_axis_tready) begin",
        "      if (k < K && lfsr[2]) begin",
        "        s_axis_tvalid <= 1'b1;" + send +
        f" s_axis_tlast <= (k % {FRAME} == {FRAME - 1});",
        "      end else s_axis_tvalid <= 1'b0;",
        "    end",
        "    m_axis_tready <= lfsr[5] | lfsr[9];   // ready 3 clocks in 4",
        "  end",
        "  initial begin",
        "    repeat (4) @(posedge aclk);",
        "    aresetn <= 1'b1;",
        "    wait (got == K);",
        f"    repeat ({lat + 8}) @(posedge aclk);",
    ]
    return lines


def _flat_process(in_ports, out_ports, lat, ready=False) -> list:
    """Send the samples with random gaps (``ready``: only while ``in_ready``); check every
    result in order."""
    lines = []
    outs_ok = " || ".join(f"{p['name']} !== v_{p['name']}[got]" for p in out_ports)
    shown = ", ".join(f"{p['name']}" for p in out_ports)
    fmt = " ".join(f"{p['name']}=%0d" for p in out_ports)
    golden = ", ".join(f"$signed(v_{p['name']}[got])" for p in out_ports)
    lines += [
        "  always @(posedge clk) if (!rst) begin",
        "    if (out_valid) begin",
        "      if (got >= K) $fatal(1, \"extra result after %0d\", K);",
        f"      if ({outs_ok})",
        f"        $fatal(1, \"result %0d: {fmt}, golden {fmt}\", got, {shown}, {golden});",
        "      got <= got + 1;",
        "    end",
        "    if (sent < K && lfsr[2]" + (" && in_ready" if ready else "") + ") begin",
        "      in_valid <= 1'b1;",
        *[f"      {p['name']} <= v_{p['name']}[sent];" for p in in_ports],
        "      sent <= sent + 1;",
        "    end else in_valid <= 1'b0;",
        "  end",
        "  initial begin",
        "    repeat (4) @(posedge clk);",
        "    rst <= 1'b0;",
        "    wait (got == K);",
        f"    repeat ({lat + 8}) @(posedge clk);",
    ]
    return lines


def testbench(meta, count: int = VECTORS, seed: int = SEED) -> str:
    """The Verilog text of ``<name>_tb`` (see the module docstring)."""
    ins, outs = golden_vectors(meta, count, seed)
    in_ports, out_ports = _data_ports(meta)
    name = meta["name"]
    lat = int(meta["latency"])
    timeout = 40 * count + 20 * lat + 200
    axis = "axis" in meta
    lines = [f"// {name}_tb: self-checking testbench of {name}, written by hdl_gen "
             f"{meta['version']} (hdl_gen.fusesoc)",
             f"// {count} samples with golden results from the bit-exact model (golden/); "
             "PASS and $finish when every result matched,",
             "// $fatal (non-zero exit) on a mismatch, an extra result or a timeout.",
             "`timescale 1ns/1ps", f"module {name}_tb;", f"  localparam K = {count};"]
    clk = "aclk" if axis else "clk"
    ready = any(p["name"] == "in_ready" for p in meta["ports"])
    tid = next((p["width"] for p in meta["ports"] if p["name"] == "s_axis_tid"), 0)
    tied = [p for p in meta["ports"] if p["format"] == "axi4-lite" and p["direction"] == "in"]
    if axis:
        lines += _axis_declarations(name, in_ports, out_ports, ins, outs, count, tid, tied)
    else:
        lines += _flat_declarations(name, in_ports, out_ports, ins, outs, count, ready, tied)
    lines.append("  integer sent = 0, got = 0, k;")
    lines.append(f"  always #5 {clk} = ~{clk};")
    lines.append(_LFSR.format(seed=(seed & 0xFFFF) or 1, clk=clk).rstrip("\n"))
    lines += _axis_process(lat, sum(f["bits"] for f in in_ports), tid) if axis else \
        _flat_process(in_ports, out_ports, lat, ready)
    lines += [
        f"    $display(\"PASS: {name}: %0d results match the golden model\", got);",
        "    $finish;",
        "  end",
        f"  initial begin #({timeout * 10}); $fatal(1, \"timeout: %0d of %0d results\", got, K); "
        "end",
        "endmodule"]
    return "\n".join(lines) + "\n"


def core_file(meta) -> str:
    """The CAPI2 ``.core`` text of a generated top (files beside it, by name)."""
    from .lint import VERILATOR_WAIVERS

    name = meta["name"]
    p = meta["parameters"]
    waivers = "".join(f"\n          - -Wno-{w}" for w in VERILATOR_WAIVERS)
    models = meta.get("sim_models", ())
    # the simulation models of the primitives it instantiates (hdl_gen.dsp): lint and sim
    # read them, synthesis never (its tool has the primitives)
    model_set = ("\n  models:\n    files:" + "".join(f"\n      - {f}" for f in models)
                 + "\n    file_type: verilogSource") if models else ""
    lint_sets = "\n    filesets: [rtl, models]" if models else ""
    sim_sets = "[rtl, models, tb]" if models else "[rtl, tb]"
    return f"""CAPI=2:
# Written by hdl_gen {meta['version']} (tsfuzzy-hdl) beside {name}.v; regenerate, do not edit.
name: {vlnv(meta)}
description: "{meta['design']} {p['arch']} N={p['n']} T={p['t']}, {p.get('interface', 'flat')} \
ports, latency {meta['latency']}"

filesets:
  rtl:
    files:
      - {name}.v
    file_type: verilogSource{model_set}
  tb:
    files:
      - {name}_tb.v
    file_type: verilogSource

targets:
  default: &default
    filesets: [rtl]
    toplevel: {name}
  lint:
    <<: *default{lint_sets}
    description: Verilator --lint-only -Wall with the waivers of docs/lint.md
    default_tool: verilator
    tools:
      verilator:
        mode: lint-only
        verilator_options:
          - -Wall{waivers}
  sim:
    description: Icarus, {name}_tb against golden vectors ($fatal on a mismatch)
    default_tool: icarus
    filesets: {sim_sets}
    toplevel: {name}_tb
    tools:
      icarus:
        iverilog_options: [-g2012]
  synth:
    <<: *default
    description: Yosys synth_xilinx (area; no place and route)
    default_tool: yosys
    tools:
      yosys:
        arch: xilinx
        output_format: json
"""


def write_core(gen, directory) -> tuple:
    """Write ``<name>.core`` and ``<name>_tb.v`` for a generated controller; return the paths.

    ``gen`` is a :class:`hdl_gen.generate.Generated` (its ``.v`` is written by
    ``Generated.write``). Returns ``()`` for a design other than :data:`CONTROLLERS`.
    """
    if gen.meta["design"] not in CONTROLLERS:
        return ()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    core = directory / f"{gen.name}.core"
    tb = directory / f"{gen.name}_tb.v"
    core.write_text(core_file(gen.meta))
    tb.write_text(testbench(gen.meta))
    return core, tb
