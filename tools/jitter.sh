#!/usr/bin/env bash
# Jitter benchmark: cyclictest and flexarm-ctl's real-time cycle against flexarm-plant, in
# one session on one vcan (docs/hil.md "Timing").
#   tools/jitter.sh --out DIR [--seconds S] [--duration S] [--hold S] [--deadlines cia|slow-host]
# Uses build/release, or the tree named by FLEXARM_BUILD_DIR. Where the host kernel has no
# vcan, the measurement runs inside tools/with-vcan (qemu or uml guest); the analysis
# (tools/jitter_report.py: table, DIR/jitter.json, DIR/jitter.png) runs on the host.
# In DIR: cyclictest.hist (cyclictest -h), bus.log (candump -L of the run), ctl/ (flexarm-ctl's
# outputs: ctl.json, summary.json, candump.log), plant.stdout, env.txt (mode, load, kernel).
# Exit status: 0 measured (a fault of the run is reported in jitter.json, not an error),
# 1 a part did not run, 2 bad arguments.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)
out= seconds=5 duration=0.5 hold=0 deadlines=cia inner=0
usage() { sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while (($#)); do
  case $1 in
    --out) out=${2:?}; shift 2 ;;
    --seconds) seconds=${2:?}; shift 2 ;;
    --duration) duration=${2:?}; shift 2 ;;
    --hold) hold=${2:?}; shift 2 ;;
    --deadlines) deadlines=${2:?}; shift 2 ;;
    --inner) inner=1; shift ;;
    -h|--help) usage ;;
    *) echo "jitter.sh: unknown argument '$1'" >&2; usage ;;
  esac
done
[ -n "$out" ] || { echo "jitter.sh: --out DIR is required" >&2; usage; }
[[ $seconds =~ ^[0-9]+$ ]] && [ "$seconds" -ge 1 ] || { echo "jitter.sh: --seconds needs a whole number >= 1, got '$seconds'" >&2; exit 2; }
case $deadlines in cia|slow-host) ;; *) echo "jitter.sh: --deadlines cia|slow-host, got '$deadlines'" >&2; exit 2 ;; esac
build=${FLEXARM_BUILD_DIR:-$root/build/release}
ctl=$build/can_bridge/ctl/flexarm-ctl plant=$build/plant_sim/app/flexarm-plant
for b in "$ctl" "$plant"; do [ -x "$b" ] || { echo "jitter.sh: $b missing (build the release preset or set FLEXARM_BUILD_DIR)" >&2; exit 1; }; done
command -v cyclictest >/dev/null || { echo "jitter.sh: cyclictest missing (Debian rt-tests; tools/setup.sh)" >&2; exit 1; }
mkdir -p "$out"; out=$(cd "$out" && pwd)

if [ "$inner" -eq 0 ] && [ -z "${FLEXARM_CAN_IF:-}" ]; then
  # Not on a vcan yet: measure inside with-vcan, then analyse here.
  args=(--inner --out "$out" --seconds "$seconds" --duration "$duration" --hold "$hold" --deadlines "$deadlines")
  echo "host_load_before=$(cut -d' ' -f1-3 /proc/loadavg)" >"$out/host.txt"
  FLEXARM_BUILD_DIR=$build "$root/tools/with-vcan" --timeout 1200 --env FLEXARM_BUILD_DIR -- "$root/tools/jitter.sh" "${args[@]}"
  echo "host_load_after=$(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/host.txt"
  exec /usr/bin/python3 "$root/tools/jitter_report.py" "$out"
fi

if=${FLEXARM_CAN_IF:-vcan0}
{
  echo "environment=${FLEXARM_VCAN_MODE:-host}"
  echo "kernel=$(uname -r)"
  echo "cpus=$(nproc)"
  echo "load_before=$(cut -d' ' -f1-3 /proc/loadavg)"
} >"$out/env.txt"
# 1. cyclictest: one thread, 1 kHz, SCHED_FIFO 80, clock_nanosleep (its default), memory locked.
cyclictest -q -m -t 1 -p 80 -i 1000 -D "$seconds" -h 100000 >"$out/cyclictest.hist" 2>"$out/cyclictest.stderr" ||
  { echo "jitter.sh: cyclictest failed: $(tail -2 "$out/cyclictest.stderr")" >&2; exit 1; }
# 2. the real-time run, with the bus recorded by candump (kernel receive stamps).
candump -L "$if" >"$out/bus.log" 2>"$out/candump.stderr" &
cpid=$!
pargs=(); [ "$deadlines" = slow-host ] && pargs=(--sync-window off)  # the plant side of slow-host
rc=0
"$here/hil-launch.sh" --plant-stdout "$out/plant.stdout" --plant-stderr "$out/plant.stderr" \
  "$plant" --if "$if" --mode realtime "${pargs[@]}" -- \
  "$ctl" fig7-com --if "$if" --mode realtime --deadlines "$deadlines" --out "$out/ctl" \
  --set scenario.duration_s="$duration" --set scenario.hold_s="$hold" >"$out/ctl.stdout" 2>"$out/ctl.stderr" || rc=$?
sleep 0.2; kill -TERM "$cpid" 2>/dev/null || true; wait "$cpid" || true
{ echo "ctl_exit=$rc"; echo "load_after=$(cut -d' ' -f1-3 /proc/loadavg)"; } >>"$out/env.txt"
[ -s "$out/ctl/ctl.json" ] || { echo "jitter.sh: flexarm-ctl wrote no ctl.json (exit $rc): $(tail -2 "$out/ctl.stderr")" >&2; exit 1; }
[ "$inner" -eq 1 ] && exit 0
exec /usr/bin/python3 "$root/tools/jitter_report.py" "$out"
