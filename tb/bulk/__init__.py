"""Bulk checks of generated tops at simulator speed (``python -m tb.bulk``).

A Verilated top is built once per configuration as a small shared library
(:mod:`tb.bulk.verilated`) and driven from numpy arrays through ctypes, one sample per clock;
:mod:`tb.bulk.check` compares ``out_valid`` and every output on every cycle with the golden
model of the same generator options (:mod:`tb.bulk.golden_side`) over random, gapped or
exhaustive streams (:mod:`tb.bulk.stimulus`).
"""

__all__ = []
