// Behavioural simulation model of the Lattice ECP5 MULT18X18D (18 x 18 multiplier) for the
// registered hard multipliers of hdl_gen (hdl_gen/dsp.py). Written by hdl_gen; simulation only:
// synthesis takes the primitive from its own library (Yosys share/ecp5/cells_bb.v), never this
// file. Its port list and parameters are those of cells_bb.v.
//
// Modelled (ECP5 sysDSP usage, Lattice FPGA-TN-02205):
//   P[35:0] = A * B, each operand two's complement when its SIGNEDA / SIGNEDB is 1, unsigned
//   when 0; the 36-bit product is exact in every mode.
//   Register levels, each "NONE" (bypassed) or clocked by CLK0..CLK3 with its clock enable
//   CE0..CE3 and reset RST0..RST3 (RESETMODE "SYNC" or "ASYNC"; reset and initial value 0):
//     REG_INPUTA_* (A with SIGNEDA), REG_INPUTB_* (B with SIGNEDB), REG_INPUTC_* (C),
//     REG_PIPELINE_* (the product), REG_OUTPUT_* (P and SIGNEDP).
//   The latency from A, B to P is the number of enabled levels on the path: input (A and B
//   alike), pipeline, output; 0 with every level "NONE" (a combinational multiplier).
//   SOURCEA = 1 takes A from SRIA, SOURCEB = 1 takes B from SRIB (SOURCEB_MODE "B_SHIFT").
//   ROA, ROB, ROC, SROA, SROB: the operands after their input registers; SIGNEDP: the
//   product is signed (SIGNEDA or SIGNEDB).
// Not modelled (a parameter other than its default stops the simulation): MULT_BYPASS,
// SOURCEB_MODE other than "B_SHIFT", CAS_MATCH_REG, HIGHSPEED_CLK. CLKn_DIV and GSR do not
// change the function here (the registers start at 0).
// verilator lint_off UNUSEDPARAM
// verilator lint_off UNUSEDSIGNAL
// verilator lint_off WIDTHEXPAND
module MULT18X18D(
    A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0, B17, B16,
    B15, B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0, C17, C16, C15, C14,
    C13, C12, C11, C10, C9, C8, C7, C6, C5, C4, C3, C2, C1, C0, SIGNEDA, SIGNEDB, SOURCEA,
    SOURCEB, CLK3, CLK2, CLK1, CLK0, CE3, CE2, CE1, CE0, RST3, RST2, RST1, RST0, SRIA17, SRIA16,
    SRIA15, SRIA14, SRIA13, SRIA12, SRIA11, SRIA10, SRIA9, SRIA8, SRIA7, SRIA6, SRIA5, SRIA4,
    SRIA3, SRIA2, SRIA1, SRIA0, SRIB17, SRIB16, SRIB15, SRIB14, SRIB13, SRIB12, SRIB11, SRIB10,
    SRIB9, SRIB8, SRIB7, SRIB6, SRIB5, SRIB4, SRIB3, SRIB2, SRIB1, SRIB0, SROA17, SROA16,
    SROA15, SROA14, SROA13, SROA12, SROA11, SROA10, SROA9, SROA8, SROA7, SROA6, SROA5, SROA4,
    SROA3, SROA2, SROA1, SROA0, SROB17, SROB16, SROB15, SROB14, SROB13, SROB12, SROB11, SROB10,
    SROB9, SROB8, SROB7, SROB6, SROB5, SROB4, SROB3, SROB2, SROB1, SROB0, ROA17, ROA16, ROA15,
    ROA14, ROA13, ROA12, ROA11, ROA10, ROA9, ROA8, ROA7, ROA6, ROA5, ROA4, ROA3, ROA2, ROA1,
    ROA0, ROB17, ROB16, ROB15, ROB14, ROB13, ROB12, ROB11, ROB10, ROB9, ROB8, ROB7, ROB6, ROB5,
    ROB4, ROB3, ROB2, ROB1, ROB0, ROC17, ROC16, ROC15, ROC14, ROC13, ROC12, ROC11, ROC10, ROC9,
    ROC8, ROC7, ROC6, ROC5, ROC4, ROC3, ROC2, ROC1, ROC0, P35, P34, P33, P32, P31, P30, P29,
    P28, P27, P26, P25, P24, P23, P22, P21, P20, P19, P18, P17, P16, P15, P14, P13, P12, P11,
    P10, P9, P8, P7, P6, P5, P4, P3, P2, P1, P0, SIGNEDP
);
    parameter REG_INPUTA_CLK = "NONE";
    parameter REG_INPUTA_CE = "CE0";
    parameter REG_INPUTA_RST = "RST0";
    parameter REG_INPUTB_CLK = "NONE";
    parameter REG_INPUTB_CE = "CE0";
    parameter REG_INPUTB_RST = "RST0";
    parameter REG_INPUTC_CLK = "NONE";
    parameter REG_INPUTC_CE = "CE0";
    parameter REG_INPUTC_RST = "RST0";
    parameter REG_PIPELINE_CLK = "NONE";
    parameter REG_PIPELINE_CE = "CE0";
    parameter REG_PIPELINE_RST = "RST0";
    parameter REG_OUTPUT_CLK = "NONE";
    parameter REG_OUTPUT_CE = "CE0";
    parameter REG_OUTPUT_RST = "RST0";
    parameter CLK0_DIV = "ENABLED";
    parameter CLK1_DIV = "ENABLED";
    parameter CLK2_DIV = "ENABLED";
    parameter CLK3_DIV = "ENABLED";
    parameter HIGHSPEED_CLK = "NONE";
    parameter GSR = "ENABLED";
    parameter CAS_MATCH_REG = "FALSE";
    parameter SOURCEB_MODE = "B_SHIFT";
    parameter MULT_BYPASS = "DISABLED";
    parameter RESETMODE = "SYNC";
    input A17;
    input A16;
    input A15;
    input A14;
    input A13;
    input A12;
    input A11;
    input A10;
    input A9;
    input A8;
    input A7;
    input A6;
    input A5;
    input A4;
    input A3;
    input A2;
    input A1;
    input A0;
    input B17;
    input B16;
    input B15;
    input B14;
    input B13;
    input B12;
    input B11;
    input B10;
    input B9;
    input B8;
    input B7;
    input B6;
    input B5;
    input B4;
    input B3;
    input B2;
    input B1;
    input B0;
    input C17;
    input C16;
    input C15;
    input C14;
    input C13;
    input C12;
    input C11;
    input C10;
    input C9;
    input C8;
    input C7;
    input C6;
    input C5;
    input C4;
    input C3;
    input C2;
    input C1;
    input C0;
    input SIGNEDA;
    input SIGNEDB;
    input SOURCEA;
    input SOURCEB;
    input CLK3;
    input CLK2;
    input CLK1;
    input CLK0;
    input CE3;
    input CE2;
    input CE1;
    input CE0;
    input RST3;
    input RST2;
    input RST1;
    input RST0;
    input SRIA17;
    input SRIA16;
    input SRIA15;
    input SRIA14;
    input SRIA13;
    input SRIA12;
    input SRIA11;
    input SRIA10;
    input SRIA9;
    input SRIA8;
    input SRIA7;
    input SRIA6;
    input SRIA5;
    input SRIA4;
    input SRIA3;
    input SRIA2;
    input SRIA1;
    input SRIA0;
    input SRIB17;
    input SRIB16;
    input SRIB15;
    input SRIB14;
    input SRIB13;
    input SRIB12;
    input SRIB11;
    input SRIB10;
    input SRIB9;
    input SRIB8;
    input SRIB7;
    input SRIB6;
    input SRIB5;
    input SRIB4;
    input SRIB3;
    input SRIB2;
    input SRIB1;
    input SRIB0;
    output SROA17;
    output SROA16;
    output SROA15;
    output SROA14;
    output SROA13;
    output SROA12;
    output SROA11;
    output SROA10;
    output SROA9;
    output SROA8;
    output SROA7;
    output SROA6;
    output SROA5;
    output SROA4;
    output SROA3;
    output SROA2;
    output SROA1;
    output SROA0;
    output SROB17;
    output SROB16;
    output SROB15;
    output SROB14;
    output SROB13;
    output SROB12;
    output SROB11;
    output SROB10;
    output SROB9;
    output SROB8;
    output SROB7;
    output SROB6;
    output SROB5;
    output SROB4;
    output SROB3;
    output SROB2;
    output SROB1;
    output SROB0;
    output ROA17;
    output ROA16;
    output ROA15;
    output ROA14;
    output ROA13;
    output ROA12;
    output ROA11;
    output ROA10;
    output ROA9;
    output ROA8;
    output ROA7;
    output ROA6;
    output ROA5;
    output ROA4;
    output ROA3;
    output ROA2;
    output ROA1;
    output ROA0;
    output ROB17;
    output ROB16;
    output ROB15;
    output ROB14;
    output ROB13;
    output ROB12;
    output ROB11;
    output ROB10;
    output ROB9;
    output ROB8;
    output ROB7;
    output ROB6;
    output ROB5;
    output ROB4;
    output ROB3;
    output ROB2;
    output ROB1;
    output ROB0;
    output ROC17;
    output ROC16;
    output ROC15;
    output ROC14;
    output ROC13;
    output ROC12;
    output ROC11;
    output ROC10;
    output ROC9;
    output ROC8;
    output ROC7;
    output ROC6;
    output ROC5;
    output ROC4;
    output ROC3;
    output ROC2;
    output ROC1;
    output ROC0;
    output P35;
    output P34;
    output P33;
    output P32;
    output P31;
    output P30;
    output P29;
    output P28;
    output P27;
    output P26;
    output P25;
    output P24;
    output P23;
    output P22;
    output P21;
    output P20;
    output P19;
    output P18;
    output P17;
    output P16;
    output P15;
    output P14;
    output P13;
    output P12;
    output P11;
    output P10;
    output P9;
    output P8;
    output P7;
    output P6;
    output P5;
    output P4;
    output P3;
    output P2;
    output P1;
    output P0;
    output SIGNEDP;

    wire [17:0] a_pin = {A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0};
    wire [17:0] b_pin = {B17, B16, B15, B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0};
    wire [17:0] c_pin = {C17, C16, C15, C14, C13, C12, C11, C10, C9, C8, C7, C6, C5, C4, C3, C2, C1, C0};
    wire [17:0] sria = {SRIA17, SRIA16, SRIA15, SRIA14, SRIA13, SRIA12, SRIA11, SRIA10, SRIA9, SRIA8, SRIA7,
        SRIA6, SRIA5, SRIA4, SRIA3, SRIA2, SRIA1, SRIA0};
    wire [17:0] srib = {SRIB17, SRIB16, SRIB15, SRIB14, SRIB13, SRIB12, SRIB11, SRIB10, SRIB9, SRIB8, SRIB7,
        SRIB6, SRIB5, SRIB4, SRIB3, SRIB2, SRIB1, SRIB0};

    initial begin
        if (MULT_BYPASS != "DISABLED" || SOURCEB_MODE != "B_SHIFT" || CAS_MATCH_REG != "FALSE"
                || HIGHSPEED_CLK != "NONE")
            $fatal(1, "MULT18X18D model: a parameter value that is not modelled");
        if (RESETMODE != "SYNC" && RESETMODE != "ASYNC")
            $fatal(1, "MULT18X18D model: RESETMODE must be SYNC or ASYNC");
    end

    wire [18:0] a_q, b_q;
    wire [17:0] c_q;

    // ina
    wire ina_clk = REG_INPUTA_CLK == "CLK1" ? CLK1 : REG_INPUTA_CLK == "CLK2" ? CLK2 :
                     REG_INPUTA_CLK == "CLK3" ? CLK3 : CLK0;
    wire ina_ce = REG_INPUTA_CE == "CE1" ? CE1 : REG_INPUTA_CE == "CE2" ? CE2 : REG_INPUTA_CE == "CE3" ? CE3 : CE0;
    wire ina_rst = REG_INPUTA_RST == "RST1" ? RST1 : REG_INPUTA_RST == "RST2" ? RST2 :
                     REG_INPUTA_RST == "RST3" ? RST3 : RST0;
    reg [18:0] ina_r = 19'd0;
    generate
        if (REG_INPUTA_CLK == "NONE") begin : ina_none
            assign a_q = {SIGNEDA, SOURCEA ? sria : a_pin};
        end else if (RESETMODE == "ASYNC") begin : ina_async
            always @(posedge ina_clk or posedge ina_rst)
                if (ina_rst) ina_r <= 19'd0;
                else if (ina_ce) ina_r <= {SIGNEDA, SOURCEA ? sria : a_pin};
            assign a_q = ina_r;
        end else begin : ina_sync
            always @(posedge ina_clk)
                if (ina_rst) ina_r <= 19'd0;
                else if (ina_ce) ina_r <= {SIGNEDA, SOURCEA ? sria : a_pin};
            assign a_q = ina_r;
        end
    endgenerate


    // inb
    wire inb_clk = REG_INPUTB_CLK == "CLK1" ? CLK1 : REG_INPUTB_CLK == "CLK2" ? CLK2 :
                     REG_INPUTB_CLK == "CLK3" ? CLK3 : CLK0;
    wire inb_ce = REG_INPUTB_CE == "CE1" ? CE1 : REG_INPUTB_CE == "CE2" ? CE2 : REG_INPUTB_CE == "CE3" ? CE3 : CE0;
    wire inb_rst = REG_INPUTB_RST == "RST1" ? RST1 : REG_INPUTB_RST == "RST2" ? RST2 :
                     REG_INPUTB_RST == "RST3" ? RST3 : RST0;
    reg [18:0] inb_r = 19'd0;
    generate
        if (REG_INPUTB_CLK == "NONE") begin : inb_none
            assign b_q = {SIGNEDB, SOURCEB ? srib : b_pin};
        end else if (RESETMODE == "ASYNC") begin : inb_async
            always @(posedge inb_clk or posedge inb_rst)
                if (inb_rst) inb_r <= 19'd0;
                else if (inb_ce) inb_r <= {SIGNEDB, SOURCEB ? srib : b_pin};
            assign b_q = inb_r;
        end else begin : inb_sync
            always @(posedge inb_clk)
                if (inb_rst) inb_r <= 19'd0;
                else if (inb_ce) inb_r <= {SIGNEDB, SOURCEB ? srib : b_pin};
            assign b_q = inb_r;
        end
    endgenerate


    // inc
    wire inc_clk = REG_INPUTC_CLK == "CLK1" ? CLK1 : REG_INPUTC_CLK == "CLK2" ? CLK2 :
                     REG_INPUTC_CLK == "CLK3" ? CLK3 : CLK0;
    wire inc_ce = REG_INPUTC_CE == "CE1" ? CE1 : REG_INPUTC_CE == "CE2" ? CE2 : REG_INPUTC_CE == "CE3" ? CE3 : CE0;
    wire inc_rst = REG_INPUTC_RST == "RST1" ? RST1 : REG_INPUTC_RST == "RST2" ? RST2 :
                     REG_INPUTC_RST == "RST3" ? RST3 : RST0;
    reg [17:0] inc_r = 18'd0;
    generate
        if (REG_INPUTC_CLK == "NONE") begin : inc_none
            assign c_q = c_pin;
        end else if (RESETMODE == "ASYNC") begin : inc_async
            always @(posedge inc_clk or posedge inc_rst)
                if (inc_rst) inc_r <= 18'd0;
                else if (inc_ce) inc_r <= c_pin;
            assign c_q = inc_r;
        end else begin : inc_sync
            always @(posedge inc_clk)
                if (inc_rst) inc_r <= 18'd0;
                else if (inc_ce) inc_r <= c_pin;
            assign c_q = inc_r;
        end
    endgenerate

    // the exact product: each operand extended by its sign bit (SIGNEDx = 1) or a 0
    wire signed [18:0] a_ext = {a_q[18] & a_q[17], a_q[17:0]};
    wire signed [18:0] b_ext = {b_q[18] & b_q[17], b_q[17:0]};
    wire signed [37:0] product = a_ext * b_ext;
    wire [36:0] m_q, p_q;

    // pipe
    wire pipe_clk = REG_PIPELINE_CLK == "CLK1" ? CLK1 : REG_PIPELINE_CLK == "CLK2" ? CLK2 :
                     REG_PIPELINE_CLK == "CLK3" ? CLK3 : CLK0;
    wire pipe_ce = REG_PIPELINE_CE == "CE1" ? CE1 : REG_PIPELINE_CE == "CE2" ? CE2 : REG_PIPELINE_CE == "CE3" ? CE3 : CE0;
    wire pipe_rst = REG_PIPELINE_RST == "RST1" ? RST1 : REG_PIPELINE_RST == "RST2" ? RST2 :
                     REG_PIPELINE_RST == "RST3" ? RST3 : RST0;
    reg [36:0] pipe_r = 37'd0;
    generate
        if (REG_PIPELINE_CLK == "NONE") begin : pipe_none
            assign m_q = {a_q[18] | b_q[18], product[35:0]};
        end else if (RESETMODE == "ASYNC") begin : pipe_async
            always @(posedge pipe_clk or posedge pipe_rst)
                if (pipe_rst) pipe_r <= 37'd0;
                else if (pipe_ce) pipe_r <= {a_q[18] | b_q[18], product[35:0]};
            assign m_q = pipe_r;
        end else begin : pipe_sync
            always @(posedge pipe_clk)
                if (pipe_rst) pipe_r <= 37'd0;
                else if (pipe_ce) pipe_r <= {a_q[18] | b_q[18], product[35:0]};
            assign m_q = pipe_r;
        end
    endgenerate


    // outp
    wire outp_clk = REG_OUTPUT_CLK == "CLK1" ? CLK1 : REG_OUTPUT_CLK == "CLK2" ? CLK2 :
                     REG_OUTPUT_CLK == "CLK3" ? CLK3 : CLK0;
    wire outp_ce = REG_OUTPUT_CE == "CE1" ? CE1 : REG_OUTPUT_CE == "CE2" ? CE2 : REG_OUTPUT_CE == "CE3" ? CE3 : CE0;
    wire outp_rst = REG_OUTPUT_RST == "RST1" ? RST1 : REG_OUTPUT_RST == "RST2" ? RST2 :
                     REG_OUTPUT_RST == "RST3" ? RST3 : RST0;
    reg [36:0] outp_r = 37'd0;
    generate
        if (REG_OUTPUT_CLK == "NONE") begin : outp_none
            assign p_q = m_q;
        end else if (RESETMODE == "ASYNC") begin : outp_async
            always @(posedge outp_clk or posedge outp_rst)
                if (outp_rst) outp_r <= 37'd0;
                else if (outp_ce) outp_r <= m_q;
            assign p_q = outp_r;
        end else begin : outp_sync
            always @(posedge outp_clk)
                if (outp_rst) outp_r <= 37'd0;
                else if (outp_ce) outp_r <= m_q;
            assign p_q = outp_r;
        end
    endgenerate

    assign {P35, P34, P33, P32, P31, P30, P29, P28, P27, P26, P25, P24, P23, P22, P21, P20, P19,
            P18, P17, P16, P15, P14, P13, P12, P11, P10, P9, P8, P7, P6, P5, P4, P3, P2, P1, P0} = p_q[35:0];
    assign SIGNEDP = p_q[36];
    assign {ROA17, ROA16, ROA15, ROA14, ROA13, ROA12, ROA11, ROA10, ROA9, ROA8, ROA7, ROA6,
            ROA5, ROA4, ROA3, ROA2, ROA1, ROA0} = a_q[17:0];
    assign {ROB17, ROB16, ROB15, ROB14, ROB13, ROB12, ROB11, ROB10, ROB9, ROB8, ROB7, ROB6,
            ROB5, ROB4, ROB3, ROB2, ROB1, ROB0} = b_q[17:0];
    assign {ROC17, ROC16, ROC15, ROC14, ROC13, ROC12, ROC11, ROC10, ROC9, ROC8, ROC7, ROC6,
            ROC5, ROC4, ROC3, ROC2, ROC1, ROC0} = c_q;
    assign {SROA17, SROA16, SROA15, SROA14, SROA13, SROA12, SROA11, SROA10, SROA9, SROA8, SROA7,
            SROA6, SROA5, SROA4, SROA3, SROA2, SROA1, SROA0} = a_q[17:0];
    assign {SROB17, SROB16, SROB15, SROB14, SROB13, SROB12, SROB11, SROB10, SROB9, SROB8, SROB7,
            SROB6, SROB5, SROB4, SROB3, SROB2, SROB1, SROB0} = b_q[17:0];
endmodule
// verilator lint_on WIDTHEXPAND
// verilator lint_on UNUSEDSIGNAL
// verilator lint_on UNUSEDPARAM
