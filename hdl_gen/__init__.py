"""Amaranth HDL generator of the Takagi-Sugeno fuzzy inference machine and the Fuzzy-PI controller.

Components (all :class:`amaranth.lib.wiring.Component`, each with a ``latency`` property):

- :mod:`hdl_gen.membership`: membership functions μRT, μLT, μT and the group of one input (MFG);
- :mod:`hdl_gen.rules`: the operation module (OM), F0·F1 ``min`` operators;
- :mod:`hdl_gen.ofm`: the output function module (consequents, WM-g, NM/DM adder trees, FP2F,
  binary32 division, F2FP);
- :mod:`hdl_gen.tsfimm`: the TS-FIM module in its one-shot and pipelined variants;
- :mod:`hdl_gen.generate`: the design registry and Verilog generation; :mod:`hdl_gen.options`:
  the generator options, declared once; :mod:`hdl_gen.cli`: ``python -m hdl_gen``;
- :mod:`hdl_gen.registered`: the registered top of a binary32 unit;
- :mod:`hdl_gen.lint`: Verilator lint and its documented waivers;
- helpers: :mod:`hdl_gen.pipeline` (register cut points), :mod:`hdl_gen.constmul`
  (shift-add constant products, rounding).

Widths and constants come from the width plan :func:`golden.plan.make_plan`.
"""

from importlib import metadata as _metadata
from pathlib import Path as _Path

__all__ = ["__version__"]


def _version() -> str:
    try:
        return _metadata.version("tsfuzzy-hdl")
    except _metadata.PackageNotFoundError:
        pass
    pyproject = _Path(__file__).resolve().parent.parent / "pyproject.toml"
    try:
        import tomllib
        return tomllib.loads(pyproject.read_text())["project"]["version"]
    except (OSError, KeyError, ValueError):
        return "0+unknown"


#: Version of the generator, written into every generated file.
__version__ = _version()
