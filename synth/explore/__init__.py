"""Design-space exploration on Dask: a grid over the generator options, one task per point.

``python -m synth.explore`` (see :mod:`synth.explore.cli`) builds a grid with one axis per
generator option of :data:`hdl_gen.options.OPTIONS` (each given as a comma list), and for every
point generates the Verilog, runs a short bit-exact check against the golden model, computes the
MSE against float64 and synthesises it for the chosen targets. The points are Dask tasks: on a
``LocalCluster`` sized to the machine, on an existing cluster (``--scheduler ADDRESS``) or on
workers started by a batch system through ``dask-jobqueue`` (``--jobqueue slurm|pbs|sge``).
Results go to ``DIR/results.csv``, one row per point and target, keyed by the SHA of the
generated Verilog and the tool versions, so an interrupted sweep resumes where it stopped.
``--pick`` answers "which configuration is smallest for my clock and my accuracy?" and
``--report`` writes the Pareto fronts.

=================  ===========================================================================
module             what it holds
=================  ===========================================================================
``grid``           axes from ``OPTIONS``, comma lists, points, the command of a point
``check``          the short bit-exact check: cocotb stream today, ``tb.bulk`` when it exists
``point``          one point: generate, check, MSE, synthesis; its result rows and key
``results``        ``results.csv``: columns, read, merge, write
``engine``         Dask clients (local, address, jobqueue), submitting points, progress, resume
``pareto``         non-dominated configurations and the pick query
``report``         ``explore.md`` and the LUT-Fmax PNG
``speed``          the serial / parallel wall-time benchmark of one grid
``cli``            the command line
=================  ===========================================================================
"""

__all__ = []
