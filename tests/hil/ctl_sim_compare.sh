#!/bin/sh
# HIL vs simulation (docs/hil.md "HIL vs simulation"): the output of the HIL run of
# hil.ctl_plant_fig7_lockstep (flexarm-ctl against flexarm-plant on vcan0, lock-step,
# written by ctl_plant_lockstep.sh) against flexarm-sim --transport canopen with the same
# scenario and settings on the host (the same controller loop against the same emulated
# nodes, in one process). Lock-step is independent of wall-clock speed, so both are
# required to be bit-identical:
#   timeseries.csv (the controller's recorded, estimated base state) and truth.csv (the
#   plant's true state, every SYNC from the first, start-up and enabling included):
#   byte-identical files (cmp), and tools/hil-compare.py reports max |d| = 0 per column.
#   ctl_sim_compare.sh HILDIR SIM COMPARE OUTDIR SCENARIO [ARGS...]
set -u
hil=$1; sim=$2; cmp_=$3; out=$4; scen=$5
shift 5
rm -rf "$out"; mkdir -p "$out"
[ -s "$hil/timeseries.csv" ] && [ -s "$hil/truth.csv" ] ||
  { echo "FAIL: no HIL output in $hil (hil.ctl_plant_fig7_lockstep must run first)" >&2; exit 1; }
"$sim" "$scen" --transport canopen "$@" --out "$out/sim" >"$out/sim.stdout" 2>"$out/sim.stderr"
src=$?
cat "$out/sim.stdout"; cat "$out/sim.stderr" >&2
[ $src -eq 0 ] || { echo "FAIL: flexarm-sim --transport canopen exit status $src" >&2; exit 1; }
fail=0
for f in timeseries.csv truth.csv; do
  if cmp "$hil/$f" "$out/sim/$f"; then echo "== $f: HIL and flexarm-sim --transport canopen byte-identical ($(wc -l <"$hil/$f") lines)"
  else echo "FAIL: $f differs between the HIL run and flexarm-sim --transport canopen" >&2; fail=1; fi
done
echo "== controller time series (estimated base state): HIL vs flexarm-sim --transport canopen"
/usr/bin/python3 "$cmp_" "$hil/timeseries.csv" "$out/sim/timeseries.csv" --same-length --check base_x_m=0 || fail=1
echo "== plant truth: HIL (flexarm-plant --truth) vs flexarm-sim --transport canopen"
/usr/bin/python3 "$cmp_" "$hil/truth.csv" "$out/sim/truth.csv" --same-length --check base_x_m=0 || fail=1
exit $fail
