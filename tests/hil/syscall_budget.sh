#!/bin/bash
# System-call budget of the 1 kHz path (docs/hil.md "System-call budget"), inside
# tools/with-vcan: flexarm-plant and flexarm-ctl, lock-step, a short fig7-com, each under
# strace -f. A cycle = the system calls between two SYNC batches: for flexarm-ctl from one
# sendmmsg whose first frame is a SYNC (can_id 0x080: iov_base "\x80\x00\x00\x00") to the
# next; for flexarm-plant from one recvmmsg that took in a SYNC to the next. Counted over
# the running cycles (SYNC 150 to the 50th from the end; enabling ends at ~101).
# Fails when the mean exceeds the budget: flexarm-ctl <= CTL_MAX (default 6: in real time
# clock_nanosleep, sendmmsg SYNC, ppoll, recvmmsg, sendmmsg commands, write candump.log;
# lock-step has no clock_nanosleep), not counting the extra ppoll + recvmmsg pairs of
# feedback that came in more than one batch (the scheduler woke flexarm-ctl between the
# plant's frames: 0-3 pairs a cycle, depending on the load; reported, not budgeted);
# flexarm-plant <= PLANT_MAX (default 4: recvmmsg SYNC, sendmmsg TPDO1, recvmmsg commands,
# now and then a TPDO2 / heartbeat sendmmsg).
# Clock reads through the vDSO are no system calls here; ctl.json counts them too.
#   syscall_budget.sh CTL PLANT OUTDIR
set -u
ctl=$1; plant=$2; out=$3
CTL_MAX=${CTL_MAX:-6}; PLANT_MAX=${PLANT_MAX:-4}
command -v strace >/dev/null || { echo "FAIL: strace missing (tools/setup.sh installs it)" >&2; exit 1; }
rm -rf "$out"; mkdir -p "$out"
strace -f -qq -xx -o "$out/plant.strace" "$plant" --if vcan0 --mode lockstep --master-silence-ms 61000 \
  >"$out/plant.stdout" 2>"$out/plant.stderr" &
ppid=$!
# $ppid is strace, so not tools/hil-launch.sh itself (it would stop strace): its readiness test.
. "$(dirname "$0")/../../tools/hil-launch.sh"
hil_wait_plant_ready "$ppid" "$out/plant.stderr" 90 || exit 1
strace -f -qq -xx -o "$out/ctl.strace" "$ctl" fig7-com --if vcan0 --mode lockstep --timeout-ms 60000 --out "$out" \
  --set scenario.duration_s=0.5 --set scenario.hold_s=0 >"$out/ctl.stdout" 2>"$out/ctl.stderr"
rc=$?
# $ppid is strace: stop the plant itself (strace then exits with it).
pkill -TERM -P $ppid 2>/dev/null; wait $ppid
cat "$out/ctl.stdout" "$out/plant.stdout"
# per_cycle FILE CALL: mean / p50 / max / cycles of the windows between marker lines.
# per_cycle FILE CALL EXCL: mean / p50 / max / cycles of the windows between marker
# lines; EXCL=1: minus 2 per recvmmsg after the first in the window (split batches).
per_cycle() {
  awk -v call="$2" -v excl="$3" '
    / resumed>/ { next }             # the second half of an interrupted call
    { n++ }
    index($0, call "(") && index($0, "iov_base=\"\\x80\\x00\\x00\\x00") { m++; at[m] = n; rv[m] = r }
    index($0, "recvmmsg(") { r++ }
    END { for (i = 150; i + 50 <= m; i++) { c = at[i + 1] - at[i]; x = rv[i + 1] - rv[i]
            if (excl && x > 1) c -= 2 * (x - 1)
            print c } }' "$1" | sort -n |
    awk '{ c[++k] = $1; s += $1 } END { if (k == 0) { print "0 0 0 0"; exit }
                                        printf "%.2f %d %d %d\n", s / k, c[int((k + 1) / 2)], c[k], k }'
}
read -r raw_m raw_50 raw_max _ <<<"$(per_cycle "$out/ctl.strace" sendmmsg 0)"
fail=0
[ $rc -eq 0 ] || { echo "FAIL: flexarm-ctl exit status $rc" >&2; fail=1; }
read -r cm c50 cmax cn <<<"$(per_cycle "$out/ctl.strace" sendmmsg 1)"
read -r pm p50 pmax pn <<<"$(per_cycle "$out/plant.strace" recvmmsg 0)"
echo "flexarm-ctl: $cm system calls per cycle without split-batch wake-ups (p50 $c50, max $cmax, $cn cycles; budget $CTL_MAX); all: $raw_m (p50 $raw_50, max $raw_max)"
echo "flexarm-plant: $pm system calls per SYNC (p50 $p50, max $pmax, $pn SYNCs; budget $PLANT_MAX)"
printf '{"ctl": {"mean": %s, "p50": %s, "max": %s, "cycles": %s, "budget": %s, "all_mean": %s}, "plant": {"mean": %s, "p50": %s, "max": %s, "syncs": %s, "budget": %s}}\n' \
  "$cm" "$c50" "$cmax" "$cn" "$CTL_MAX" "$raw_m" "$pm" "$p50" "$pmax" "$pn" "$PLANT_MAX" >"$out/syscalls.json"
[ "$cn" -ge 100 ] || { echo "FAIL: only $cn flexarm-ctl cycles counted" >&2; fail=1; }
[ "$pn" -ge 100 ] || { echo "FAIL: only $pn flexarm-plant SYNCs counted" >&2; fail=1; }
awk -v a="$cm" -v b="$CTL_MAX" 'BEGIN { exit !(a <= b) }' || { echo "FAIL: flexarm-ctl $cm > $CTL_MAX system calls per cycle" >&2; fail=1; }
awk -v a="$pm" -v b="$PLANT_MAX" 'BEGIN { exit !(a <= b) }' || { echo "FAIL: flexarm-plant $pm > $PLANT_MAX system calls per SYNC" >&2; fail=1; }
# The calls of one window, to see what they are.
awk '/ resumed>/ { next } index($0, "sendmmsg(") && index($0, "iov_base=\"\\x80\\x00\\x00\\x00") { m++ } m == 300 { sub(/\(.*/, ""); print "  ctl cycle 300:", $0 }' "$out/ctl.strace" | head -12
exit $fail
