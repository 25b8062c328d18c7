"""Benches of general Takagi-Sugeno systems (spec v2, ``golden.general``): the cocotb bench
(:mod:`tb.general.cocotb_general`), its configurations (:mod:`tb.general.matrix`), stimuli and
the accuracy report (:mod:`tb.general.report`). The fuzzing on random systems is
:mod:`tb.fuzz`, the mutants :mod:`tb.mutation_check`."""

__all__ = []
