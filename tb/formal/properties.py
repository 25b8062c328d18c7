"""The stream contract of a generated top as SystemVerilog assertions (a formal wrapper).

:func:`wrapper` writes a module ``formal_top`` with the ports of the top (whatever its inputs
``x0 .. x{k-1}`` and outputs, read from the meta data), which instantiates it and states, for every reachable state after a reset in the first cycle:

- ``latency``: ``out_valid`` equals ``in_valid`` delayed by exactly ``latency`` clock edges
  through a reference shift register that a reset clears (so a sample in flight at a reset is
  dropped, docs/numerics.md "Cycle-level behaviour");
- ``reset``: ``out_valid`` is 0 in the cycle after a reset cycle;
- ``zero_when_idle`` (TS-FIMM, any system): every output port (``vd``, or ``vd_<name>`` per
  output, docs/numerics.md §8) is 0 on every cycle where ``out_valid`` is 0;
- ``hold_when_idle`` (Fuzzy-PI): ``r`` keeps its value on every cycle where
  ``out_valid`` is 0 (except right after a reset, which clears it);
- ``accumulator_bounds`` (Fuzzy-PI): ``r`` lies in ``[vmin_q, vmax_q]`` of the plan, on
  every cycle.

None of them depends on what the multipliers compute, so k-induction closes them at a depth of
``latency + 2`` without constraining the datapath.

A ``--channels C`` top (``fuzzypi --channels C``, ``fuzzypi3``, docs/channels.md)
has its own set (:func:`channel_wrapper`), the sample taken being ``in_valid & in_ready &
in_ch < C``:

- ``latency``: ``out_valid`` is the taken strobe delayed by exactly ``latency`` edges;
- ``reset``: as above;
- ``channel_order``: with ``out_valid``, ``out_ch`` is the ``in_ch`` of the sample taken
  ``latency`` edges before (the results come in the order of their samples, each with its
  channel);
- ``hold_when_idle``: ``r`` and ``out_ch`` keep their values whenever ``out_valid`` is 0
  (except right after a reset);
- ``channel_bounds``: ``r`` lies in ``[vmin_q[c], vmax_q[c]]`` of channel ``c = out_ch``, on
  every cycle (each channel's own limits, the table read by the right tag);
- ``ready_after_clearing``: outside reset cycles ``in_ready`` is 0 for exactly the C cycles
  after a reset, then 1.

k-induction closes these at a depth of ``latency + 2 + 2^ceil(log2 C) + C`` (the clearing
counter of the top and the wrapper's must have met within one run of the clearing).
"""

from __future__ import annotations

__all__ = ["PROPERTIES", "CHANNEL_PROPERTIES", "properties_of", "proof_depth", "wrapper",
           "channel_wrapper"]

#: Property names per design kind.
PROPERTIES = {"tsfimm": ("latency", "reset", "zero_when_idle"),
              "fuzzypi": ("latency", "reset", "hold_when_idle", "accumulator_bounds")}

#: Property names of a ``--channels C`` top.
CHANNEL_PROPERTIES = ("latency", "reset", "channel_order", "hold_when_idle", "channel_bounds",
                      "ready_after_clearing")


def properties_of(meta: dict) -> tuple:
    """The property names proved for the top of ``meta``."""
    if int(meta.get("channels", 1)) > 1:
        return CHANNEL_PROPERTIES
    return PROPERTIES[meta["design"]]


def proof_depth(meta: dict, latency: int) -> int:
    """The k-induction depth of the top of ``meta`` asserting ``latency``."""
    depth = max(int(meta["latency"]), int(latency)) + 2
    channels = int(meta.get("channels", 1))
    if channels > 1:
        depth += (1 << max(1, (channels - 1).bit_length())) + channels
    return depth


def _decl(p):
    width = f"[{p['width'] - 1}:0] " if p["width"] > 1 else ""
    signed = "signed " if p.get("signed") else ""
    kind = "input" if p["direction"] == "in" else "output"
    return f"  {kind} wire {signed}{width}{p['name']}"


def _lit(value: int, width: int) -> str:
    if value < 0:
        return f"-{width}'sd{-value}"
    return f"{width}'sd{value}"


