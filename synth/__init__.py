"""Synthesis flows for the generated Verilog and the report of the paper's tables.

Run ``python -m synth --help`` for the command line and ``python -m synth.report --help`` for the
sweep and the report.  Yosys targets the Virtex-6 family (``synth_xilinx -family xc6v``: area only,
timing is an estimate, see :mod:`synth.v6_timing`); Yosys + nextpnr-ecp5 give a real post-route
Fmax on a Lattice ECP5 LFE5U-85F.
"""

__all__ = ["__version__"]

__version__ = "0.1.0"
