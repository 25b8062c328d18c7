"""Differential fuzzing of the generator: random systems and options, generated Verilog against
the golden model (:mod:`tb.fuzz.campaign`; ``python -m tb.fuzz`` writes ``reports/fuzz.md``)."""

__all__ = []
