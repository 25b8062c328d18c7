// Behavioural simulation model of the Lattice ECP5 CCU2C (two bits of a carry chain) for the
// fused add/subtract adders of hdl_gen (hdl_gen/carry.py). Written by hdl_gen; simulation only:
// synthesis takes the primitive from its own library, never this file. Its port list and
// parameters are those of the CCU2C of Yosys's share/ecp5/cells_sim.v.
//
// Modelled (Lattice FPGA Libraries Reference Guide, CCU2C), per half h = 0, 1:
//   F_h = INITh[{D_h, C_h, B_h, A_h}], the half's LUT4 (the propagate);
//   G_h = INITh[{B_h, A_h}], its LUT2 on A and B (the generate: the LUT4 with C = D = 0);
//   each LUT a tree of 2:1 multiplexers on D, C, B, A (an unknown input whose value does not
//   matter to INIT gives a known output, as in the device);
//   with INJECT1_h = "NO": S_h = F_h ^ CI_h and CO_h = F_h ? CI_h : G_h,
//   CI_0 = CIN, CI_1 = CO_0, COUT = CO_1.
// Not modelled (stops the simulation): INJECT1_h = "YES" (the half as a plain LUT4, carry in
// cut), or any other value.
// verilator lint_off UNUSEDPARAM
module CCU2C(CIN, A0, B0, C0, D0, A1, B1, C1, D1, S0, S1, COUT);
  input CIN, A0, B0, C0, D0, A1, B1, C1, D1;
  output S0, S1, COUT;
  parameter [15:0] INIT0 = 16'h0000;
  parameter [15:0] INIT1 = 16'h0000;
  parameter INJECT1_0 = "YES";
  parameter INJECT1_1 = "YES";

  // a LUT4 as a tree of multiplexers, as in the device: an input that is unknown (a
  // reset-less register before its first load) gives a known output where INIT does not
  // depend on it
  function lut4;
    input [15:0] init;
    input a, b, c, d;
    reg [7:0] s3;
    reg [3:0] s2;
    reg [1:0] s1;
    begin
      s3 = d ? init[15:8] : init[7:0];
      s2 = c ? s3[7:4] : s3[3:0];
      s1 = b ? s2[3:2] : s2[1:0];
      lut4 = a ? s1[1] : s1[0];
    end
  endfunction

  wire f0 = lut4(INIT0, A0, B0, C0, D0);
  wire g0 = lut4(INIT0, A0, B0, 1'b0, 1'b0);
  wire co0 = f0 ? CIN : g0;
  wire f1 = lut4(INIT1, A1, B1, C1, D1);
  wire g1 = lut4(INIT1, A1, B1, 1'b0, 1'b0);
  assign S0 = f0 ^ CIN;
  assign S1 = f1 ^ co0;
  assign COUT = f1 ? co0 : g1;

  // (a simulator's check, which Yosys skips: it elaborates the module with its defaults too)
  // synopsys translate_off
  initial begin
    if (INJECT1_0 != "NO" || INJECT1_1 != "NO")
      $fatal(1, "CCU2C model: a parameter value that is not modelled (INJECT1_0, INJECT1_1 must be NO)");
  end
  // synopsys translate_on
endmodule
