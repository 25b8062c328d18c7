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

None of them depends on what the multipliers compute (:func:`tb.formal.run.prove` makes every
multiplier a cut point), so k-induction closes them at a depth of ``latency + 2`` without
constraining the datapath.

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

A pipelined channel core keeps each result as a pair (P1, P2) = (V - vmax - 1, V - vmin) and
forwards the pairs of recent results to the next sample of their channel
(``hdl_gen.channels.ChannelFuzzyPI._deep_im``). That a pair's two words belong to one V and to
its own channel's limits is an invariant of every reachable state, but not of the arbitrary
states k-induction starts from: a sample stream that keeps one channel busy carries an
inconsistent pair round the loop forever, at any depth. :func:`channel_invariants` states it,
per pair register and per channel, as assertions inside the top (asserted, so proved with the
rest, never assumed), and two shadow registers of the wrapper track the channel of the pairs
that carry none.
"""

from __future__ import annotations

__all__ = ["PROPERTIES", "CHANNEL_PROPERTIES", "properties_of", "proof_depth", "wrapper",
           "channel_wrapper", "channel_invariants", "with_invariants"]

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


def _declared(verilog: str, module: str) -> dict:
    """``{name: (width, signed)}`` of the ``reg`` and ``wire`` declarations in the body of
    ``module`` (the generated top's own signals, Amaranth's Verilog)."""
    import re

    start = re.search(rf"^module {re.escape(module)}\(", verilog, re.M)
    if start is None:
        raise ValueError(f"no module {module} in the Verilog")
    end = verilog.index("\nendmodule", start.end())
    out = {}
    for m in re.finditer(r"^\s*(?:reg|wire)\s+(signed\s+)?(?:\[(\d+):0\]\s+)?(\w+)\b",
                         verilog[start.end():end], re.M):
        out[m.group(3)] = (int(m.group(2)) + 1 if m.group(2) else 1, bool(m.group(1)))
    return out


def channel_invariants(meta: dict, verilog: str, *, bounds) -> str:
    """Helper assertions for the pipelined IM of a ``--channels C`` top, to be placed inside
    its module (:func:`with_invariants`); empty for a core without one (a one-shot core reads
    R_prev in the cycle it adds U, so no pair is kept).

    ``bounds``: each channel's ``(vmin_q, vmax_q)``. With K(c) = vmax_q[c] + 1 - vmin_q[c]:

    - ``r_v`` (the last result, channel ``out_ch``): P2 - P1 = K of its limits ``im_last_*``,
      and those are channel ``out_ch``'s (one limits for all: constants);
    - ``r_p`` (the R_prev of the sample at the IM, channel ``ch_d<L>``): when that sample is
      valid and P within its limits, P2 - P1 = K of the IM's limits ``im_*``; ``r_p_over``
      is "P over vmax" (or all three 0, as a reset leaves them);
    - ``r_h2`` (channel ``r_h2_ch``, valid ``r_h2_valid``), ``r_h3`` and ``r_old``: when their
      result was valid, P2 - P1 = K of their channel; the channel and validity of ``r_h3`` and
      ``r_old`` (which the core does not keep) are shadow registers ``aux_*`` loaded as the core
      loads the pairs (``r_old`` by the hits ``r_hit3``, ``r_hit4``).
    """
    C = int(meta.get("channels", 1))
    names = _declared(verilog, meta["name"])
    if C < 2 or "r_v_p1" not in names:
        return ""
    need = ("r_v_p1", "r_v_p2", "r_p_p1", "r_p_p2", "r_h2_p1", "r_h2_p2", "r_h2_valid",
            "r_h2_ch", "r_h3_p1", "r_h3_p2", "r_old_p1", "r_old_p2", "r_hit3", "r_hit4",
            "out_ch")
    missing = [n for n in need if n not in names]
    if missing:
        raise ValueError(f"{meta['name']}: no {', '.join(missing)} in the pipelined IM")
    stage = max(int(n[len("valid_d"):]) for n in names if n.startswith("valid_d")
                and n[len("valid_d"):].isdigit())
    w = names["r_v_p1"][0]
    cw = names["out_ch"][0]
    if len(bounds) != C:
        raise ValueError(f"give one (vmin_q, vmax_q) per channel ({C}), not {len(bounds)}")

    def table(vals, ch):
        expr = _lit(vals[-1], w)
        for c in range(len(vals) - 2, -1, -1):
            expr = f"({ch} == {cw}'d{c} ? {_lit(vals[c], w)} : {expr})"
        return expr

    vmin = [lo for lo, _ in bounds]
    vmax = [hi for _, hi in bounds]
    k = [hi + 1 - lo for lo, hi in bounds]

    def pair(reg, kexpr):
        return f"$signed({reg}_p2 - {reg}_p1) == {kexpr}"

    last = ("(im_last_vmax1 - im_last_vmin)" if "im_last_vmax1" in names
            else table(k, "out_ch"))
    now = "(im_vmax1 - im_vmin)" if "im_vmax1" in names else table(k, f"ch_d{stage}")
    props = [("r_v", pair("r_v", last))]
    if "im_last_vmax1" in names:
        props.append(("last_limits", f"im_last_vmax == {table(vmax, 'out_ch')} && "
                                     f"im_last_vmin == {table(vmin, 'out_ch')} && "
                                     f"im_last_vmax1 == {table([v + 1 for v in vmax], 'out_ch')}"))
    props += [("r_p", f"!(valid_d{stage} && r_p_p1[{w - 1}] && !r_p_p2[{w - 1}]) || "
                      f"({pair('r_p', now)})"),
              ("r_h2", f"!r_h2_valid || ({pair('r_h2', table(k, 'r_h2_ch'))})"),
              ("r_h3", f"!aux_h3_valid || ({pair('r_h3', table(k, 'aux_h3_ch'))})"),
              ("r_old", f"!aux_old_ok || ({pair('r_old', table(k, 'aux_old_ch'))})")]
    if "r_p_over" in names:
        props.append(("r_p_over", f"r_p_over == !r_p_p1[{w - 1}] || (r_p_p1 == {w}'sd0 && "
                                  f"r_p_p2 == {w}'sd0 && !r_p_over)"))
    lines = ["  // helper invariants of the pipelined IM (tb.formal.properties.channel_invariants)",
             "  reg aux_h3_valid = 1'b0, aux_old_ok = 1'b0;",
             f"  reg [{cw - 1}:0] aux_h3_ch = {cw}'d0, aux_old_ch = {cw}'d0;",
             "  always @(posedge clk) begin",
             "    if (rst) begin",
             "      aux_h3_valid <= 1'b0;",
             "      aux_old_ok <= 1'b0;",
             "    end else begin",
             "      aux_h3_valid <= r_h2_valid;",
             "      aux_old_ok <= r_hit3 ? 1'b1 : r_hit4 ? r_h2_valid : aux_h3_valid;",
             "    end",
             "    aux_h3_ch <= r_h2_ch;",
             "    aux_old_ch <= r_hit3 ? out_ch : r_hit4 ? r_h2_ch : aux_h3_ch;",
             "  end"]
    lines += [f"  always @(*) invariant_{name}: assert({expr});" for name, expr in props]
    return "\n".join(lines) + "\n"


def with_invariants(meta: dict, verilog: str, invariants: str) -> str:
    """``verilog`` with ``invariants`` placed before the end of the top module ``meta["name"]``
    (unchanged when ``invariants`` is empty)."""
    import re

    if not invariants:
        return verilog
    start = re.search(rf"^module {re.escape(meta['name'])}\(", verilog, re.M)
    end = verilog.index("\nendmodule", start.end())
    return verilog[:end + 1] + invariants + verilog[end + 1:]
