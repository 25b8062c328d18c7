# Clock constraint on the generated designs' clock port (period substituted by run_vivado.tcl).
create_clock -period @PERIOD@ -name clk [get_ports clk]
