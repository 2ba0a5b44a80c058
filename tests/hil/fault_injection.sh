#!/bin/bash
# Fault injection on vcan0: flexarm-ctl (lock-step) against flexarm-plant, one fault per
# run, several runs in one guest boot (run inside tools/with-vcan). docs/hil.md
# "Fault tests on vcan".
#   fault_injection.sh CTL PLANT OUTDIR FAULT...
# FAULT: plant_stop plant_kill ctl_kill flood corrupt_dlc corrupt_rpdo gauge_stale if_down
#        all (= every one, if_down last)
# Each run writes OUTDIR/FAULT/ (ctl's candump.log, timeseries.csv, summary.json, ctl.json,
# ctl_kill: bus.log = candump -L from just before the kill, report.txt); prints one PASS/FAIL line per fault
# with the measured detection time; exit 0 only if every fault passed.
# Env: FLEXARM_FAULT_AT_SYNCS (SYNCs logged by flexarm-ctl before the injection, default
# 700; the poll lags 100-800 cycles in UML, so the fault lands ~1-2 s into the motion), FLEXARM_FAULT_TIMEOUT_MS (--timeout-ms of flexarm-ctl, default 500),
# FLEXARM_FAULT_RPDO_DEADLINE_MS (ctl_kill: RPDO1 deadline written to the drives, 200).
set -u
ctl=$1; plant=$2; top=$3; shift 3
[ $# -gt 0 ] || { echo "usage: $0 CTL PLANT OUTDIR FAULT..." >&2; exit 2; }
IF=vcan0
AT=${FLEXARM_FAULT_AT_SYNCS:-700}
TMO=${FLEXARM_FAULT_TIMEOUT_MS:-500}
DL=${FLEXARM_FAULT_RPDO_DEADLINE_MS:-200}
CTL_ARGS=(fig7 --if "$IF" --mode lockstep --set scenario.hold_s=0.5 --timeout-ms "$TMO")
faults=("$@")
[ "${faults[0]}" = all ] && faults=(plant_stop plant_kill ctl_kill gauge_stale corrupt_rpdo corrupt_dlc flood if_down)
mkdir -p "$top"
overall=0

now() { date +%s.%N; }
# sleep without an exec (each exec costs 0.1-1 s in a loaded UML guest)
mkfifo "$top/.tick.$$" && exec 9<>"$top/.tick.$$" && rm -f "$top/.tick.$$"
nap() { read -r -t "$1" -u 9 _ || true; }
# ms between two epoch-second stamps (b - a)
ms() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", (b - a) * 1000 }'; }
# is a <= x <= b (floats)
within() { awk -v x="$1" -v a="$2" -v b="$3" 'BEGIN { exit !(x >= a && x <= b) }'; }
stamp() { sed -E 's/^\(([0-9.]+)\).*/\1/'; }

fail() { echo "  FAIL: $*" | tee -a "$out/report.txt" >&2; ok=0; }
note() { echo "  $*" | tee -a "$out/report.txt"; }

start_run() {  # start_run [PLANT ARGS...]
  local try
  for try in 1 2; do
    rm -rf "$out"; mkdir -p "$out"; ok=1; cdpid=""
    "$plant" --if "$IF" --mode lockstep -q "$@" >"$out/plant.stdout" 2>"$out/plant.stderr" &
    ppid=$!
    nap 0.3
    "$ctl" "${CTL_ARGS[@]}" --out "$out" >"$out/ctl.stdout" 2>"$out/ctl.stderr" &
    cpid=$!
    # Start-up (32 SDO transfers) must be over before anything is injected. Its SDO
    # timeout is 50 ms of wall clock even in lock-step, which a loaded guest can miss:
    # one retry, reported.
    local lim=$((SECONDS + 60))
    while kill -0 $cpid 2>/dev/null && [ $SECONDS -lt $lim ] && ! grep -q ' 080#' "$out/candump.log" 2>/dev/null; do nap 0.1; done
    kill -0 $cpid 2>/dev/null && return 0
    wait $cpid; rc=$?
    grep -q 'start-up failed' "$out/ctl.stderr" || return 0
    echo "  RETRY: $(grep 'start-up failed' "$out/ctl.stderr")" | tee -a "$top/retries.txt"
    kill -TERM $ppid; wait $ppid
  done
}

# Wait until flexarm-ctl has logged $AT SYNCs (its candump.log is written through an 8 KiB
# buffer: ~25 cycles behind) or it ended.
wait_motion() {
  local n=0 lim=$((SECONDS + 90))
  while [ $SECONDS -lt $lim ]; do
    n=$(grep -c ' 080#' "$out/candump.log" 2>/dev/null)
    [ "${n:-0}" -ge "$AT" ] && return 0
    kill -0 $cpid 2>/dev/null || { fail "flexarm-ctl ended before the injection ($n SYNCs)"; return 1; }
    nap 0.1
  done
  fail "no motion after 90 s ($n SYNCs)"; return 1
}

# Wait for flexarm-ctl (at most $1 s), sets rc.
wait_ctl() {
  local lim=$((SECONDS + $1))
  while kill -0 $cpid 2>/dev/null && [ $SECONDS -lt $lim ]; do nap 0.1; done
  if kill -0 $cpid 2>/dev/null; then
    fail "flexarm-ctl still running $1 s later ($(grep -c ' 080#' "$out/candump.log") SYNCs logged); killed"
    kill -KILL $cpid
  fi
  wait $cpid; rc=$?
  t_end=$(now)
}

# As wait_ctl, but also stop waiting when flexarm-ctl sends no SYNC for 5 s (a hung
# lock-step wait); then SIGTERM it. Sets stalled=1 in that case.
wait_ctl_or_stall() {
  local lim=$((SECONDS + $1)) n m=-1 since=$SECONDS
  stalled=0
  while kill -0 $cpid 2>/dev/null && [ $SECONDS -lt $lim ]; do
    nap 0.5
    n=$(grep -c ' 080#' "$out/candump.log" 2>/dev/null)
    if [ "$n" != "$m" ]; then m=$n; since=$SECONDS
    elif [ $((SECONDS - since)) -ge 5 ]; then
      stalled=1; fail "flexarm-ctl hangs: no SYNC for 5 s after $n SYNCs (still alive); SIGTERM"
      kill -TERM $cpid; break
    fi
  done
  wait_ctl 30
}

end_run() {
  kill -CONT $ppid 2>/dev/null; kill -TERM $ppid 2>/dev/null; wait $ppid; prc=$?
  if [ -n "$cdpid" ]; then nap 0.2; kill -INT "$cdpid" 2>/dev/null; wait "$cdpid" 2>/dev/null; fi
  note "flexarm-ctl exit $rc; $(tail -1 "$out/ctl.stdout" 2>/dev/null)"
  note "$(grep -h 'FAULT\|signal' "$out/ctl.stderr" 2>/dev/null | head -1)"
  note "flexarm-plant exit $prc; $(tail -1 "$out/plant.stdout" 2>/dev/null | cut -c1-160)"
}

expect_rc() { [ "$rc" -eq "$1" ] || fail "flexarm-ctl exit status $rc, expected $1"; }
expect_fault() {  # expect_fault REGEX: stderr FAULT line and ctl.json name the cause
  grep -Eq "FAULT: $1" "$out/ctl.stderr" || fail "stderr does not say 'FAULT: $1'"
  grep -Eq "\"fault\": \"$1" "$out/ctl.json" 2>/dev/null || fail "ctl.json fault is not '$1'"
}

# candump.log of flexarm-ctl: quick stop (0x02) in RPDO2 and zero torque after it, and the
# log ends with them (+ the final NMT pre-operational).
check_safe_state() {
  local log=$out/candump.log first
  [ -s "$log" ] || { fail "no candump.log"; return; }
  first=$(grep -n -E ' 30[123]#0200$' "$log" | head -1 | cut -d: -f1)
  [ -n "$first" ] || { fail "no quick stop (30N#0200) in candump.log"; return; }
  for n in 1 2 3; do
    tail -n +"$first" "$log" | grep -q " 30$n#0200\$" || fail "no quick stop to drive $n"
    tail -n +"$first" "$log" | grep -q " 20$n#0000\$" || fail "no zero torque to drive $n after the fault"
  done
  if tail -n +"$first" "$log" | grep -E ' 20[123]#' | grep -vq '#0000$'; then
    fail "non-zero torque sent after the quick stop"
  fi
  for n in 1 2 3; do
    tail -12 "$log" | grep -q " 20$n#0000\$" || fail "the last lines of candump.log have no zero torque to drive $n"
  done
  [ "${1:-}" = no_nmt ] || tail -1 "$log" | grep -q ' 000#8000$' || fail "candump.log does not end with NMT pre-operational"
}

# timeseries.csv: one row per running cycle, 1 ms apart, as many as summary.json says,
# up to the fault time (when there is one).
check_csv() {
  local csv=$out/timeseries.csv rows cyc ft
  [ -s "$csv" ] && [ -s "$out/summary.json" ] || { fail "timeseries.csv or summary.json missing"; return; }
  rows=$(($(wc -l <"$csv") - 1))
  cyc=$(sed -nE 's/^  "cycles": ([0-9]+),?$/\1/p' "$out/summary.json")
  [ "$rows" = "$cyc" ] || fail "timeseries.csv has $rows rows, summary.json cycles $cyc"
  awk -F, 'NR > 2 && ($1 - p > 0.0010001 || $1 - p < 0.0009999) { print "gap at row " NR ": " p " -> " $1; bad = 1; exit }
           NR > 1 { p = $1 } END { exit bad }' "$csv" >"$out/csv_gap.txt" || fail "timeseries.csv: $(cat "$out/csv_gap.txt")"
  ft=$(sed -nE 's/^  "fault_time_s": ([-0-9.e]+),?$/\1/p' "$out/summary.json")
  last=$(tail -1 "$csv" | cut -d, -f1)
  if [ -n "$ft" ]; then
    within "$ft" "$last" "$(awk -v l="$last" 'BEGIN { print l + 0.0045 }')" ||
      fail "fault at t=$ft s but the CSV ends at t=$last s"
    note "CSV: $rows rows to t=$last s, fault at t=$ft s"
  else
    note "CSV: $rows rows to t=$last s, no fault"
  fi
}

# SYNCs in ctl's candump.log after the last line matching $1 up to the first quick stop.
syncs_to_quickstop() {
  awk -v pat="$1" '$0 ~ pat && !q { n = 0; seen = 1 } / 080#/ && seen && !q { n++ }
                   / 30[123]#0200$/ && !q { q = 1 } END { print (seen && q) ? n : -1 }' "$out/candump.log"
}
# Stamp of the first quick stop in ctl's candump.log.
first_quickstop() { grep -m1 -E ' 30[123]#0200$' "$out/candump.log" | stamp; }

# ---------------------------------------------------------------- the faults
plant_freeze_or_kill() {  # SIGSTOP or SIGKILL the plant: "plant not answering" after --timeout-ms
  start_run
  wait_motion || { wait_ctl 60; end_run; return; }
  t_inj=$(now); kill -"$1" $ppid
  wait_ctl 30
  local tq d
  tq=$(first_quickstop)
  expect_rc 3; expect_fault "plant not answering"; check_safe_state; check_csv
  if [ -n "$tq" ]; then
    d=$(ms "$t_inj" "$tq")
    note "detected: SIG$1 at $t_inj, first quick stop $d ms later (--timeout-ms $TMO + the safe cycle's 50 ms wait)"
    # fault at --timeout-ms after the last frame; its quick stop goes out in the next
    # (safe) cycle, after that cycle's 50 ms wait for feedback that cannot come. Upper
    # bound: UML scheduling under load (measured 550-1053 ms with 500 ms, load 4-5).
    within "$d" $((TMO + 30)) $((TMO + 1500)) || fail "detection $d ms outside [$((TMO + 30)), $((TMO + 1500))] ms"
  fi
  end_run
}

ctl_kill() {  # SIGKILL flexarm-ctl: the drives' RPDO1 deadline -> EMCY 0x8250 + quick stop
  start_run
  wait_motion || { wait_ctl 60; end_run; return; }
  # Independent bus record from here on (a candump running for the whole run drops
  # frames and has stopped recording under UML load): line-buffered, low traffic.
  stdbuf -oL candump -L "$IF" >"$out/bus.log" 2>"$out/candump.stderr" &
  cdpid=$!
  nap 0.3
  local hex n
  hex=$(printf '%02X%02X' $((DL & 255)) $((DL >> 8)))
  for n in 1 2 3; do cansend "$IF" "60$n#2B001405${hex}0000"; done  # 0x1400:05 = DL ms
  nap 0.5
  t_inj=$(now); kill -KILL $cpid; wait $cpid; rc=$?
  nap 1.5
  kill -INT $cdpid; wait $cdpid; cdpid=""
  local b=$out/bus.log
  for n in 1 2 3; do
    grep -q " 58$n#60001405" "$out/candump.log" || fail "drive $n did not acknowledge 0x1400:05 = $DL ms"
    local last_rpdo emcy qs sod
    last_rpdo=$(grep -E " 20$n#" "$b" | tail -1 | stamp)
    emcy=$(grep -m1 -E " 08$n#5082" "$b" | stamp)
    [ -n "$emcy" ] || { fail "no EMCY 0x8250 from drive $n"; continue; }
    # statusword after the EMCY: quick stop active (& 0x6F = 0x07), then switch on disabled (& 0x4F = 0x40)
    qs=""; sod=""
    awk -v e="$emcy" -v id="28$n" '{ t = substr($1, 2, length($1) - 2); split($3, f, "#") }
        f[1] == id && t >= e { print t, f[2] }' "$b" >"$out/status$n.txt"
    while read -r st sw; do
      local v=$((16#${sw:2:2}${sw:0:2}))
      [ -z "$qs" ] && [ $((v & 0x6F)) -eq 7 ] && qs=$st
      [ -n "$qs" ] && [ -z "$sod" ] && [ $((v & 0x4F)) -eq 64 ] && sod=$st
    done <"$out/status$n.txt"
    local d1 d2
    d1=$(ms "$last_rpdo" "$emcy"); d2=$(ms "$t_inj" "$emcy")
    note "drive $n: last RPDO1 -> EMCY 0x8250 $d1 ms (kill -> EMCY $d2 ms; deadline $DL ms);" \
         "quick stop active $([ -n "$qs" ] && echo "$(ms "$emcy" "$qs") ms" || echo never)," \
         "switch on disabled $([ -n "$sod" ] && echo "$(ms "$emcy" "$sod") ms" || echo never) after the EMCY"
    # not before the deadline; late by the plant's wall-clock polling in a loaded guest
    # (measured 207-347 ms for 200 ms at load 4-5)
    within "$d1" "$DL" $((DL + 300)) || fail "drive $n: EMCY $d1 ms after the last RPDO1, bound ($DL, $((DL + 300))] ms"
    [ -n "$qs" ] || fail "drive $n did not report quick stop active"
    [ -n "$sod" ] || fail "drive $n did not reach switch on disabled"
    if grep -E " 08$n#" "$b" | grep -vq '#5082'; then note "drive $n: other EMCYs: $(grep -E " 08$n#" "$b" | grep -v '#5082' | head -2 | tr '\n' ' ')"; fi
  done
  # What SIGKILL costs flexarm-ctl's own log (an ofstream, flushed on every *other* exit
  # path): frames on the bus after its last complete line.
  local lc lost torn
  lc=$(grep -E '^\([0-9.]+\) [a-z0-9]+ [0-9A-F]{3}#' "$out/candump.log" | tail -1 | stamp)
  lost=$(awk -v t="${lc:-0}" '{ s = substr($1, 2, length($1) - 2) } s > t { n++ } END { print n + 0 }' "$b")
  torn=$(tail -c 200 "$out/candump.log" | tail -1)
  note "ctl candump.log after SIGKILL: $(wc -l <"$out/candump.log") lines, last complete at ${lc:-none};" \
       "$lost later frames on the bus (incl. the drives' EMCYs) are only in bus.log; last bytes: '$torn'"
  expect_rc 137
  end_run
}

gauge_stale() {  # the gauge stops sending its TPDO1: "strain gauge data stale", node 4
  start_run --gauge-stall-after 1.05
  wait_ctl_or_stall 120
  if [ $stalled -eq 1 ]; then
    note "KNOWN (flexarm-ctl lock-step): the cycle waits for all four TPDO1 and every frame"
    note "  (heartbeats, statuswords) restarts the --timeout-ms wait, so a stalled gauge is never"
    note "  detected: simulated time stops at the last gauge sample; SIGTERM -> exit $rc"
    check_safe_state; end_run; return
  fi
  expect_rc 3; expect_fault "node 4: strain gauge data stale"; check_safe_state; check_csv
  local k; k=$(syncs_to_quickstop ' 184#')
  note "detected: $k SYNCs (= $k ms simulated) after the last gauge TPDO1 the quick stop goes out (deadline 3 ms)"
  [ "$k" -ge 3 ] && [ "$k" -le 4 ] || fail "gauge stale detected after $k cycles, expected 3-4"
  end_run
}

corrupt_rpdo() {  # RPDO1 with DLC 1 to drive 1: EMCY 0x8210 -> "node 1: EMCY code 0x8210"
  start_run
  wait_motion || { wait_ctl 60; end_run; return; }
  t_inj=$(now); cansend "$IF" 201#00
  wait_ctl 60
  expect_rc 3; expect_fault "node 1: emergency message \\(EMCY\\) code 0x8210"; check_safe_state; check_csv
  local k; k=$(syncs_to_quickstop ' 081#1082')
  note "detected: quick stop $k SYNCs after the EMCY 0x8210 was received (bound: the cycle that receives it, 0-1)"
  [ "$k" -ge 0 ] && [ "$k" -le 1 ] || fail "EMCY detected after $k cycles"
  end_run
}

corrupt_dlc() {  # feedback TPDO1 0x181 with DLC 1 (x10): rejected; the run goes on
  start_run
  wait_motion || { wait_ctl 60; end_run; return; }
  cangen "$IF" -I 181 -L 1 -D 00 -n 10 -g 2  # 10 x 181#00, 2 ms apart
  nap 0.5
  kill -TERM $cpid
  wait_ctl 30
  local seen; seen=$(grep -c ' 181#00$' "$out/candump.log")
  note "10 frames 181#00 sent, $seen received and logged by flexarm-ctl (flexarm-ctl reports no rejected-frame counter)"
  [ "$seen" -eq 10 ] || fail "flexarm-ctl logged $seen of the 10 corrupt frames"
  if [ "$rc" -eq 3 ]; then
    expect_fault "node 1: feedback PDO missing"; note "the corrupt frames made the valid one miss its deadline"
  else
    expect_rc 143; grep -q 'stopped by signal 15' "$out/ctl.stderr" || fail "no 'stopped by signal 15'"
    grep -q '"fault": "stop requested' "$out/ctl.json" ||
      note "KNOWN (flexarm-ctl lock-step): SIGTERM interrupts the ppoll, which counts as a timeout:" \
           "ctl.json/summary.json say $(grep -m1 '"fault"' "$out/ctl.json" | tr -d ' ,') instead of 'stop requested'"
  fi
  check_safe_state; check_csv
  end_run
}

flood() {  # cangen random ids/lengths/data, as fast as it goes, during the run
  start_run
  wait_motion || { wait_ctl 60; end_run; return; }
  t_inj=$(now)
  cangen "$IF" -g 0 -I r -L r -D r -n "${FLEXARM_FAULT_FLOOD_FRAMES:-5000}"
  local t1; t1=$(now)
  note "cangen: ${FLEXARM_FAULT_FLOOD_FRAMES:-5000} random frames in $(ms "$t_inj" "$t1") ms"
  wait_ctl 120
  case $rc in
    0) note "the run completed under the flood";;
    3) note "faulted: $(grep -h FAULT "$out/ctl.stderr")"; check_safe_state;;
    *) fail "flexarm-ctl exit status $rc (expected 0 or a clean fault 3)";;
  esac
  check_csv
  kill -0 $ppid 2>/dev/null || fail "flexarm-plant died under the flood"
  local unk
  unk=$(awk '{ split($3, f, "#"); id = f[1] }
             id !~ /^(000|080|08[1-4]|18[1-4]|20[1-3]|28[1-3]|30[1-3]|58[1-4]|60[1-4]|70[1-4]|77F)$/ { n++ }
             END { print n + 0 }' "$out/candump.log")
  note "flexarm-ctl logged $unk frames with ids outside the protocol (no rejected/unknown counter is reported)"
  end_run
}

if_down() {  # ip link set vcan0 down mid-run: "CAN interface down" within the next cycles
  start_run
  wait_motion || { wait_ctl 60; end_run; return; }
  t_inj=$(now); ip link set "$IF" down
  wait_ctl 30
  expect_rc 3; expect_fault "CAN interface down"
  grep -q "FAULT: .*$IF" "$out/ctl.stderr" || note "NOTE: the FAULT message does not name the interface ($IF)"
  check_csv
  local ft last
  ft=$(sed -nE 's/^  "fault_time_s": ([-0-9.e]+),?$/\1/p' "$out/summary.json")
  last=$(tail -1 "$out/timeseries.csv" | cut -d, -f1)
  note "detected: fault at t=$ft s simulated, $(awk -v a="$last" -v b="$ft" 'BEGIN { printf "%.0f", (b - a) * 1000 }') cycle(s) after the last recorded one; flexarm-ctl exited $(ms "$t_inj" "$t_end") ms after 'ip link set down'"
  ip link set "$IF" up
  end_run
}

for f in "${faults[@]}"; do
  out=$top/$f
  t0=$(now)
  echo "== $f"
  case $f in
    plant_stop) plant_freeze_or_kill STOP;;
    plant_kill) plant_freeze_or_kill KILL;;
    ctl_kill|gauge_stale|corrupt_rpdo|corrupt_dlc|flood|if_down) "$f";;
    *) echo "unknown fault $f" >&2; exit 2;;
  esac
  if [ $ok -eq 1 ]; then r=PASS; else r=FAIL; overall=1; fi
  echo "$r $f ($(ms "$t0" "$(now)") ms)" | tee -a "$out/report.txt"
done
exit $overall
