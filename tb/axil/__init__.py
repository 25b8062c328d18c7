"""cocotbext-axi bench of the AXI4-Lite register bank (:class:`hdl_gen.regbank.RegisterBank`)."""

__all__ = []
