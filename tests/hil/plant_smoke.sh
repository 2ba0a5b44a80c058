#!/usr/bin/env bash
# flexarm-plant smoke test on a real vcan (run inside tools/with-vcan):
#   boot-up 0x701..0x704, SDO upload of 0x6076 from node 1, TPDOs on a SYNC, EMCY 0x8130
#   250 ms after the (only) master heartbeat, clean exit on SIGTERM with the status line.
#   plant_smoke.sh /path/to/flexarm-plant [outdir]
set -euo pipefail
plant=$1
out=${2:-$(mktemp -d)}
mkdir -p "$out"
if_=${FLEXARM_CAN_IF:?run under tools/with-vcan}
log=$out/plant_smoke.candump
fail() { echo "plant_smoke: FAIL: $*" >&2; echo "--- candump:" >&2; cat "$log" >&2 || true; exit 1; }

candump -L "$if_" >"$log" &
dump=$!
sleep 0.5
"$plant" --if "$if_" --mode lockstep --master-silence-ms 200 --truth "$out/plant_smoke_truth.csv" \
  >"$out/plant_smoke.stdout" 2>"$out/plant_smoke.stderr" &
pid=$!
. "$(dirname "$0")/../../tools/hil-launch.sh"
hil_wait_plant_ready "$pid" "$out/plant_smoke.stderr" 90 || fail "$REPLY"
cansend "$if_" 601#4076600000000000      # SDO upload 0x6076:00 from node 1
sleep 0.3
cansend "$if_" 000#0100                  # NMT start all
sleep 0.3
cansend "$if_" 080#01                    # SYNC, counter 1
sleep 0.3
cansend "$if_" 77F#05                    # one master heartbeat: arms the 250 ms consumer
sleep 1.0                                # ... which then expires: 200 ms of master silence, then
                                         # node time follows the wall clock (+250 ms)
kill -TERM "$pid"
rc=0; wait "$pid" || rc=$?
sleep 0.2
kill "$dump" 2>/dev/null || true; wait "$dump" 2>/dev/null || true

[[ $rc == 0 ]] || fail "flexarm-plant exit status $rc: $(cat "$out/plant_smoke.stderr")"
for n in 1 2 3 4; do
  grep -q " 70$n#00\$" "$log" || fail "no boot-up from node $n"
done
# U32 upload response: 43 76 60 00 | 0A 00 00 00 (10 mNm rated torque).
grep -q " 581#437660000A000000\$" "$log" || fail "no SDO upload answer 0x6076 = 10 from node 1"
for n in 1 2 3; do
  grep -Eq " 18$n#[0-9A-F]{16}\$" "$log" || fail "no 8-byte TPDO1 from drive $n after SYNC"
  grep -Eq " 28$n#[0-9A-F]{4}\$" "$log" || fail "no statusword TPDO2 from drive $n"
done
grep -Eq " 184#[0-9A-F]{8}\$" "$log" || fail "no 4-byte gauge TPDO1 after SYNC"
# Lost master heartbeat: EMCY 0x8130, error register 0x11, from each drive (not the gauge).
for n in 1 2 3; do
  grep -q " 08$n#3081110000000000\$" "$log" || fail "no EMCY 0x8130 from drive $n"
done
grep -q " 084#" "$log" && fail "EMCY from the gauge"
grep -q "1 SYNCs, 1 steps, 3 EMCYs" "$out/plant_smoke.stdout" || fail "status line: $(cat "$out/plant_smoke.stdout")"
[[ $(wc -l <"$out/plant_smoke_truth.csv") == 2 ]] || fail "truth log should hold header + 1 row"
echo "plant_smoke: ok: $(cat "$out/plant_smoke.stdout")"
