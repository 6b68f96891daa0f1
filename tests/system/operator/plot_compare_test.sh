#!/bin/sh
# tools/plot on recordings in the common CSV format: `compare A B` writes one complete
# figure (no temp file left); a file that is not a uvms CSV fails
# with one line. Inputs: a 0.3 s in-process paper run (uvms-sim writes the same CSV as
# uvms-launch, uvms-recorder and uvmsctl record).
# usage: plot_compare_test.sh UVMS_SIM TOOLS_PLOT PAPER_JSON WORK_DIR
set -eu
SIM=$1 PLOT=$2 PAPER=$3 WORK=$4
rm -rf "$WORK"
mkdir -p "$WORK"
python3 - "$PAPER" "$WORK/scenario.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j.update(duration=0.3, link_switch_time=0.15, pitch_window=0.15)
json.dump(j, open(sys.argv[2], "w"))
PY
"$SIM" paper --scenario "$WORK/scenario.json" --out "$WORK/out" > "$WORK/sim.log" 2>&1
"$PLOT" compare "$WORK/out/mpc.csv" "$WORK/out/rmpf.csv" --out "$WORK/fig" --labels MPC RMPF
test -s "$WORK/fig/compare_mpc_vs_rmpf.png"
python3 -c "import sys; d=open(sys.argv[1],'rb').read(8); sys.exit(d != b'\x89PNG\r\n\x1a\n')" \
  "$WORK/fig/compare_mpc_vs_rmpf.png"
if ls "$WORK"/fig/*.tmp.png > /dev/null 2>&1; then echo "temp figure left behind"; exit 1; fi
if "$PLOT" compare "$PAPER" "$WORK/out/rmpf.csv" --out "$WORK/bad" 2> "$WORK/err"; then
  echo "a JSON file was accepted as a recording"; exit 1
fi
grep -q "not a uvms CSV" "$WORK/err"
test "$(wc -l < "$WORK/err")" -eq 1
test ! -e "$WORK/bad/compare_paper_vs_rmpf.png"
rm -rf "$WORK"
echo "tools/plot compare ok"
