"""cocotbext-axi benches of the ``--interface axis`` tops (:mod:`tb.axis.cocotb_axis`)."""

__all__ = []
