"""Differential fuzzing of the generator: random specs, generated Verilog against the golden
model on Verilator (:mod:`tb.fuzz.campaign`; ``python -m tb.fuzz`` writes ``reports/fuzz.md``)."""
