#!/bin/bash
# tools/jitter.sh runs and its jitter.json has every field (docs/hil.md "Timing"); a short
# run (2 s of cyclictest, 0.2 s of motion). No timing is asserted: only that each part ran
# and was measured (counts), whatever the machine's load.
#   jitter_tool.sh ROOT OUTDIR
set -u
root=$1; out=$2
rm -rf "$out"
"$root/tools/jitter.sh" --out "$out" --seconds 2 --duration 0.2 --hold 0 || { echo "FAIL: jitter.sh exit $?" >&2; exit 1; }
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
d = sys.argv[1]
j = json.load(open(os.path.join(d, "jitter.json")))
bad = []
if j.get("environment") not in ("uml", "netns", "host", "qemu"):
    bad.append(f"environment {j.get('environment')!r}")
for k in ("cyclictest", "sync_period_error", "sync_to_command", "compute"):
    for f in ("p50_us", "p99_us", "p999_us", "max_us"):
        if f not in j.get(k, {}):
            bad.append(f"{k}.{f} missing")
for k in ("overruns", "syscalls_per_cycle", "fault", "summary"):
    if k not in j:
        bad.append(f"{k} missing")
if j["cyclictest"].get("n", 0) < 1000:  # 2 s at 1 kHz, whatever the latencies
    bad.append(f"cyclictest: only {j['cyclictest'].get('n')} samples")
if j["sync_period_error"].get("n", 0) < 1 or j["sync_period_error"]["p50_us"] is None:
    bad.append("no SYNC period measured on the bus")
if not isinstance(j["overruns"], int):
    bad.append("overruns is not a count")
if j["fault"] is not None and not isinstance(j["fault"], str):
    bad.append("fault is neither null nor a message")
if not isinstance(j["summary"], dict) or "crossed_cleanly" not in j["summary"]:
    bad.append("summary is not flexarm-ctl's summary.json")
if not os.path.getsize(os.path.join(d, "jitter.png")) > 0:
    bad.append("no jitter.png")
for b in bad:
    print("FAIL:", b, file=sys.stderr)
print("jitter.json:", json.dumps({k: j[k] for k in ("environment", "overruns", "syscalls_per_cycle", "fault")}))
sys.exit(1 if bad else 0)
PY
