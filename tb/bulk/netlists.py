"""Netlists that are not the generator's, for checking ``python -m tb.bulk --verilog``.

:func:`wrapped` puts a generated top inside a new top module of another name, with the same
ports: unchanged (a correct netlist that must pass), or deliberately wrong in one way
(``fault``), which the bulk check must report:

- ``"flip_lsb_at"``: the LSB of the first data output flips whenever that output equals a
  given value (a wrong result on a few inputs only);
- ``"late_valid"``: ``out_valid`` one cycle late (a wrong latency);
- ``"drop_every"``: ``out_valid`` suppressed on every k-th valid output (lost samples).
"""

from __future__ import annotations

__all__ = ["FAULTS", "wrapped"]

#: The faults :func:`wrapped` can insert.
FAULTS = ("flip_lsb_at", "late_valid", "drop_every")


def _decl(p, name=None):
    width = f"[{p['width'] - 1}:0] " if p["width"] > 1 else ""
    signed = "signed " if p.get("signed") else ""
    kind = "input" if p["direction"] == "in" else "output"
    return f"  {kind} {signed}{width}{name or p['name']};"


def wrapped(verilog: str, meta: dict, *, top: str, fault: str | None = None,
            value: int = 5, every: int = 97) -> str:
    """The Verilog of ``verilog`` plus a module ``top`` around its top (see the docstring)."""
    if fault is not None and fault not in FAULTS:
        raise ValueError(f"fault must be one of {', '.join(FAULTS)} or None, not {fault!r}")
    ports = meta["ports"]
    names = [p["name"] for p in ports]
    outs = [p for p in ports if p["direction"] == "out" and p["name"] != "out_valid"]
    first = outs[0]
    w = first["width"]
    lines = [f"module {top}({', '.join(names)});"]
    lines += [_decl(p) for p in ports]
    lines += [f"  wire {'signed ' if p.get('signed') else ''}"
              f"{'[%d:0] ' % (p['width'] - 1) if p['width'] > 1 else ''}i_{p['name']};"
              for p in ports if p["direction"] == "out"]
    conns = ", ".join(f".{n}({'i_' + n if p['direction'] == 'out' else n})"
                      for n, p in zip(names, ports))
    lines.append(f"  {meta['name']} u_inner({conns});")
    for p in outs[1:]:
        lines.append(f"  assign {p['name']} = i_{p['name']};")
    f = first["name"]
    if fault == "flip_lsb_at":
        lit = value & ((1 << w) - 1)
        lines.append(f"  assign {f} = i_{f} ^ {{{w - 1}'b0, i_{f} == {w}'d{lit}}};")
    else:
        lines.append(f"  assign {f} = i_{f};")
    if fault == "late_valid":
        lines += ["  reg late;", "  always @(posedge clk) late <= rst ? 1'b0 : i_out_valid;",
                  "  assign out_valid = late;"]
    elif fault == "drop_every":
        lines += ["  reg [15:0] count;",
                  "  always @(posedge clk) if (rst) count <= 16'd0; "
                  f"else if (i_out_valid) count <= (count == 16'd{every - 1}) ? 16'd0 : "
                  "count + 16'd1;",
                  f"  assign out_valid = i_out_valid & (count != 16'd{every - 1});"]
    else:
        lines.append("  assign out_valid = i_out_valid;")
    lines.append("endmodule")
    return verilog + "\n" + "\n".join(lines) + "\n"
