"""Fuzzing on random general systems (:mod:`tb.general.fuzz`) and mutants of a general design
(:mod:`tb.general.mutation`), both through the one TS-FIM bench :mod:`tb.cocotb_tsfimm`.

The two modules still name the bench and its golden side by their former places; those names
stand for the modules now in ``tb/``, for these two modules only:
``tb.general.cocotb_general`` is :mod:`tb.cocotb_tsfimm`, ``tb.general.golden_side`` is
:mod:`tb.tsfim_golden`.
"""

import importlib
import sys

__all__ = []

for _old, _new in (("cocotb_general", "tb.cocotb_tsfimm"), ("golden_side", "tb.tsfim_golden")):
    if f"{__name__}.{_old}" not in sys.modules:
        # a dotted import (`from tb.general.golden_side import ...`, cocotb's
        # `import_module("tb.general.cocotb_general")`) finds the entry after this package
        sys.modules[f"{__name__}.{_old}"] = importlib.import_module(_new)
del _old, _new
