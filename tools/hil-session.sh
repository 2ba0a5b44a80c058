#!/usr/bin/env bash
# One HIL session on an up CAN interface (run by tools/run-demo.sh inside tools/with-vcan):
# starts flexarm-plant, runs flexarm-ctl for the scenario, stops the plant (tools/hil-launch.sh).
#   hil-session.sh BUILD_DIR OUT_DIR SCENARIO PROFILE [extra flexarm-ctl args...]
# Exit status: flexarm-ctl's (0 ok, 3 fault, ...), or the plant's if only it failed.
set -u
build=$1 out=$2 scenario=$3 profile=$4
shift 4
ifname=${FLEXARM_CAN_IF:-vcan0}
plant=$build/plant_sim/app/flexarm-plant
ctl=$build/can_bridge/ctl/flexarm-ctl
mkdir -p "$out"
"$(dirname "$0")/hil-launch.sh" --plant-stdout "$out/plant.log" --plant-stderr "$out/plant.stderr" --plant-rc "$out/plant.rc" \
  "$plant" --if "$ifname" --mode lockstep --truth "$out/plant_truth.csv" -- \
  "$ctl" "$scenario" --if "$ifname" --mode lockstep --profile "$profile" --out "$out" -q "$@" 2>"$out/ctl.stderr" |
  tee "$out/ctl.stdout"
rc=${PIPESTATUS[0]}
prc=$(cat "$out/plant.rc" 2>/dev/null || echo 125)
[[ -s $out/ctl.stderr ]] && cat "$out/ctl.stderr" >&2
if ((rc == 0 && prc != 0)); then
  echo "hil-session: flexarm-plant exited with $prc (see $out/plant.log, $out/plant.stderr)" >&2
  exit "$prc"
fi
exit "$rc"
