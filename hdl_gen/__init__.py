"""Amaranth HDL generator of the Takagi-Sugeno fuzzy inference machine and the Fuzzy-PI controller.

Components (all :class:`amaranth.lib.wiring.Component`, each with a ``latency`` property):

- :mod:`hdl_gen.general`: the one TS-FIM machine of every system (the paper's controller, a v1
  or v2 spec, an imported .fis/.fll), its structure in :mod:`hdl_gen.general_timing` and
  :mod:`hdl_gen.general_view`; :mod:`hdl_gen.general_active`: its active-rule variant;
  :mod:`hdl_gen.quotient`, :mod:`hdl_gen.float32`: the two dividers; :mod:`hdl_gen.table_mf`:
  smooth MFs by table;
- :mod:`hdl_gen.fuzzypi`, :mod:`hdl_gen.ipm`, :mod:`hdl_gen.im`: the Fuzzy-PI controllers;
- :mod:`hdl_gen.generate`: the design registry and Verilog generation; :mod:`hdl_gen.options`:
  the generator options, declared once; :mod:`hdl_gen.cli`: ``python -m hdl_gen``;
- :mod:`hdl_gen.registered`: the registered top of a binary32 unit;
- :mod:`hdl_gen.lint`: Verilator lint and its documented waivers;
- helpers: :mod:`hdl_gen.pipeline` (register cut points), :mod:`hdl_gen.constmul`
  (shift-add constant products, rounding).

Widths and constants come from the width plan :func:`golden.general.plan.make_general_plan`.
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
