"""Timing wrapper: registers around a design so that every path is register to register.

A place-and-route tool's Fmax covers register-to-register paths only. In a one-shot design the
whole inference lies between the input ports and the output register, so without registers on the
inputs nextpnr would not time it at all. The wrapper adds one register stage on every input (all
but the clock) and, optionally, on every output; the design itself is unchanged. Its flip-flops
(``wrapper_ff``) are reported so they can be taken off the device counts.
"""

from .source import Source

__all__ = ["wrap", "wrapper_ff", "main", "WRAPPER_SUFFIX"]

WRAPPER_SUFFIX = "_timing"


def _decl(port):
    rng = f"[{port.width - 1}:0] " if port.width > 1 else ""
    return f"{'signed ' if port.signed else ''}{rng}"


def wrapper_ff(source, *, clock="clk", outputs=False):
    """Number of flip-flops the wrapper adds to ``source``."""
    return sum(p.width for p in source.ports
               if p.name != clock and (p.direction == "input" or outputs))


def wrap(source, *, clock="clk", outputs=False):
    """Return a new :class:`Source` whose top registers the inputs (and outputs) of ``source``.

    Parameters
    ----------
    source : Source
        Design to wrap; its top must have an input port named ``clock``.
    clock : str
        Clock port name.
    outputs : bool
        Also register the outputs (for designs whose outputs are combinational).
    """
    if not isinstance(outputs, bool):
        raise TypeError(f"outputs must be a bool, not {outputs!r}")
    ports = source.ports
    if not any(p.name == clock and p.direction == "input" for p in ports):
        raise ValueError(f"top module {source.top!r} has no input port {clock!r}")
    top = source.top + WRAPPER_SUFFIX
    lines = [f"// Timing wrapper around {source.top}: one register stage on every input"
             + (" and output" if outputs else "") + ".",
             f"module {top}({', '.join(p.name for p in ports)});"]
    body, conns = [], []
    for p in ports:
        lines.append(f"  {p.direction} {_decl(p)}{p.name};")
        if p.name == clock:
            conns.append(f".{p.name}({p.name})")
        elif p.direction == "input":
            body.append(f"  reg {_decl(p)}{p.name}_q;")
            body.append(f"  always @(posedge {clock}) {p.name}_q <= {p.name};")
            conns.append(f".{p.name}({p.name}_q)")
        elif outputs:
            lines[-1] = f"  output reg {_decl(p)}{p.name};"
            body.append(f"  wire {_decl(p)}{p.name}_d;")
            body.append(f"  always @(posedge {clock}) {p.name} <= {p.name}_d;")
            conns.append(f".{p.name}({p.name}_d)")
        else:
            conns.append(f".{p.name}({p.name})")
    lines += body
    lines.append(f"  {source.top} dut ({', '.join(conns)});")
    lines.append("endmodule")
    text = source.verilog.rstrip() + "\n\n" + "\n".join(lines) + "\n"
    meta = dict(source.meta, timing_wrapper={"inputs": True, "outputs": outputs,
                                             "ff": wrapper_ff(source, clock=clock,
                                                              outputs=outputs)})
    return Source(top=top, verilog=text, config=dict(source.config), meta=meta)


def main(argv=None):
    """``python -m synth.wrapper FILE TOP [--outputs]``: print the wrapped Verilog."""
    import argparse

    from .source import from_file

    p = argparse.ArgumentParser(prog="python -m synth.wrapper",
                                description="Print FILE plus a module TOP_timing that registers "
                                            "the inputs (and, with --outputs, the outputs) of TOP.")
    p.add_argument("file")
    p.add_argument("top")
    p.add_argument("--outputs", action="store_true")
    p.add_argument("--clock", default="clk")
    a = p.parse_args(argv)
    print(wrap(from_file(a.file, top=a.top), clock=a.clock, outputs=a.outputs).verilog, end="")
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
