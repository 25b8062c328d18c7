# Vivado non-project flow for a 7-series part (default xc7vx485tffg1157-2, the Virtex-7 of the
# paper's comparison). Vivado does not support Virtex-6; use synth/ise for that. Not run by this
# project (Vivado is not installed here); for users who have Vivado.
#
# Usage: vivado -mode batch -source run_vivado.tcl -tclargs DESIGN.v TOP ?PERIOD_NS? ?PART? ?OUTDIR?
# PERIOD_NS defaults to 20 ns (python -m synth.vendor vivado --fmax MHZ ... gives 1000 / MHZ).
# The clock constraint goes on the top's clock port: aclk when the design has one (--interface
# axis), else clk; the environment variable CLOCK overrides it.
# One-shot designs: wrap them first (python -m synth.wrapper DESIGN.v TOP > W.v, top TOP_timing)
# so that the inference is a register-to-register path.

set script_dir [file dirname [file normalize [info script]]]
if {[llength $argv] < 2} {
    puts "usage: vivado -mode batch -source run_vivado.tcl -tclargs DESIGN.v TOP ?PERIOD_NS? ?PART? ?OUTDIR?"
    exit 2
}
set design [file normalize [lindex $argv 0]]
set top    [lindex $argv 1]
set period [expr {[llength $argv] > 2 ? [lindex $argv 2] : 20.0}]
set part   [expr {[llength $argv] > 3 ? [lindex $argv 3] : "xc7vx485tffg1157-2"}]
set outdir [expr {[llength $argv] > 4 ? [lindex $argv 4] : "vivado_$top"}]
file mkdir $outdir

# The clock port: aclk (AXI4-Stream tops) or clk.
if {[info exists ::env(CLOCK)] && $::env(CLOCK) ne ""} {
    set clock $::env(CLOCK)
} else {
    set fh [open $design r]
    set text [read $fh]
    close $fh
    set clock [expr {[regexp -line {^\s*input\s+aclk\s*;} $text] ? "aclk" : "clk"}]
}

# Clock constraint from the template, with the period and the clock filled in.
set fh [open [file join $script_dir timing.xdc] r]
set xdc [string map [list @PERIOD@ $period @CLOCK@ $clock] [read $fh]]
close $fh
puts "constraint: $clock period $period ns ([file join $outdir timing.xdc])"
set fh [open [file join $outdir timing.xdc] w]
puts $fh $xdc
close $fh

read_verilog $design
read_xdc [file join $outdir timing.xdc]
synth_design -top $top -part $part
report_utilization -file [file join $outdir post_synth_utilization.rpt]
opt_design
place_design
route_design
report_utilization -file [file join $outdir utilization.rpt]
report_timing_summary -file [file join $outdir timing_summary.rpt]

set wns [get_property SLACK [get_timing_paths -max_paths 1 -nworst 1 -setup]]
puts [format "period %.3f ns, WNS %.3f ns, Fmax %.2f MHz" $period $wns \
        [expr {1000.0 / ($period - $wns)}]]
