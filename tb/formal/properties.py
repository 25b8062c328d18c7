"""The stream contract of a generated top as SystemVerilog assertions (a formal wrapper).

:func:`wrapper` writes a module ``formal_top`` with the ports of the top (whatever its inputs
``x0 .. x{k-1}`` and outputs, read from the meta data), which instantiates it and states, for every reachable state after a reset in the first cycle:

- ``latency``: ``out_valid`` equals ``in_valid`` delayed by exactly ``latency`` clock edges
  through a reference shift register that a reset clears (so a sample in flight at a reset is
  dropped, docs/numerics.md "Cycle-level behaviour");
- ``reset``: ``out_valid`` is 0 in the cycle after a reset cycle;
- ``zero_when_idle`` (TS-FIMM, any system): every output port (``vd``, or ``vd_<name>`` per
  output, docs/numerics.md §8) is 0 on every cycle where ``out_valid`` is 0;
- ``hold_when_idle`` (Fuzzy-PI, Fuzzy-PI3): ``r`` keeps its value on every cycle where
  ``out_valid`` is 0 (except right after a reset, which clears it);
- ``accumulator_bounds`` (Fuzzy-PI, Fuzzy-PI3): every ``r`` lies in ``[vmin_q, vmax_q]`` of its
  joint's plan, on every cycle.

None of them depends on what the multipliers compute, so k-induction closes them at a depth of
``latency + 2`` without constraining the datapath.
"""

from __future__ import annotations

__all__ = ["PROPERTIES", "wrapper"]

#: Property names per design kind.
PROPERTIES = {"tsfimm": ("latency", "reset", "zero_when_idle"),
              "fuzzypi": ("latency", "reset", "hold_when_idle", "accumulator_bounds"),
              "fuzzypi3": ("latency", "reset", "hold_when_idle", "accumulator_bounds")}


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
