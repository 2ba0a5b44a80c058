#!/bin/sh
# flexarm-ctl against flexarm-plant on vcan0, lock-step, one scenario (run inside
# tools/with-vcan). Checks: ctl exit status 0, summary.json with a neighbourhood entry,
# a candump -l log that starts with the master's boot-up, the plant stopped cleanly.
#   ctl_plant_lockstep.sh CTL PLANT OUTDIR [SCENARIO] [CTL ARGS...]
set -u
ctl=$1; plant=$2; out=$3; scen=${4:-fig7-com}
shift 3; [ $# -gt 0 ] && shift
rm -rf "$out"; mkdir -p "$out"
# Dead-peer bounds far above any stall of a living process (a guest on a loaded host was
# seen stalling 6.1 s): 60 s for the controller's wait, 61 s of master silence for the plant.
# The launcher (tools/hil-launch.sh) starts the controller once the plant is ready.
"$(dirname "$0")/../../tools/hil-launch.sh" --plant-stdout "$out/plant.stdout" --plant-stderr "$out/plant.stderr" \
  --plant-rc "$out/plant.rc" \
  "$plant" --if vcan0 --mode lockstep --master-silence-ms 61000 --truth "$out/truth.csv" -- \
  "$ctl" "$scen" --if vcan0 --mode lockstep --timeout-ms 60000 --out "$out" "$@" >"$out/ctl.stdout" 2>"$out/ctl.stderr"
rc=$?
prc=$(cat "$out/plant.rc" 2>/dev/null || echo 125)
cat "$out/ctl.stdout"; cat "$out/ctl.stderr" >&2; cat "$out/plant.stdout"
fail=0
[ $rc -eq 0 ] || { echo "FAIL: flexarm-ctl exit status $rc" >&2; fail=1; }
[ $prc -eq 0 ] || { echo "FAIL: flexarm-plant exit status $prc" >&2; fail=1; }
grep -q '"t_in_s": [0-9]' "$out/summary.json" || { echo "FAIL: no t_in in summary.json" >&2; fail=1; }
head -1 "$out/candump.log" | grep -Eq '^\([0-9]{10}\.[0-9]{6}\) vcan0 77F#00$' || { echo "FAIL: candump.log format" >&2; head -2 "$out/candump.log" >&2; fail=1; }
[ -s "$out/timeseries.csv" ] || { echo "FAIL: no timeseries.csv" >&2; fail=1; }
exit $fail
