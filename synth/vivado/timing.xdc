# Clock constraint on the generated design's clock port (clk, or aclk for --interface axis);
# the port name and the period (ns) are filled in by run_vivado.tcl or python -m synth.vendor.
create_clock -period @PERIOD@ -name @CLOCK@ [get_ports @CLOCK@]
