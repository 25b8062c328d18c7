// Behavioural simulation model of the Lattice ECP5 DP16KD (16 Kbit true dual-port block RAM)
// for the state memories of hdl_gen (hdl_gen/bram.py) and for the netlist check of a design whose
// memories Yosys maps to DP16KD. Written by hdl_gen; simulation only: synthesis takes the
// primitive from its own library, never this file. Its port list and parameters are those of
// Yosys's share/ecp5/cells_sim.v blackbox.
//
// Modelled (ECP5 sysMEM usage, Lattice FPGA-TN-02204):
//   Both ports of one width W = DATA_WIDTH_A = DATA_WIDTH_B, one of 1, 2, 4, 9, 18: 16384 / W
//   words (1024 of 18 bits, 2048 of 9), the word address in ADx[13:s] (s = 4, 3, 2, 1, 0 for
//   W = 18, 9, 4, 2, 1), the data in DIx[W-1:0] / DOx[W-1:0] (the bits above 0). W = 18:
//   ADx1 / ADx0 enable the writes of bits 17..9 / 8..0.
//   Each port on the rising edge of CLKx with CEx = 1 and CSx2..0 equal to CSDECODE_x:
//   WEx = 1 writes the word; the read latch takes the word (WEx = 0, or READBEFOREWRITE: the
//   old word; WRITETHROUGH: the new word; NORMAL: it keeps its value on a write). A read of
//   the word the other port writes at the same edge gives the old word. REGMODE_x "NOREG":
//   DOx is the latch; "OUTREG": DOx is a register of the latch, loaded on the rising edge of
//   CLKx with OCEx = 1 (two edges from the address to DOx). RSTx (RESETMODE "SYNC") clears the
//   latch and the output register at the edge. Initial contents, latches and registers 0.
// Not modelled (a parameter other than the value here stops the simulation): different
// widths on the two ports, RESETMODE "ASYNC", INITVAL_xx other than 0, INIT_DATA other than
// "STATIC", a port multiplexer (xxMUX) other than the pin itself. GSR and WID do not change
// the function here.
// verilator lint_off UNUSEDPARAM
// verilator lint_off UNUSEDSIGNAL
// verilator lint_off WIDTHEXPAND
// verilator lint_off WIDTHTRUNC
// verilator lint_off MULTIDRIVEN
module DP16KD(
    DIA17, DIA16, DIA15, DIA14, DIA13, DIA12, DIA11, DIA10, DIA9, DIA8, DIA7, DIA6,
    DIA5, DIA4, DIA3, DIA2, DIA1, DIA0, ADA13, ADA12, ADA11, ADA10, ADA9, ADA8,
    ADA7, ADA6, ADA5, ADA4, ADA3, ADA2, ADA1, ADA0, CEA, OCEA, CLKA, WEA,
    RSTA, CSA2, CSA1, CSA0, DOA17, DOA16, DOA15, DOA14, DOA13, DOA12, DOA11, DOA10,
    DOA9, DOA8, DOA7, DOA6, DOA5, DOA4, DOA3, DOA2, DOA1, DOA0, DIB17, DIB16,
    DIB15, DIB14, DIB13, DIB12, DIB11, DIB10, DIB9, DIB8, DIB7, DIB6, DIB5, DIB4,
    DIB3, DIB2, DIB1, DIB0, ADB13, ADB12, ADB11, ADB10, ADB9, ADB8, ADB7, ADB6,
    ADB5, ADB4, ADB3, ADB2, ADB1, ADB0, CEB, OCEB, CLKB, WEB, RSTB, CSB2,
    CSB1, CSB0, DOB17, DOB16, DOB15, DOB14, DOB13, DOB12, DOB11, DOB10, DOB9, DOB8,
    DOB7, DOB6, DOB5, DOB4, DOB3, DOB2, DOB1, DOB0
);
    input DIA17, DIA16, DIA15, DIA14, DIA13, DIA12, DIA11, DIA10, DIA9, DIA8, DIA7, DIA6, DIA5, DIA4, DIA3, DIA2, DIA1, DIA0;
    input ADA13, ADA12, ADA11, ADA10, ADA9, ADA8, ADA7, ADA6, ADA5, ADA4, ADA3, ADA2, ADA1, ADA0;
    input CEA, OCEA, CLKA, WEA, RSTA, CSA2, CSA1, CSA0;
    output DOA17, DOA16, DOA15, DOA14, DOA13, DOA12, DOA11, DOA10, DOA9, DOA8, DOA7, DOA6, DOA5, DOA4, DOA3, DOA2, DOA1, DOA0;
    input DIB17, DIB16, DIB15, DIB14, DIB13, DIB12, DIB11, DIB10, DIB9, DIB8, DIB7, DIB6, DIB5, DIB4, DIB3, DIB2, DIB1, DIB0;
    input ADB13, ADB12, ADB11, ADB10, ADB9, ADB8, ADB7, ADB6, ADB5, ADB4, ADB3, ADB2, ADB1, ADB0;
    input CEB, OCEB, CLKB, WEB, RSTB, CSB2, CSB1, CSB0;
    output DOB17, DOB16, DOB15, DOB14, DOB13, DOB12, DOB11, DOB10, DOB9, DOB8, DOB7, DOB6, DOB5, DOB4, DOB3, DOB2, DOB1, DOB0;
    parameter DATA_WIDTH_A = 18;
    parameter DATA_WIDTH_B = 18;
    parameter REGMODE_A = "NOREG";
    parameter REGMODE_B = "NOREG";
    parameter RESETMODE = "SYNC";
    parameter ASYNC_RESET_RELEASE = "SYNC";
    parameter CSDECODE_A = "0b000";
    parameter CSDECODE_B = "0b000";
    parameter WRITEMODE_A = "NORMAL";
    parameter WRITEMODE_B = "NORMAL";
    parameter WID = 0;
    parameter GSR = "ENABLED";
    parameter INIT_DATA = "STATIC";
    parameter DIA17MUX = "DIA17";
    parameter DIA16MUX = "DIA16";
    parameter DIA15MUX = "DIA15";
    parameter DIA14MUX = "DIA14";
    parameter DIA13MUX = "DIA13";
    parameter DIA12MUX = "DIA12";
    parameter DIA11MUX = "DIA11";
    parameter DIA10MUX = "DIA10";
    parameter DIA9MUX = "DIA9";
    parameter DIA8MUX = "DIA8";
    parameter DIA7MUX = "DIA7";
    parameter DIA6MUX = "DIA6";
    parameter DIA5MUX = "DIA5";
    parameter DIA4MUX = "DIA4";
    parameter DIA3MUX = "DIA3";
    parameter DIA2MUX = "DIA2";
    parameter DIA1MUX = "DIA1";
    parameter DIA0MUX = "DIA0";
    parameter ADA13MUX = "ADA13";
    parameter ADA12MUX = "ADA12";
    parameter ADA11MUX = "ADA11";
    parameter ADA10MUX = "ADA10";
    parameter ADA9MUX = "ADA9";
    parameter ADA8MUX = "ADA8";
    parameter ADA7MUX = "ADA7";
    parameter ADA6MUX = "ADA6";
    parameter ADA5MUX = "ADA5";
    parameter ADA4MUX = "ADA4";
    parameter ADA3MUX = "ADA3";
    parameter ADA2MUX = "ADA2";
    parameter ADA1MUX = "ADA1";
    parameter ADA0MUX = "ADA0";
    parameter CEAMUX = "CEA";
    parameter OCEAMUX = "OCEA";
    parameter CLKAMUX = "CLKA";
    parameter WEAMUX = "WEA";
    parameter RSTAMUX = "RSTA";
    parameter CSA2MUX = "CSA2";
    parameter CSA1MUX = "CSA1";
    parameter CSA0MUX = "CSA0";
    parameter DOA17MUX = "DOA17";
    parameter DOA16MUX = "DOA16";
    parameter DOA15MUX = "DOA15";
    parameter DOA14MUX = "DOA14";
    parameter DOA13MUX = "DOA13";
    parameter DOA12MUX = "DOA12";
    parameter DOA11MUX = "DOA11";
    parameter DOA10MUX = "DOA10";
    parameter DOA9MUX = "DOA9";
    parameter DOA8MUX = "DOA8";
    parameter DOA7MUX = "DOA7";
    parameter DOA6MUX = "DOA6";
    parameter DOA5MUX = "DOA5";
    parameter DOA4MUX = "DOA4";
    parameter DOA3MUX = "DOA3";
    parameter DOA2MUX = "DOA2";
    parameter DOA1MUX = "DOA1";
    parameter DOA0MUX = "DOA0";
    parameter DIB17MUX = "DIB17";
    parameter DIB16MUX = "DIB16";
    parameter DIB15MUX = "DIB15";
    parameter DIB14MUX = "DIB14";
    parameter DIB13MUX = "DIB13";
    parameter DIB12MUX = "DIB12";
    parameter DIB11MUX = "DIB11";
    parameter DIB10MUX = "DIB10";
    parameter DIB9MUX = "DIB9";
    parameter DIB8MUX = "DIB8";
    parameter DIB7MUX = "DIB7";
    parameter DIB6MUX = "DIB6";
    parameter DIB5MUX = "DIB5";
    parameter DIB4MUX = "DIB4";
    parameter DIB3MUX = "DIB3";
    parameter DIB2MUX = "DIB2";
    parameter DIB1MUX = "DIB1";
    parameter DIB0MUX = "DIB0";
    parameter ADB13MUX = "ADB13";
    parameter ADB12MUX = "ADB12";
    parameter ADB11MUX = "ADB11";
    parameter ADB10MUX = "ADB10";
    parameter ADB9MUX = "ADB9";
    parameter ADB8MUX = "ADB8";
    parameter ADB7MUX = "ADB7";
    parameter ADB6MUX = "ADB6";
    parameter ADB5MUX = "ADB5";
    parameter ADB4MUX = "ADB4";
    parameter ADB3MUX = "ADB3";
    parameter ADB2MUX = "ADB2";
    parameter ADB1MUX = "ADB1";
    parameter ADB0MUX = "ADB0";
    parameter CEBMUX = "CEB";
    parameter OCEBMUX = "OCEB";
    parameter CLKBMUX = "CLKB";
    parameter WEBMUX = "WEB";
    parameter RSTBMUX = "RSTB";
    parameter CSB2MUX = "CSB2";
    parameter CSB1MUX = "CSB1";
    parameter CSB0MUX = "CSB0";
    parameter DOB17MUX = "DOB17";
    parameter DOB16MUX = "DOB16";
    parameter DOB15MUX = "DOB15";
    parameter DOB14MUX = "DOB14";
    parameter DOB13MUX = "DOB13";
    parameter DOB12MUX = "DOB12";
    parameter DOB11MUX = "DOB11";
    parameter DOB10MUX = "DOB10";
    parameter DOB9MUX = "DOB9";
    parameter DOB8MUX = "DOB8";
    parameter DOB7MUX = "DOB7";
    parameter DOB6MUX = "DOB6";
    parameter DOB5MUX = "DOB5";
    parameter DOB4MUX = "DOB4";
    parameter DOB3MUX = "DOB3";
    parameter DOB2MUX = "DOB2";
    parameter DOB1MUX = "DOB1";
    parameter DOB0MUX = "DOB0";
    parameter INITVAL_00 = 320'h0;
    parameter INITVAL_01 = 320'h0;
    parameter INITVAL_02 = 320'h0;
    parameter INITVAL_03 = 320'h0;
    parameter INITVAL_04 = 320'h0;
    parameter INITVAL_05 = 320'h0;
    parameter INITVAL_06 = 320'h0;
    parameter INITVAL_07 = 320'h0;
    parameter INITVAL_08 = 320'h0;
    parameter INITVAL_09 = 320'h0;
    parameter INITVAL_0A = 320'h0;
    parameter INITVAL_0B = 320'h0;
    parameter INITVAL_0C = 320'h0;
    parameter INITVAL_0D = 320'h0;
    parameter INITVAL_0E = 320'h0;
    parameter INITVAL_0F = 320'h0;
    parameter INITVAL_10 = 320'h0;
    parameter INITVAL_11 = 320'h0;
    parameter INITVAL_12 = 320'h0;
    parameter INITVAL_13 = 320'h0;
    parameter INITVAL_14 = 320'h0;
    parameter INITVAL_15 = 320'h0;
    parameter INITVAL_16 = 320'h0;
    parameter INITVAL_17 = 320'h0;
    parameter INITVAL_18 = 320'h0;
    parameter INITVAL_19 = 320'h0;
    parameter INITVAL_1A = 320'h0;
    parameter INITVAL_1B = 320'h0;
    parameter INITVAL_1C = 320'h0;
    parameter INITVAL_1D = 320'h0;
    parameter INITVAL_1E = 320'h0;
    parameter INITVAL_1F = 320'h0;
    parameter INITVAL_20 = 320'h0;
    parameter INITVAL_21 = 320'h0;
    parameter INITVAL_22 = 320'h0;
    parameter INITVAL_23 = 320'h0;
    parameter INITVAL_24 = 320'h0;
    parameter INITVAL_25 = 320'h0;
    parameter INITVAL_26 = 320'h0;
    parameter INITVAL_27 = 320'h0;
    parameter INITVAL_28 = 320'h0;
    parameter INITVAL_29 = 320'h0;
    parameter INITVAL_2A = 320'h0;
    parameter INITVAL_2B = 320'h0;
    parameter INITVAL_2C = 320'h0;
    parameter INITVAL_2D = 320'h0;
    parameter INITVAL_2E = 320'h0;
    parameter INITVAL_2F = 320'h0;
    parameter INITVAL_30 = 320'h0;
    parameter INITVAL_31 = 320'h0;
    parameter INITVAL_32 = 320'h0;
    parameter INITVAL_33 = 320'h0;
    parameter INITVAL_34 = 320'h0;
    parameter INITVAL_35 = 320'h0;
    parameter INITVAL_36 = 320'h0;
    parameter INITVAL_37 = 320'h0;
    parameter INITVAL_38 = 320'h0;
    parameter INITVAL_39 = 320'h0;
    parameter INITVAL_3A = 320'h0;
    parameter INITVAL_3B = 320'h0;
    parameter INITVAL_3C = 320'h0;
    parameter INITVAL_3D = 320'h0;
    parameter INITVAL_3E = 320'h0;
    parameter INITVAL_3F = 320'h0;

    localparam W = DATA_WIDTH_A;
    localparam S = W == 18 ? 4 : W == 9 ? 3 : W == 4 ? 2 : W == 2 ? 1 : 0;
    localparam DEPTH = 16384 >> S;

    reg [17:0] mem [0:DEPTH-1];
    reg [17:0] latch_a, latch_b, out_a, out_b;
    integer i;

    wire [17:0] di_a = {DIA17, DIA16, DIA15, DIA14, DIA13, DIA12, DIA11, DIA10, DIA9, DIA8, DIA7, DIA6, DIA5, DIA4, DIA3, DIA2, DIA1, DIA0};
    wire [17:0] di_b = {DIB17, DIB16, DIB15, DIB14, DIB13, DIB12, DIB11, DIB10, DIB9, DIB8, DIB7, DIB6, DIB5, DIB4, DIB3, DIB2, DIB1, DIB0};
    wire [13:0] ad_a = {ADA13, ADA12, ADA11, ADA10, ADA9, ADA8, ADA7, ADA6, ADA5, ADA4, ADA3, ADA2, ADA1, ADA0};
    wire [13:0] ad_b = {ADB13, ADB12, ADB11, ADB10, ADB9, ADB8, ADB7, ADB6, ADB5, ADB4, ADB3, ADB2, ADB1, ADB0};
    wire [13:0] word_a = ad_a >> S;
    wire [13:0] word_b = ad_b >> S;
    wire [17:0] mask = W == 18 ? 18'h3ffff : (18'h1 << W) - 18'h1;
    // the bits a write changes: all W, or the enabled byte lanes of an 18-bit port
    wire [17:0] lanes_a = W == 18 ? {{9{ADA1}}, {9{ADA0}}} : mask;
    wire [17:0] lanes_b = W == 18 ? {{9{ADB1}}, {9{ADB0}}} : mask;
    wire sel_a = CEA && {CSA2, CSA1, CSA0} == 3'b000;
    wire sel_b = CEB && {CSB2, CSB1, CSB0} == 3'b000;

    initial begin
        for (i = 0; i < DEPTH; i = i + 1)
            mem[i] = 18'd0;
        latch_a = 18'd0;
        latch_b = 18'd0;
        out_a = 18'd0;
        out_b = 18'd0;
        if (DATA_WIDTH_A != DATA_WIDTH_B)
            $fatal(1, "DP16KD model: the two ports must have one width");
        if (W != 1 && W != 2 && W != 4 && W != 9 && W != 18)
            $fatal(1, "DP16KD model: DATA_WIDTH must be 1, 2, 4, 9 or 18");
        if (RESETMODE != "SYNC" || INIT_DATA != "STATIC"
                || CSDECODE_A != "0b000" || CSDECODE_B != "0b000"
                || (REGMODE_A != "NOREG" && REGMODE_A != "OUTREG")
                || (REGMODE_B != "NOREG" && REGMODE_B != "OUTREG")
                || (WRITEMODE_A != "NORMAL" && WRITEMODE_A != "WRITETHROUGH"
                    && WRITEMODE_A != "READBEFOREWRITE")
                || (WRITEMODE_B != "NORMAL" && WRITEMODE_B != "WRITETHROUGH"
                    && WRITEMODE_B != "READBEFOREWRITE"))
            $fatal(1, "DP16KD model: a parameter value that is not modelled");
        if (INITVAL_00 != 320'h0 || INITVAL_01 != 320'h0 || INITVAL_02 != 320'h0 || INITVAL_03 != 320'h0
                || INITVAL_04 != 320'h0 || INITVAL_05 != 320'h0 || INITVAL_06 != 320'h0 || INITVAL_07 != 320'h0
                || INITVAL_08 != 320'h0 || INITVAL_09 != 320'h0 || INITVAL_0A != 320'h0 || INITVAL_0B != 320'h0
                || INITVAL_0C != 320'h0 || INITVAL_0D != 320'h0 || INITVAL_0E != 320'h0 || INITVAL_0F != 320'h0
                || INITVAL_10 != 320'h0 || INITVAL_11 != 320'h0 || INITVAL_12 != 320'h0 || INITVAL_13 != 320'h0
                || INITVAL_14 != 320'h0 || INITVAL_15 != 320'h0 || INITVAL_16 != 320'h0 || INITVAL_17 != 320'h0
                || INITVAL_18 != 320'h0 || INITVAL_19 != 320'h0 || INITVAL_1A != 320'h0 || INITVAL_1B != 320'h0
                || INITVAL_1C != 320'h0 || INITVAL_1D != 320'h0 || INITVAL_1E != 320'h0 || INITVAL_1F != 320'h0
                || INITVAL_20 != 320'h0 || INITVAL_21 != 320'h0 || INITVAL_22 != 320'h0 || INITVAL_23 != 320'h0
                || INITVAL_24 != 320'h0 || INITVAL_25 != 320'h0 || INITVAL_26 != 320'h0 || INITVAL_27 != 320'h0
                || INITVAL_28 != 320'h0 || INITVAL_29 != 320'h0 || INITVAL_2A != 320'h0 || INITVAL_2B != 320'h0
                || INITVAL_2C != 320'h0 || INITVAL_2D != 320'h0 || INITVAL_2E != 320'h0 || INITVAL_2F != 320'h0
                || INITVAL_30 != 320'h0 || INITVAL_31 != 320'h0 || INITVAL_32 != 320'h0 || INITVAL_33 != 320'h0
                || INITVAL_34 != 320'h0 || INITVAL_35 != 320'h0 || INITVAL_36 != 320'h0 || INITVAL_37 != 320'h0
                || INITVAL_38 != 320'h0 || INITVAL_39 != 320'h0 || INITVAL_3A != 320'h0 || INITVAL_3B != 320'h0
                || INITVAL_3C != 320'h0 || INITVAL_3D != 320'h0 || INITVAL_3E != 320'h0 || INITVAL_3F != 320'h0)
            $fatal(1, "DP16KD model: initial contents other than 0 are not modelled");
        if (DIA17MUX != "DIA17" || DIA16MUX != "DIA16" || DIA15MUX != "DIA15"
                || DIA14MUX != "DIA14" || DIA13MUX != "DIA13" || DIA12MUX != "DIA12"
                || DIA11MUX != "DIA11" || DIA10MUX != "DIA10" || DIA9MUX != "DIA9"
                || DIA8MUX != "DIA8" || DIA7MUX != "DIA7" || DIA6MUX != "DIA6"
                || DIA5MUX != "DIA5" || DIA4MUX != "DIA4" || DIA3MUX != "DIA3"
                || DIA2MUX != "DIA2" || DIA1MUX != "DIA1" || DIA0MUX != "DIA0"
                || ADA13MUX != "ADA13" || ADA12MUX != "ADA12" || ADA11MUX != "ADA11"
                || ADA10MUX != "ADA10" || ADA9MUX != "ADA9" || ADA8MUX != "ADA8"
                || ADA7MUX != "ADA7" || ADA6MUX != "ADA6" || ADA5MUX != "ADA5"
                || ADA4MUX != "ADA4" || ADA3MUX != "ADA3" || ADA2MUX != "ADA2"
                || ADA1MUX != "ADA1" || ADA0MUX != "ADA0" || CEAMUX != "CEA"
                || OCEAMUX != "OCEA" || CLKAMUX != "CLKA" || WEAMUX != "WEA"
                || RSTAMUX != "RSTA" || CSA2MUX != "CSA2" || CSA1MUX != "CSA1"
                || CSA0MUX != "CSA0" || DOA17MUX != "DOA17" || DOA16MUX != "DOA16"
                || DOA15MUX != "DOA15" || DOA14MUX != "DOA14" || DOA13MUX != "DOA13"
                || DOA12MUX != "DOA12" || DOA11MUX != "DOA11" || DOA10MUX != "DOA10"
                || DOA9MUX != "DOA9" || DOA8MUX != "DOA8" || DOA7MUX != "DOA7"
                || DOA6MUX != "DOA6" || DOA5MUX != "DOA5" || DOA4MUX != "DOA4"
                || DOA3MUX != "DOA3" || DOA2MUX != "DOA2" || DOA1MUX != "DOA1"
                || DOA0MUX != "DOA0" || DIB17MUX != "DIB17" || DIB16MUX != "DIB16"
                || DIB15MUX != "DIB15" || DIB14MUX != "DIB14" || DIB13MUX != "DIB13"
                || DIB12MUX != "DIB12" || DIB11MUX != "DIB11" || DIB10MUX != "DIB10"
                || DIB9MUX != "DIB9" || DIB8MUX != "DIB8" || DIB7MUX != "DIB7"
                || DIB6MUX != "DIB6" || DIB5MUX != "DIB5" || DIB4MUX != "DIB4"
                || DIB3MUX != "DIB3" || DIB2MUX != "DIB2" || DIB1MUX != "DIB1"
                || DIB0MUX != "DIB0" || ADB13MUX != "ADB13" || ADB12MUX != "ADB12"
                || ADB11MUX != "ADB11" || ADB10MUX != "ADB10" || ADB9MUX != "ADB9"
                || ADB8MUX != "ADB8" || ADB7MUX != "ADB7" || ADB6MUX != "ADB6"
                || ADB5MUX != "ADB5" || ADB4MUX != "ADB4" || ADB3MUX != "ADB3"
                || ADB2MUX != "ADB2" || ADB1MUX != "ADB1" || ADB0MUX != "ADB0"
                || CEBMUX != "CEB" || OCEBMUX != "OCEB" || CLKBMUX != "CLKB"
                || WEBMUX != "WEB" || RSTBMUX != "RSTB" || CSB2MUX != "CSB2"
                || CSB1MUX != "CSB1" || CSB0MUX != "CSB0" || DOB17MUX != "DOB17"
                || DOB16MUX != "DOB16" || DOB15MUX != "DOB15" || DOB14MUX != "DOB14"
                || DOB13MUX != "DOB13" || DOB12MUX != "DOB12" || DOB11MUX != "DOB11"
                || DOB10MUX != "DOB10" || DOB9MUX != "DOB9" || DOB8MUX != "DOB8"
                || DOB7MUX != "DOB7" || DOB6MUX != "DOB6" || DOB5MUX != "DOB5"
                || DOB4MUX != "DOB4" || DOB3MUX != "DOB3" || DOB2MUX != "DOB2"
                || DOB1MUX != "DOB1" || DOB0MUX != "DOB0")
            $fatal(1, "DP16KD model: a port multiplexer that is not modelled");
    end

    // port A
    always @(posedge CLKA) begin
        if (RSTA) begin
            latch_a <= 18'd0;
        end else if (sel_a) begin
            if (WEA) begin
                mem[word_a] <= (mem[word_a] & ~lanes_a) | (di_a & lanes_a);
                if (WRITEMODE_A == "WRITETHROUGH")
                    latch_a <= ((mem[word_a] & ~lanes_a) | (di_a & lanes_a)) & mask;
                else if (WRITEMODE_A == "READBEFOREWRITE")
                    latch_a <= mem[word_a] & mask;
            end else begin
                latch_a <= mem[word_a] & mask;
            end
        end
        if (RSTA)
            out_a <= 18'd0;
        else if (OCEA)
            out_a <= latch_a;
    end
    wire [17:0] do_a = REGMODE_A == "OUTREG" ? out_a : latch_a;
    assign {DOA17, DOA16, DOA15, DOA14, DOA13, DOA12, DOA11, DOA10, DOA9, DOA8, DOA7, DOA6, DOA5, DOA4, DOA3, DOA2, DOA1, DOA0} = do_a;

    // port B
    always @(posedge CLKB) begin
        if (RSTB) begin
            latch_b <= 18'd0;
        end else if (sel_b) begin
            if (WEB) begin
                mem[word_b] <= (mem[word_b] & ~lanes_b) | (di_b & lanes_b);
                if (WRITEMODE_B == "WRITETHROUGH")
                    latch_b <= ((mem[word_b] & ~lanes_b) | (di_b & lanes_b)) & mask;
                else if (WRITEMODE_B == "READBEFOREWRITE")
                    latch_b <= mem[word_b] & mask;
            end else begin
                latch_b <= mem[word_b] & mask;
            end
        end
        if (RSTB)
            out_b <= 18'd0;
        else if (OCEB)
            out_b <= latch_b;
    end
    wire [17:0] do_b = REGMODE_B == "OUTREG" ? out_b : latch_b;
    assign {DOB17, DOB16, DOB15, DOB14, DOB13, DOB12, DOB11, DOB10, DOB9, DOB8, DOB7, DOB6, DOB5, DOB4, DOB3, DOB2, DOB1, DOB0} = do_b;
endmodule