def wrapper(meta: dict, *, bounds=(), latency: int | None = None) -> str:
    """The SystemVerilog of ``formal_top`` around the top of ``meta``.

    Parameters
    ----------
    meta : dict
        The generator's meta data (name, design, latency, ports).
    bounds : sequence of (vmin_q, vmax_q)
        Per output ``r*`` (Fuzzy-PI tops), the accumulator's raw limits.
    latency : int, optional
        The latency to assert (default the meta's; another value must make the proof fail).
    """
    design = meta["design"]
    lat = int(meta["latency"] if latency is None else latency)
    if lat < 1:
        raise ValueError(f"latency must be at least 1, not {lat}")
    if int(meta.get("channels", 1)) > 1:
        return channel_wrapper(meta, bounds=bounds, latency=lat)
    ports = meta["ports"]
    outs = [p for p in ports if p["direction"] == "out" and p["name"] != "out_valid"]
    lines = ["// Stream-contract properties of " + meta["name"] + " (tb.formal.properties)",
             "module formal_top(", ",\n".join(_decl(p) for p in ports), ");",
             f"  {meta['name']} dut(" + ", ".join(f".{p['name']}({p['name']})" for p in ports)
             + ");",
             f"  reg [{lat - 1}:0] expect_valid = {lat}'d0;",
             "  reg started = 1'b0, started2 = 1'b0, past_rst = 1'b0;",
             "  always @(posedge clk) begin",
             "    started <= 1'b1;",
             "    started2 <= started;",
             "    past_rst <= rst;",
             (f"    expect_valid <= rst ? {lat}'d0 : {{expect_valid[{lat - 2}:0], in_valid}};"
              if lat > 1 else "    expect_valid <= rst ? 1'b0 : in_valid;"),
             "  end",
             "  always @(*) if (!started) assume(rst);",
             "  always @(*) if (started) begin",
             f"    latency: assert(out_valid == expect_valid[{lat - 1}]);",
             "    reset: assert(!past_rst || !out_valid);",
             "  end"]
    if design == "tsfimm":
        if not outs:
            raise ValueError(f"{meta['name']} has no output port besides out_valid")
        for p in outs:
            label = "zero_when_idle" if len(outs) == 1 else f"zero_when_idle_{p['name']}"
            lines += [f"  always @(*) if (started && !out_valid) {label}: "
                      f"assert({p['name']} == 0);"]
    else:
        if len(bounds) != len(outs):
            raise ValueError(f"give one (vmin_q, vmax_q) per output ({len(outs)}), "
                             f"not {len(bounds)}")
        for p, (lo, hi) in zip(outs, bounds):
            w = p["width"]
            name = p["name"]
            lines += [f"  reg signed [{w - 1}:0] past_{name} = {w}'sd0;",
                      f"  always @(posedge clk) past_{name} <= {name};",
                      f"  always @(*) if (started2 && !past_rst && !out_valid) "
                      f"hold_when_idle_{name}: assert({name} == past_{name});",
                      f"  always @(*) if (started) accumulator_bounds_{name}: "
                      f"assert({name} >= {_lit(lo, w)} && {name} <= {_lit(hi, w)});"]
    lines.append("endmodule")
    return "\n".join(lines) + "\n"


def channel_wrapper(meta: dict, *, bounds, latency: int | None = None) -> str:
    """The SystemVerilog of ``formal_top`` around a ``--channels C`` top (the properties of
    :data:`CHANNEL_PROPERTIES`).

    Parameters
    ----------
    meta : dict
        The generator's meta data (``channels`` = C > 1).
    bounds : sequence of C (vmin_q, vmax_q)
        Each channel's raw limits, channel 0 first.
    latency : int, optional
        The latency to assert (default the meta's; another value must make the proof fail).
    """
    C = int(meta["channels"])
    lat = int(meta["latency"] if latency is None else latency)
    if lat < 1:
        raise ValueError(f"latency must be at least 1, not {lat}")
    if len(bounds) != C:
        raise ValueError(f"give one (vmin_q, vmax_q) per channel ({C}), not {len(bounds)}")
    ports = meta["ports"]
    by_name = {p["name"]: p for p in ports}
    cw = by_name["in_ch"]["width"]
    w = by_name["r"]["width"]
    cnt_w = max(1, C.bit_length())
    take = "in_valid && in_ready" + (f" && in_ch < {cw}'d{C}" if C < (1 << cw) else "")
    lines = ["// Stream-contract properties of " + meta["name"] + " (tb.formal.properties, "
             f"{C} channels)",
             "module formal_top(", ",\n".join(_decl(p) for p in ports), ");",
             f"  {meta['name']} dut(" + ", ".join(f".{p['name']}({p['name']})" for p in ports)
             + ");",
             f"  wire taken = {take};",
             f"  reg [{lat - 1}:0] expect_valid = {lat}'d0;",
] + [f"  reg [{cw - 1}:0] expect_ch{k} = {cw}'d0;" for k in range(lat)] + [
             f"  reg [{cnt_w - 1}:0] cleared = {cnt_w}'d0;",
             "  reg started = 1'b0, started2 = 1'b0, past_rst = 1'b0;",
             f"  reg signed [{w - 1}:0] past_r = {w}'sd0;",
             f"  reg [{cw - 1}:0] past_out_ch = {cw}'d0;",
             "  always @(posedge clk) begin",
             "    started <= 1'b1;",
             "    started2 <= started;",
             "    past_rst <= rst;",
             "    past_r <= r;",
             "    past_out_ch <= out_ch;",
             (f"    expect_valid <= rst ? {lat}'d0 : {{expect_valid[{lat - 2}:0], taken}};"
              if lat > 1 else "    expect_valid <= rst ? 1'b0 : taken;"),
             "    expect_ch0 <= in_ch;",
] + [f"    expect_ch{k} <= expect_ch{k - 1};" for k in range(1, lat)] + [
             f"    if (rst) cleared <= {cnt_w}'d0;",
             f"    else if (cleared != {cnt_w}'d{C}) cleared <= cleared + {cnt_w}'d1;",
             "  end",
             "  always @(*) if (!started) assume(rst);",
             "  always @(*) if (started) begin",
             f"    latency: assert(out_valid == expect_valid[{lat - 1}]);",
             "    reset: assert(!past_rst || !out_valid);",
             f"    channel_order: assert(!out_valid || out_ch == expect_ch{lat - 1});",
             "  end",
             "  always @(*) if (started2 && !past_rst && !out_valid) begin",
             "    hold_when_idle_r: assert(r == past_r);",
             "    hold_when_idle_out_ch: assert(out_ch == past_out_ch);",
             "  end",
             f"  always @(*) if (started && !rst) ready_after_clearing: "
             f"assert(in_ready == (cleared == {cnt_w}'d{C}));"]
    for c, (lo, hi) in enumerate(bounds):
        lines.append(f"  always @(*) if (started) channel_bounds_{c}: assert(out_ch != "
                     f"{cw}'d{c} || (r >= {_lit(lo, w)} && r <= {_lit(hi, w)}));")
    lines.append("endmodule")
    return "\n".join(lines) + "\n"
