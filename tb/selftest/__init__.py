"""Self-test of the testbench harness on a small registered adder."""
