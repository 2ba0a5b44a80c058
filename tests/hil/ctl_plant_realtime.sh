#!/bin/bash
# flexarm-ctl and flexarm-plant both in real time on vcan0 (inside tools/with-vcan), fig7-com (the extension, as the demo)
# shortened, CiA deadlines (docs/hil.md "Real time"). What holds on any host, loaded or
# not, is asserted: flexarm-ctl ends by itself with 0 (run complete) or 3 (fault, safe
# state), never hangs; ctl.json counts cycles, overruns, system calls and compute times;
# after a fault the safe phase is 10-50 cycles and candump.log ends with NMT
# pre-operational (000#8000); after a complete run every running cycle is in the CSV.
# FLEXARM_RT_EXPECT_COMPLETE=1 (a host that keeps 1 kHz) also requires exit 0 and no fault.
#   ctl_plant_realtime.sh CTL PLANT OUTDIR [CTL ARGS...]
set -u
ctl=$1; plant=$2; out=$3; shift 3
rm -rf "$out"; mkdir -p "$out"
cut -d' ' -f1-3 /proc/loadavg >"$out/load_before"
"$(dirname "$0")/../../tools/hil-launch.sh" --plant-stdout "$out/plant.stdout" --plant-stderr "$out/plant.stderr" \
  "$plant" --if vcan0 --mode realtime --truth "$out/truth.csv" -- \
  "$ctl" fig7-com --if vcan0 --mode realtime --out "$out" --set scenario.duration_s=0.5 --set scenario.hold_s=0 "$@" \
  >"$out/ctl.stdout" 2>"$out/ctl.stderr"
rc=$?
cut -d' ' -f1-3 /proc/loadavg >"$out/load_after"
tail -2 "$out/ctl.stdout"; cat "$out/ctl.stderr" >&2; cat "$out/plant.stdout"
fail=0
[ $rc -eq 0 ] || [ $rc -eq 3 ] || { echo "FAIL: flexarm-ctl exit status $rc (0 or 3 expected)" >&2; fail=1; }
/usr/bin/python3 - "$out" "$rc" "${FLEXARM_RT_EXPECT_COMPLETE:-0}" <<'PY' || fail=1
import json, os, sys
d, rc, expect = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
j = json.load(open(os.path.join(d, "ctl.json")))
bad = []
for k in ("cycles", "overruns", "skipped_slots", "safe_cycles", "syscalls_per_cycle", "compute_us", "sync_to_command_us"):
    if k not in j:
        bad.append(f"ctl.json: {k} missing")
if j.get("mode") != "realtime" or j.get("deadlines") != "cia":
    bad.append(f"ctl.json: mode {j.get('mode')} deadlines {j.get('deadlines')}")
if j["cycles"] < 1 or j["overruns"] > j["cycles"]:
    bad.append(f"cycles {j['cycles']}, overruns {j['overruns']}")
if not j["run_cycles"] <= j["syscalls_per_cycle"]["cycles"] <= j["cycles"]:
    bad.append("syscalls_per_cycle not counted for every cycle outside the safe phase")
if j["syscalls_per_cycle"]["cycles"] > 0 and j["syscalls_per_cycle"]["mean"] <= 0:
    bad.append("no system calls counted")
last = open(os.path.join(d, "candump.log")).read().rstrip("\n").rsplit("\n", 1)[-1]
if not last.endswith(" 000#8000"):
    bad.append(f"candump.log ends with {last!r}, not NMT pre-operational")
if rc == 3:
    if j["fault"] is None or not (10 <= j["safe_cycles"] <= 50):
        bad.append(f"fault {j['fault']!r}, safe cycles {j['safe_cycles']} (10-50)")
if rc == 0:
    rows = sum(1 for _ in open(os.path.join(d, "timeseries.csv"))) - 1
    if j["fault"] is not None or rows != j["run_cycles"]:
        bad.append(f"exit 0 with fault {j['fault']!r} or {rows} CSV rows for {j['run_cycles']} running cycles")
if expect and (rc != 0 or j["fault"] is not None):
    bad.append(f"FLEXARM_RT_EXPECT_COMPLETE: exit {rc}, fault {j['fault']!r}")
print(f"real time: exit {rc}, {j['cycles']} cycles ({j['run_cycles']} running), {j['overruns']} overruns, "
      f"{j['skipped_slots']} skipped slots, fault {j['fault']!r}, "
      f"{j['syscalls_per_cycle']['mean']:.2f} system calls per cycle")
for b in bad:
    print("FAIL:", b, file=sys.stderr)
sys.exit(1 if bad else 0)
PY
exit $fail
