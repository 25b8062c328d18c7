"""RTL in the loop: the generated three-joint Fuzzy-PI Verilog steers the Python arm (docs/spec.md §6).

The simulated top (design ``fuzzypi3`` of :func:`hdl_gen.generate.build`, the per-joint torque
limits of docs/spec.md §6) takes one sample per plant step from :class:`golden.closed_loop.GoldenLoop`
and its torques drive that loop's arm; in lockstep the golden controllers compute their own
torques from the same sensor values, and an independent golden run
(:meth:`golden.closed_loop.ClosedLoop.run`) gives the trajectory the arm must follow. Every
torque and every angle must be equal, bit for bit.

- :mod:`tb.loop.settings`: what a run does, from the ``TB_LOOP_*`` variables;
- :mod:`tb.loop.rtl_controller`: the cocotb side of the top, one sample at a time;
- :mod:`tb.loop.cocotb_loop`: the cocotb test (lockstep comparison, counts, metrics);
- :mod:`tb.loop.runner`: generate, build and run one configuration (pytest and the CLI);
- :mod:`tb.loop.mutant`: a one-LSB mutant of the generated Verilog (the check must fail);
- :mod:`tb.loop.report`: ``reports/robot_rtl.md``;
- ``python -m tb.loop`` (:mod:`tb.loop.__main__`): the ``make robot-rtl`` command;
- ``tb/test_loop.py``: the pytest launcher (the CI share and the mutant).
"""

__all__ = []
