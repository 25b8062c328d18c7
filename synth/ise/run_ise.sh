#!/bin/sh
# ISE 14.7 flow for the Virtex-6 xc6vlx240t-1ff1156 (the paper's device): xst, ngdbuild, map,
# par, trce. Not run by this project (ISE is not installed here); for users who have ISE.
#
# Usage: run_ise.sh DESIGN.v TOP [PERIOD_NS] [OUTDIR]
#   DESIGN.v   any generated Verilog (python -m hdl_gen ..., or synth/wrapper output)
#   TOP        its top module
#   PERIOD_NS  clock period constraint in ns (default 80 ns, about the paper's one-shot t_s);
#              python -m synth.vendor ise --fmax MHZ ... gives 1000 / MHZ
#   OUTDIR     working directory (default ise_TOP)
# The constraint goes on the top's clock port: aclk when the design has one (--interface
# axis), else clk; CLOCK=name in the environment overrides it.
# One-shot designs have their logic between the input ports and the output register; to time it
# as a register-to-register path, wrap it first:  python -m synth.wrapper DESIGN.v TOP > W.v
# and synthesise W.v with top TOP_timing.
set -eu
[ $# -ge 2 ] || { sed -n '5,15p' "$0"; exit 2; }
SCRIPT_DIR=$(cd "$(dirname "$0")" && pwd)
DESIGN=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
TOP=$2
PERIOD=${3:-80}
OUT=${4:-ise_$TOP}
PART=xc6vlx240t-ff1156-1
if [ -z "${CLOCK:-}" ]; then
    if grep -Eq '^[[:space:]]*input[[:space:]]+aclk[[:space:]]*;' "$DESIGN"; then CLOCK=aclk; else CLOCK=clk; fi
fi

mkdir -p "$OUT"
cd "$OUT"
echo "verilog work \"$DESIGN\"" > "$TOP.prj"
sed -e "s/@TOP@/$TOP/g" -e "s/@PART@/$PART/g" "$SCRIPT_DIR/xst_options.xst" > "$TOP.xst"
sed -e "s/@PERIOD@/$PERIOD/g" -e "s/@CLOCK@/$CLOCK/g" "$SCRIPT_DIR/timing.ucf" > "$TOP.ucf"
echo "constraint: $CLOCK period $PERIOD ns ($OUT/$TOP.ucf)"

xst -ifn "$TOP.xst" -ofn "$TOP.syr"
ngdbuild -p "$PART" -uc "$TOP.ucf" "$TOP.ngc" "$TOP.ngd"
map -p "$PART" -w -o "${TOP}_map.ncd" "$TOP.ngd" "$TOP.pcf"
par -w "${TOP}_map.ncd" "$TOP.ncd" "$TOP.pcf"
trce -v 10 -u 10 "$TOP.ncd" "$TOP.pcf" -o "$TOP.twr"

echo "== utilisation (map report) =="
grep -E "Number of Slice Registers|Number of Slice LUTs|Number of DSP48E1s" "${TOP}_map.mrp" || true
echo "== timing (trce) =="
grep -E "Minimum period|Maximum frequency|Timing errors" "$TOP.twr" || true
