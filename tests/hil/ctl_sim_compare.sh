#!/bin/sh
# HIL vs simulation (docs/hil.md "HIL vs simulation"): flexarm-ctl against flexarm-plant on
# vcan0 in lock-step (inside tools/with-vcan, via ctl_plant_lockstep.sh), then
# flexarm-sim --transport canopen with the same scenario and settings on the host (the
# same controller loop against the same emulated nodes, in one process), then
# tools/hil-compare.py sample by sample:
#   timeseries.csv (the controller's recorded, estimated base state), aligned on t_s,
#     same rows: max |d base_x_m| <= 1e-9 m;
#   truth.csv (the plant's true state), aligned on the first non-zero applied torque
#     (start-up/enabling lengths differ with wall-clock timing): max |d base_x_m| <= 1e-9 m.
#   ctl_sim_compare.sh WITH_VCAN CTL PLANT SIM COMPARE OUTDIR SCENARIO [ARGS...]
set -u
with_vcan=$1; ctl=$2; plant=$3; sim=$4; cmp=$5; out=$6; scen=$7
shift 7
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out"; mkdir -p "$out"
"$with_vcan" --timeout 600 -- "$here/ctl_plant_lockstep.sh" "$ctl" "$plant" "$out/hil" "$scen" "$@"
hrc=$?
[ $hrc -eq 0 ] || { echo "FAIL: HIL run (ctl_plant_lockstep.sh) exit status $hrc" >&2; exit 1; }
"$sim" "$scen" --transport canopen "$@" --out "$out/sim" >"$out/sim.stdout" 2>"$out/sim.stderr"
src=$?
cat "$out/sim.stdout"; cat "$out/sim.stderr" >&2
[ $src -eq 0 ] || { echo "FAIL: flexarm-sim --transport canopen exit status $src" >&2; exit 1; }
fail=0
echo "== controller time series (estimated base state): HIL vs flexarm-sim --transport canopen"
/usr/bin/python3 "$cmp" "$out/hil/timeseries.csv" "$out/sim/timeseries.csv" --same-length \
    --check base_x_m=1e-9 || fail=1
echo "== plant truth: HIL (flexarm-plant --truth) vs flexarm-sim --transport canopen"
/usr/bin/python3 "$cmp" "$out/hil/truth.csv" "$out/sim/truth.csv" --align-nonzero tau1_Nm \
    --check base_x_m=1e-9 || fail=1
exit $fail
