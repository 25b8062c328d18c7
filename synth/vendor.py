"""Clock constraints for the vendor flows (ISE ``.ucf``, Vivado ``.xdc``), from a clock period.

``python -m synth.vendor ise|vivado --design ... [--fmax MHZ] -o DIR`` generates the design,
writes ``DIR/<name>.v`` and ``DIR/<name>.ucf`` (ISE) or ``DIR/<name>.xdc`` (Vivado) and prints the
command that runs the flow (``synth/ise/run_ise.sh``, ``synth/vivado/run_vivado.tcl``) with the
same period. The period is ``1000 / fmax`` ns when ``--fmax`` is given, else the flow's stated
default (:data:`DEFAULT_PERIOD_NS`, the same as the scripts'); with ``--target`` too, the
generator also places the pipeline cuts for that clock (``--arch pipeline``). The constraint names the top's
clock port: ``aclk`` for ``--interface axis``, else ``clk``. The templates are the scripts' own
(``synth/ise/timing.ucf``, ``synth/vivado/timing.xdc``).

Neither ISE nor Vivado is run by this project: the files are checked by the tests, not by the
vendor tools.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

__all__ = ["TOOLS", "DEFAULT_PERIOD_NS", "FMAX_RANGE_MHZ", "period_ns", "clock_port",
           "constraint", "write", "main"]

_HERE = Path(__file__).resolve().parent
#: Vendor flow -> (constraint template, file suffix).
TOOLS = {"ise": (_HERE / "ise" / "timing.ucf", ".ucf"),
         "vivado": (_HERE / "vivado" / "timing.xdc", ".xdc")}
#: Clock period when no Fmax is given (the scripts' defaults): ISE 80 ns (about the paper's
#: one-shot sample time), Vivado 20 ns.
DEFAULT_PERIOD_NS = {"ise": 80.0, "vivado": 20.0}
#: Accepted ``--fmax`` values.
FMAX_RANGE_MHZ = (1.0, 1000.0)


def period_ns(tool: str, fmax_mhz=None) -> float:
    """The clock period in ns: ``1000 / fmax_mhz``, or the tool's default."""
    if tool not in TOOLS:
        raise ValueError(f"tool must be one of {', '.join(TOOLS)}, not {tool!r}")
    if fmax_mhz is None:
        return DEFAULT_PERIOD_NS[tool]
    lo, hi = FMAX_RANGE_MHZ
    if isinstance(fmax_mhz, bool) or not isinstance(fmax_mhz, (int, float)) \
            or not lo <= fmax_mhz <= hi:
        raise ValueError(f"fmax must be a number of MHz in [{lo:g}, {hi:g}], not {fmax_mhz!r}")
    return 1000.0 / float(fmax_mhz)


def clock_port(verilog: str, top: str) -> str:
    """``aclk`` when the top module has that port, else ``clk`` (which it must then have)."""
    m = re.search(rf"^module {re.escape(top)}\(([^)]*)\);", verilog, re.M)
    if m is None:
        raise ValueError(f"the Verilog has no module {top!r}")
    ports = [p.strip() for p in m.group(1).split(",")]
    for clock in ("aclk", "clk"):
        if clock in ports:
            return clock
    raise ValueError(f"module {top!r} has no clock port (aclk or clk)")


def constraint(tool: str, period: float, clock: str) -> str:
    """The constraint file text of ``tool`` for ``clock`` at ``period`` ns."""
    if tool not in TOOLS:
        raise ValueError(f"tool must be one of {', '.join(TOOLS)}, not {tool!r}")
    text = TOOLS[tool][0].read_text()
    return text.replace("@PERIOD@", f"{period:.3f}").replace("@CLOCK@", clock)


def write(tool: str, gen, directory, *, fmax_mhz=None) -> dict:
    """Write ``<name>.v`` and the constraint of a :class:`hdl_gen.generate.Generated`."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    period = period_ns(tool, fmax_mhz)
    clock = clock_port(gen.verilog, gen.name)
    v = directory / f"{gen.name}.v"
    c = directory / f"{gen.name}{TOOLS[tool][1]}"
    v.write_text(gen.verilog)
    c.write_text(constraint(tool, period, clock))
    if tool == "ise":
        cmd = f"sh synth/ise/run_ise.sh {v} {gen.name} {period:.3f}"
    else:
        cmd = (f"vivado -mode batch -source synth/vivado/run_vivado.tcl -tclargs {v} "
               f"{gen.name} {period:.3f}")
    return {"verilog": v, "constraint": c, "period_ns": period, "clock": clock, "command": cmd}


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser():
    from hdl_gen.options import add_generator_args, option_names

    p = _Parser(prog="python -m synth.vendor",
                description="Write a generated design and its ISE (.ucf) or Vivado (.xdc) clock "
                            "constraint (not run here: the vendor tools are not installed).")
    p.add_argument("tool", choices=tuple(TOOLS))
    add_generator_args(p)
    if "fmax" not in option_names():
        p.add_argument("--fmax", type=float, default=None, metavar="MHZ",
                       help="target clock in MHz; default period: "
                            + ", ".join(f"{k} {v:g} ns" for k, v in DEFAULT_PERIOD_NS.items()))
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")
    return p


def main(argv=None) -> int:
    p = _parser()
    args = p.parse_args(argv)
    try:
        from hdl_gen.generate import build
        from hdl_gen.options import generator_kwargs

        kw = generator_kwargs(args)
        design = kw.pop("design")
        if "target" not in kw:
            # --fmax alone is the clock constraint; with --target the generator also places
            # the pipeline cuts for it (hdl_gen.timing)
            kw.pop("fmax", None)
        period_ns(args.tool, args.fmax)          # check before generating
        gen = build(design, kw.pop("arch", None), **kw)
        out = write(args.tool, gen, args.out, fmax_mhz=args.fmax)
    except (ValueError, TypeError) as exc:
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        return 2
    print(out["verilog"])
    print(out["constraint"])
    print(f"# {out['clock']} period {out['period_ns']:.3f} ns; run: {out['command']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
