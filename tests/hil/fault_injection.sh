#!/bin/bash
# Fault injection on vcan0: flexarm-ctl (lock-step) against flexarm-plant, one fault per
# run, several runs in one guest boot (run inside tools/with-vcan). docs/hil.md
# "Fault tests on vcan".
#   fault_injection.sh CTL PLANT SIM OUTDIR FAULT...
# FAULT: one of the case functions below (plant_stop plant_kill plant_kill_traffic ctl_kill
#        gauge_stale second_plant corrupt_rpdo corrupt_dlc nmt_reset nmt_stop foreign_sync
#        flood flood_one_id if_bounce if_down_50ms if_down), or "all" (every one, if_* last).
# SIM (flexarm-sim) computes the reference of the short scenario (flexarm-sim --transport
# canopen, lazily, once per invocation, in OUTDIR/reference) for the cases that compare a
# completed run with it byte for byte.
#
# Runs that must complete use the SHORT scenario (703 SYNCs without a fault; enabling takes
# ~100 of them); runs that a fault must end the same motion with a 30 s hold (LONG). It works in a tmpfs directory (in the qemu guest each exec or open on the 9p root
# costs 0.2-2 s) and is copied to OUTDIR/FAULT/ at its end: flexarm-ctl's candump.log,
# ctl.json, summary.json, timeseries.csv, ctl.stdout/.stderr, plant*.stdout/.stderr,
# bus.log (ctl_kill: candump -L), report.txt. One PASS/FAIL line per fault; exit 0 only if
# every fault passed.
#
# What every fault run asserts (docs/hil.md "Fault tests on vcan"): flexarm-ctl exits 3
# (4 when a drive could not confirm the safe state; ctl.json safe_state_confirmed) within FLEXARM_FAULT_HANG_S (30) s of the injection (else it is killed: FAIL; that is
# the only wall-clock assertion, a hang bound); the FAULT: line and ctl.json "fault" name
# the cause and node; the safe state in its candump.log (quick stop 30N#0200 to every
# drive, zero torque 20N#0000 after it and nothing else, last line NMT pre-operational
# 000#8000); the safe phase as counts: SYNCs after the first quick stop = ctl.json
# safe_cycles - 1, safe_cycles within [fw::kSafeMinCycles, fw::kSafeMaxCycles] = [10, 50];
# the detection count (SYNCs between the injection, as seen in the log, and the first
# quick stop) as the lock-step rule implies it (fw::CycleConfig::lockstep); the CSV ends
# with the cycle before the fault cycle; a surviving plant has no drive that can apply
# torque (NMT operational + operation enabled; second_plant: none in operation enabled).
# Wall-clock detection times are measured and printed as notes only.
#
# Env: FLEXARM_FAULT_AT_SYNCS (SYNCs logged by flexarm-ctl before the injection, default
# 200: enabling ends at SYNC ~101, so the injection lands ~100 ms into the motion; an
# injection by a program (cansend, ip, cangen) lands up to ~60 SYNCs later: its exec),
# FLEXARM_FAULT_TIMEOUT_MS (flexarm-ctl --timeout-ms, default 30000: a live plant in a
# guest on a loaded host was measured silent for up to 5.4 s, a live controller for 6.1 s
# with four guests on two cores), FLEXARM_FAULT_SILENCE_MS (flexarm-plant
# --master-silence-ms, default --timeout-ms + 1000), FLEXARM_FAULT_HANG_S (--timeout-ms + 30 s), FLEXARM_FAULT_CTL_KILL_SILENCE_MS (ctl_kill's --master-silence-ms, 500),
# FLEXARM_FAULT_EMCY_MARGIN_MS (ctl_kill: scheduling margin of the drives' dead-master
# EMCY, default 1000),
# FLEXARM_FAULT_FLOOD_FRAMES (flood, 5000), FLEXARM_FAULT_WORK (tmpfs parent, /dev/shm).
# shellcheck disable=SC2154  # A_* / K_* are set by eval of an awk's output
set -u
[ $# -ge 5 ] || { echo "usage: $0 CTL PLANT SIM OUTDIR FAULT..." >&2; exit 2; }
ctl=$1; plant=$2; sim=$3; top=$4; shift 4
IF=vcan0
AT=${FLEXARM_FAULT_AT_SYNCS:-200}
TMO=${FLEXARM_FAULT_TIMEOUT_MS:-30000}
HANG_S=${FLEXARM_FAULT_HANG_S:-$((TMO / 1000 + 30))}
# flexarm-plant --master-silence-ms: must exceed --timeout-ms, or a cycle waiting for one
# silent node (gauge_stale) outlasts the drives' patience: their dead-master RPDO1 deadline
# (EMCY 0x8250) is then reported instead of the silent node.
SILENCE_MS=${FLEXARM_FAULT_SILENCE_MS:-$((TMO + 1000))}
EMCY_MARGIN_MS=${FLEXARM_FAULT_EMCY_MARGIN_MS:-1000}
KILL_SILENCE_MS=${FLEXARM_FAULT_CTL_KILL_SILENCE_MS:-500}
SAFE_MIN=10  # fw::kSafeMinCycles
SAFE_MAX=50  # fw::kSafeMaxCycles
SHORT=(fig7-com --set scenario.duration_s=0.6 --set scenario.hold_s=0 --set scenario.path_length_m=0.005)
# Runs that a fault must end: the same motion, then 30 s of hold, so that an injection by a
# program whose exec takes seconds (measured up to ~20 s under stress-ng) still lands
# inside the run; a fault that is not detected ends at the hang bound.
LONG=(fig7-com --set scenario.duration_s=0.6 --set scenario.hold_s=30 --set scenario.path_length_m=0.005)
CTL_COMMON=(--if "$IF" --mode lockstep --timeout-ms "$TMO")
ALL=(plant_stop plant_kill plant_kill_traffic ctl_kill gauge_stale second_plant corrupt_rpdo
     corrupt_dlc nmt_reset nmt_stop foreign_sync flood flood_one_id if_bounce if_down_50ms if_down)
faults=("$@")
[ "${faults[0]}" = all ] && faults=("${ALL[@]}")
for f in "${faults[@]}"; do
  [[ " ${ALL[*]} " == *" $f "* ]] || { echo "unknown fault $f (known: ${ALL[*]})" >&2; exit 2; }
done

work=${FLEXARM_FAULT_WORK:-/dev/shm}
[ -d "$work" ] && [ -w "$work" ] || work=$top
work=$work/flexarm-faults.$$
dirs=()
for f in "${faults[@]}"; do dirs+=("$work/$f"); done
rm -rf "${faults[@]/#/$top/}" "$top/reference" "$top/reference.log" && mkdir -p "$top" "${dirs[@]}" || exit 1
overall=0

# ---------------------------------------------------------------- processes
# Every background process is registered in BG (pid -> name) until it has been waited
# for: a signal only goes to a registered pid (errors silenced: it may just have exited),
# a pid is waited for once (reap), and the EXIT trap kills and reaps what is left, and
# brings vcan0 up again. (bash may reap an exited child before we signal it; its pid is
# then free but not reused before pid_max wraps, so the silenced kill hits nothing.)
declare -A BG=()
bg() {  # bg NAME OUT ERR CMD...: start CMD in the background; REPLY = its pid
  local name=$1 o=$2 e=$3
  shift 3
  "$@" >"$o" 2>"$e" </dev/null &
  REPLY=$!
  BG[$REPLY]=$name
}
sig() { [ -n "${BG[$2]:-}" ] && kill -"$1" "$2" 2>/dev/null; return 0; }  # sig SIG PID
# alive PID: running (not a zombie: kill -0 succeeds on an exited child that bash has not
# reaped yet, which under load lasted until the next wait, i.e. a false "hang")
alive() {
  [ -n "${BG[$1]:-}" ] || return 1
  local st
  if [ -r "/proc/$1/stat" ]; then
    # The child may exit and be reaped by bash between the test and the open: the open's
    # error is the redirection's, so it is silenced around the whole command (a
    # "2>/dev/null" after "<file" comes too late); a vanished /proc entry = exited.
    { read -r st <"/proc/$1/stat"; } 2>/dev/null || return 1
    st=${st##*) }; st=${st%% *}
    [ "$st" != Z ] && [ "$st" != X ]
  else
    kill -0 "$1" 2>/dev/null
  fi
}
reap() {  # reap PID: wait for it (once); REPLY = its exit status
  REPLY=
  [ -n "${BG[$1]:-}" ] || return 0
  wait "$1" 2>/dev/null
  REPLY=$?
  unset "BG[$1]"
}
cleanup() {
  local p
  for p in "${!BG[@]}"; do kill -KILL "$p" 2>/dev/null; done
  for p in "${!BG[@]}"; do wait "$p" 2>/dev/null; done
  BG=()
  if_state
  [ "$REPLY" = up ] || ip link set "$IF" up 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
trap 'echo "fault_injection.sh: interrupted" >&2; exit 130' INT TERM

# ---------------------------------------------------------------- builtins only
# sleep without an exec
mkfifo "$work/.tick" && exec 9<>"$work/.tick" && rm -f "$work/.tick"
nap() { read -r -t "$1" -u 9 _ || true; }
now_us() { REPLY=${EPOCHREALTIME/./}; }   # CLOCK_REALTIME in us, as candump's stamps
ms_of() {  # ms_of US: REPLY = US / 1000 with one decimal
  local d=$1 s=
  [ "$d" -lt 0 ] && { s=-; d=$((-d)); }
  printf -v REPLY '%s%d.%d' "$s" $((d / 1000)) $((d % 1000 / 100))
}
json_get() {  # json_get FILE KEY: REPLY = value of the top-level "KEY" (quotes stripped)
  REPLY=
  local l re="^  \"$2\": (.*)$"
  [ -f "$1" ] || return 1
  while IFS= read -r l; do
    if [[ $l =~ $re ]]; then
      REPLY=${BASH_REMATCH[1]%,}; REPLY=${REPLY#\"}; REPLY=${REPLY%\"}
      return 0
    fi
  done <"$1"
  return 1
}
grep_line() {  # grep_line FILE REGEX: REPLY = first line matching (bash regex)
  REPLY=
  local l
  [ -f "$1" ] || return 1
  while IFS= read -r l; do [[ $l =~ $2 ]] && { REPLY=$l; return 0; }; done <"$1"
  return 1
}
last_line() {  # last_line FILE: REPLY = its last line
  REPLY=
  local l
  [ -f "$1" ] || return 1
  while IFS= read -r l || [ -n "$l" ]; do REPLY=$l; done <"$1"
}
if_state() {  # REPLY = up | down (of $IF)
  local s=down
  read -r s <"/sys/class/net/$IF/operstate" 2>/dev/null
  [ "$s" = down ] && REPLY=down || REPLY=up
}
sysfs_stat() { REPLY=0; read -r REPLY <"/sys/class/net/$IF/statistics/$1" 2>/dev/null; }

# (builtins: an exec costs 0.2-2 s in the guest)
fail() { echo "  FAIL: $*" >>"$run/report.txt"; echo "  FAIL: $*" >&2; ok=0; }
note() { echo "  $*" >>"$run/report.txt"; echo "  $*"; }

# Follow flexarm-ctl's candump.log (flushed at every send) with builtins: nsync = SYNC
# lines so far.
follow_reset() { [ "${fl_open:-0}" -eq 1 ] && exec 7<&-; fl_open=0; nsync=0; fl_part=; }
follow() {
  local l
  if [ "$fl_open" -eq 0 ]; then
    [ -e "$run/candump.log" ] || return 0
    exec 7<"$run/candump.log"; fl_open=1
  fi
  while IFS= read -r -u 7 l; do
    l=$fl_part$l; fl_part=
    [[ $l == *" 080#"* ]] && nsync=$((nsync + 1))
  done
  fl_part+=$l
}

# ---------------------------------------------------------------- a run
# start_plant NAME [ARGS...]: flexarm-plant (lock-step) ready on the bus (the launcher's
# readiness test, tools/hil-launch.sh: its start-up line, written after the boot-ups).
# REPLY = pid.
. "$(dirname "$0")/../../tools/hil-launch.sh"
start_plant() {
  local name=$1 pid
  shift
  : >"$run/$name.stderr"
  local silence=(--master-silence-ms "$SILENCE_MS")
  [[ " $* " == *" --master-silence-ms "* ]] && silence=()
  bg "$name" "$run/$name.stdout" "$run/$name.stderr" "$plant" --if "$IF" --mode lockstep "${silence[@]}" "$@"
  pid=$REPLY
  if ! hil_wait_plant_ready "$pid" "$run/$name.stderr" 90; then
    local why=$REPLY
    if alive "$pid"; then sig KILL "$pid"; fi
    reap "$pid"
    fail "$name (exit $REPLY): $why"
    return 1
  fi
  REPLY=$pid
}

# start_run [PLANT ARGS...]: plant, then flexarm-ctl (scenario LONG, or SHORT after
# short_run); returns once flexarm-ctl has sent its
# first SYNC (start-up done: lock-step start-up does not depend on the wall clock, so a
# failure is a FAIL, never retried). Sets ppid cpid.
new_run() {
  ok=1; cpid=; ppid=; rc=; prc=; t_inj=; t_done=; t_exit=; SCEN=("${LONG[@]}")
  unset "${!A_@}" "${!K_@}"
  follow_reset
}
short_run() { SHORT_RUN=1; }
start_run() {
  new_run
  [ "${SHORT_RUN:-0}" = 1 ] && SCEN=("${SHORT[@]}")
  SHORT_RUN=0
  start_plant plant "$@" || return 1
  ppid=$REPLY
  bg ctl "$run/ctl.stdout" "$run/ctl.stderr" "$ctl" "${SCEN[@]}" "${CTL_COMMON[@]}" --out "$run"
  cpid=$REPLY
  local lim=$((SECONDS + 120))
  while follow; [ $nsync -eq 0 ]; do
    if ! alive "$cpid"; then
      reap "$cpid"; rc=$REPLY
      grep_line "$run/ctl.stderr" 'start-up failed|error'
      fail "flexarm-ctl exited $rc before its first SYNC: $REPLY"
      return 1
    fi
    [ $SECONDS -lt $lim ] || { fail "flexarm-ctl: no SYNC 120 s after its start"; return 1; }
    nap 0.05
  done
}

# wait_syncs N: until flexarm-ctl has logged N SYNCs (it must still be running).
wait_syncs() {
  local lim=$((SECONDS + 300))
  while follow; [ $nsync -lt "$1" ]; do
    if ! alive "$cpid"; then
      follow; [ $nsync -ge "$1" ] && return 0
      reap "$cpid"; rc=$REPLY
      fail "flexarm-ctl exited $rc after $nsync SYNCs, before the injection at SYNC $1" \
           "(no fault was injected yet: a guest stall longer than --timeout-ms / --master-silence-ms? see the latency max below)"
      return 1
    fi
    [ $SECONDS -lt $lim ] || { fail "only $nsync SYNCs after 300 s"; return 1; }
    nap 0.02
  done
}

# wait_ctl [LIMIT_S]: flexarm-ctl must exit within LIMIT_S (default HANG_S) s; else it is
# killed and the run fails (the hang bound). Sets rc, t_exit.
wait_ctl() {
  local lim=$((SECONDS + ${1:-$HANG_S}))
  while alive "$cpid" && [ $SECONDS -lt $lim ]; do nap 0.02; done
  now_us; t_exit=$REPLY
  if alive "$cpid"; then
    follow
    fail "flexarm-ctl still running ${1:-$HANG_S} s after the injection ($nsync SYNCs logged): hang; SIGKILL"
    sig KILL "$cpid"
  fi
  reap "$cpid"; rc=$REPLY
}

# end_run [strict]: stop the plant(s) (SIGCONT first: plant_stop) and read their final
# status line ("drives 1 <nmt>/<cia402 state>; ..."). A surviving plant must have no drive
# that can apply torque: "operational/operation enabled" (a drive applies its target only
# in NMT operational + operation enabled, docs/hil.md "Node behaviour"); strict: no drive
# in "operation enabled" at all. A drive in operation enabled outside NMT operational is
# noted (it would apply its last target again after an NMT start).
end_run() {
  local p name mode=${1:-torque}
  [ -n "$cpid" ] && alive "$cpid" && { sig KILL "$cpid"; reap "$cpid"; rc=$REPLY; }
  note "flexarm-ctl exit ${rc:-?}; $(last_line "$run/ctl.stdout"; echo "$REPLY")"
  grep_line "$run/ctl.stderr" 'FAULT|signal|start-up failed' && note "$REPLY"
  for p in "${!BG[@]}"; do
    name=${BG[$p]}
    [[ $name == plant* ]] || continue
    sig CONT "$p"
  done
  # the drives' quick-stop reaction (10 ms) completes on node time; after 1 s without a
  # master frame node time follows the wall clock
  nap 1.2
  for p in "${!BG[@]}"; do
    name=${BG[$p]}
    [[ $name == plant* ]] || continue
    sig TERM "$p"; reap "$p"; prc=$REPLY
    last_line "$run/$name.stdout"
    note "$name exit $prc; ${REPLY##*drives }"
    [ "$prc" = 0 ] || fail "$name exit status $prc"
    if [[ $REPLY =~ [0-9]\ operational/operation\ enabled ]]; then
      fail "$name left a drive able to apply torque (operational/operation enabled): ${REPLY##*drives }"
    elif [[ $REPLY == *"operation enabled"* ]]; then
      if [ "$mode" = strict ]; then fail "$name left a drive in operation enabled: ${REPLY##*drives }"
      else note "NOTE: $name has a drive in operation enabled outside NMT operational (torque 0; its last target applies again after an NMT start)"; fi
    fi
  done
  for p in "${!BG[@]}"; do sig INT "$p"; reap "$p"; done  # candump, cangen
}

expect_rc() { [ "$rc" = "$1" ] || fail "flexarm-ctl exit status $rc, expected $1"; }
# expect_fault_rc 3|4|any: a fault exits 3 when every drive confirmed the safe state, 4 when
# one did not (a dead plant, a drive in NMT stopped or reset: no statusword comes, so 4 is
# asserted there); ctl.json safe_state_confirmed and the "safe state ..." line of stderr
# must say the same. Living drives: any (their statusword may miss the safe phase's 20 ms
# waits in a loaded guest; sim.SafeState.* asserts the confirmation deterministically).
expect_fault_rc() {
  json_get "$run/ctl.json" safe_state_confirmed; local c=$REPLY
  case $rc in
    3) [ "$c" = true ] || fail "exit 3 but ctl.json safe_state_confirmed is '$c'";;
    4) [ "$c" = false ] || fail "exit 4 but ctl.json safe_state_confirmed is '$c'";;
    *) fail "flexarm-ctl exit status $rc, expected ${1/any/3 or 4}"; return;;
  esac
  [ "$1" = any ] || [ "$rc" = "$1" ] || fail "flexarm-ctl exit status $rc, expected $1"
  if grep_line "$run/ctl.stderr" "flexarm-ctl: safe state "; then note "${REPLY#flexarm-ctl: }"
  else fail "stderr has no 'safe state ...' line"; fi
}
expect_fault() {  # expect_fault REGEX: the FAULT: line and ctl.json name the cause
  local re="FAULT: $1"
  grep_line "$run/ctl.stderr" "$re" || fail "stderr has no 'FAULT: $1'"
  json_get "$run/ctl.json" fault
  [[ $REPLY =~ ^$1 ]] || fail "ctl.json fault is '$REPLY', expected '$1'"
}

# analyze [MARK_ERE] [T_US]: one awk over flexarm-ctl's candump.log (+ timeseries.csv).
# SYNCs are flexarm-ctl's own (counter 1..240 in sequence; a foreign SYNC is the one out
# of sequence). Sets A_* (see the END block): own SYNC counts at the first quick stop, at
# the mark (first line whose id#data matches MARK_ERE; "foreign" = the first foreign
# SYNC), at the last node frame and the last 0x184 before the quick stop, SYNCs after the
# quick stop and after T_US, the safe-state checks, the CSV shape.
analyze() {
  local out csv=() v
  for v in syncs foreign qs_line qs_at qs_us after_qs mark_line mark_at last_node_at last184_at \
           after_t nonzero_after_qs fc_nodes csv_rows csv_gap; do printf -v "A_$v" 0; done
  A_qs_drives=; A_zero_drives=; A_last12_zero=; A_last=none; A_fc_tpdo=; A_csv_last=none
  [ -f "$run/timeseries.csv" ] && csv=("$run/timeseries.csv")
  # SYNC_TOL: how far ahead of the expected counter an own SYNC may be (1: in sequence).
  # The link cases set it: SYNCs the port refused while vcan0 was down are not on the bus.
  out=$(awk -v logf="$run/candump.log" -v mark="${1:-}" -v t_us="${2:-0}" -v tol="${SYNC_TOL:-1}" '
    function us(s) { gsub(/[()]/, "", s); sub(/\./, "", s); return s + 0 }
    BEGIN { for (i = 0; i < 256; i++) H[sprintf("%02X", i)] = i; nown = 0; qs = 0 }
    FILENAME == logf {
      n++; split($3, f, "#"); id = f[1]; d = f[2]; fr = id "#" d
      L[n % 12] = fr; last = fr
      if (id == "080") {
        if (nown == 0 || (H[d] - expct + 240) % 240 < tol) { own = 1; nown++; expct = H[d] % 240 + 1 }
        else { own = 0; foreign++; if (mark == "foreign" && !mk) { mk = n; mk_at = nown } }
        if (own && qs) sq++
        if (own && !qs) { fc_nodes = 0; fc_tp = "" }
        if (own && !qs && t_us > 0 && us($1) > t_us) aft++
      }
      if (mark != "" && mark != "foreign" && !mk && fr ~ mark) { mk = n; mk_at = nown }
      if (!qs && id ~ /^(08|18|28|58|70)[1-4]$/) { last_node_at = nown; fc_nodes++ }
      if (!qs && id ~ /^18[1-4]$/) fc_tp = fc_tp substr(id, 3, 1)
      if (!qs && id == "184") last184_at = nown
      if (id ~ /^30[123]$/ && d == "0200") {
        if (!qs) { qs = n; qs_at = nown; qs_us = us($1) }
        qsd[substr(id, 3, 1)] = 1
      }
      if (qs && id ~ /^20[123]$/) { if (d == "0000") zt[substr(id, 3, 1)] = 1; else nz++ }
      next
    }
    FNR > 1 {  # timeseries.csv (header skipped)
      split($0, c, ","); rows++
      if (rows > 1 && (c[1] - p > 0.0010001 || c[1] - p < 0.0009999) && !gap) gap = rows
      p = c[1]
    }
    END {
      for (i = 1; i <= 3; i++) { q = q (i in qsd ? i : ""); z = z (i in zt ? i : "") }
      for (k in L) if (L[k] ~ /^20[123]#0000$/) lz[substr(L[k], 3, 1)] = 1
      for (i = 1; i <= 3; i++) l12 = l12 (i in lz ? i : "")
      printf "A_syncs=%d A_foreign=%d A_qs_line=%d A_qs_at=%d A_qs_us=%.0f A_after_qs=%d\n", nown, foreign, qs, qs_at, qs_us, sq
      printf "A_mark_line=%d A_mark_at=%d A_last_node_at=%d A_last184_at=%d A_after_t=%d\n", mk, mk_at, last_node_at, last184_at, aft
      printf "A_qs_drives=%s A_zero_drives=%s A_last12_zero=%s A_nonzero_after_qs=%d A_last=%s\n", q, z, l12, nz, last
      printf "A_fc_nodes=%d A_fc_tpdo=%s\n", fc_nodes, fc_tp
      printf "A_csv_rows=%d A_csv_gap=%d A_csv_last=%s\n", rows, gap, (rows ? p : "none")
    }' "$run/candump.log" "${csv[@]}" 2>/dev/null)
  eval "$out"
}

# check_safe: the safe state and the safe phase in flexarm-ctl's candump.log, as counts.
check_safe() {
  [ -s "$run/candump.log" ] || { fail "no candump.log"; return; }
  [ "$A_qs_line" -gt 0 ] || { fail "no quick stop (30N#0200) in candump.log"; return; }
  [ "$A_qs_drives" = 123 ] || fail "quick stop only to drives '$A_qs_drives'"
  [ "$A_zero_drives" = 123 ] || fail "zero torque after the quick stop only to drives '$A_zero_drives'"
  [ "$A_nonzero_after_qs" -eq 0 ] || fail "$A_nonzero_after_qs non-zero torque frames after the quick stop"
  [ "$A_last12_zero" = 123 ] || fail "the last 12 lines have zero torque only for drives '$A_last12_zero'"
  [ "$A_last" = "000#8000" ] || fail "candump.log ends with $A_last, not NMT pre-operational 000#8000"
  json_get "$run/ctl.json" safe_cycles; local sc=$REPLY
  note "safe phase: $sc cycles (ctl.json safe_cycles), $A_after_qs SYNCs after the first quick stop (bound: <= $SAFE_MAX)"
  [ "$A_after_qs" -le "$SAFE_MAX" ] || fail "$A_after_qs SYNCs after the first quick stop > $SAFE_MAX"
  if [ "${SYNC_TOL:-1}" -gt 1 ]; then  # link cases: refused SYNCs are not in the log
    [ "$A_after_qs" -le $((sc - 1)) ] || fail "$A_after_qs SYNCs after the first quick stop, ctl.json safe_cycles $sc (expected <= safe_cycles - 1)"
  else
    [ "$A_after_qs" -eq $((sc - 1)) ] || fail "$A_after_qs SYNCs after the first quick stop, ctl.json safe_cycles $sc (expected safe_cycles - 1)"
  fi
  [ "$sc" -ge "$SAFE_MIN" ] && [ "$sc" -le "$SAFE_MAX" ] || fail "safe_cycles $sc outside [$SAFE_MIN, $SAFE_MAX]"
}

# check_csv: one row per running cycle, 1 ms apart, as many as summary.json says; with a
# fault, the last row is the cycle before the fault cycle (the fault cycle runs no law).
check_csv() {
  json_get "$run/summary.json" cycles; local cyc=$REPLY
  [ "$A_csv_rows" -gt 0 ] || { fail "no timeseries.csv rows"; return; }
  [ "$A_csv_rows" = "$cyc" ] || fail "timeseries.csv has $A_csv_rows rows, summary.json cycles $cyc"
  [ "$A_csv_gap" -eq 0 ] || fail "timeseries.csv: step != 1 ms at line $A_csv_gap"
  json_get "$run/summary.json" fault_time_s; local ft=$REPLY
  if [ -n "$ft" ] && [ "$ft" != null ]; then
    local ft_us last_us
    printf -v ft_us '%.0f' "${ft}e6"; printf -v last_us '%.0f' "${A_csv_last}e6"
    note "CSV: $A_csv_rows rows to t=$A_csv_last s, fault at t=$ft s"
    [ $((ft_us - last_us)) -eq 1000 ] || fail "fault at t=$ft s, the CSV ends at t=$A_csv_last s (expected the cycle before)"
  else
    note "CSV: $A_csv_rows rows to t=$A_csv_last s, no fault"
  fi
}

# detection NAME GOT EXPECTED: the detection count (SYNCs) as the rule implies it.
detection() {
  note "detection: $2 SYNC(s) from $1 to the first quick stop (rule: $3)"
  [ "$2" = "$3" ] || fail "detection $2 SYNCs from $1 to the first quick stop, expected $3"
}
# injected WHAT: the injection is in flexarm-ctl's log (it landed inside the run)
injected() {
  [ "$A_mark_line" -gt 0 ] && return 0
  fail "$1 never reached flexarm-ctl during its run (the injecting program's exec outlasted the run?)"
  return 1
}
# wall-clock notes: injection -> first quick stop -> exit
wall_notes() {
  local s=
  if [ -n "$t_inj" ]; then
    [ "${A_qs_us:-0}" -gt 0 ] && { ms_of $((A_qs_us - t_inj)); s="injection -> first quick stop $REPLY ms, "; }
    ms_of $((t_exit - t_inj)); s+="injection -> flexarm-ctl exit $REPLY ms"
  fi
  [ "${A_qs_us:-0}" -gt 0 ] && { ms_of $((t_exit - A_qs_us)); s+=", first quick stop -> exit $REPLY ms"; }
  note "wall clock (measured, not asserted; hang bound $HANG_S s): $s"
}

# the reference of the short scenario (flexarm-sim, same guest), once
reference() {
  [ -s "$top/reference/timeseries.csv" ] && return 0
  local t0; now_us; t0=$REPLY
  "$sim" "${SHORT[@]}" --transport canopen --out "$top/reference" >"$top/reference.log" 2>&1 ||
    { fail "flexarm-sim reference failed: $(tail -3 "$top/reference.log")"; return 1; }
  now_us; ms_of $((REPLY - t0))
  note "reference: flexarm-sim ${SHORT[*]} --transport canopen --out $top/reference ($REPLY ms)"
}
expect_identical() {
  reference || return
  if cmp -s "$top/reference/timeseries.csv" "$run/timeseries.csv"; then
    note "timeseries.csv byte-identical to the flexarm-sim reference"
  else
    fail "timeseries.csv differs from the flexarm-sim reference ($top/reference/timeseries.csv)"
  fi
}

# wait_cangen PID RATE: until vcan0 carries RATE frames/s more than before cangen (its exec
# takes seconds in the guest); the baseline is measured first by the caller's bg start.
wait_cangen() {
  local a r lim=$((SECONDS + 60))
  while alive "$1" && [ $SECONDS -lt $lim ]; do
    sysfs_stat tx_packets; a=$REPLY; nap 0.25; sysfs_stat tx_packets
    r=$(((REPLY - a) * 4))
    [ $r -gt $((tx_rate0 + $2)) ] && { note "vcan0: $r frames/s with cangen, $tx_rate0 before"; return 0; }
  done
  alive "$1" || { last_line "$run/cangen.stderr"; fail "cangen exited: $REPLY"; return 1; }
  fail "cangen not sending after 60 s"
}
# tx_rate: tx_rate0 = vcan0 frames/s over 0.5 s (the run's own traffic)
tx_rate() { local a; sysfs_stat tx_packets; a=$REPLY; nap 0.5; sysfs_stat tx_packets; tx_rate0=$(((REPLY - a) * 2)); }

# ---------------------------------------------------------------- the faults
# plant_stop / plant_kill: SIGSTOP / SIGKILL the plant. Reaction: the cycle whose SYNC gets
# no frame from any node ends at --timeout-ms: "plant not answering", quick stop in that
# cycle (1 SYNC after the last node frame); the safe phase ends after kSafeMinCycles
# (no node frame: nothing can confirm).
plant_silent() {  # plant_silent SIG [traffic]
  start_run && wait_syncs "$AT" || { end_run; return; }
  local cg=
  if [ "${2:-}" = traffic ]; then
    tx_rate
    # unrelated traffic (1 frame/ms on 0x7E0, filtered out by flexarm-ctl's kernel filters)
    bg cangen "$run/cangen.stdout" "$run/cangen.stderr" cangen "$IF" -I 7E0 -g 1
    cg=$REPLY
    wait_cangen "$cg" 200
    follow; note "cangen -I 7E0 -g 1 running (SYNC $nsync)"
  fi
  now_us; t_inj=$REPLY
  sig "$1" "$ppid"
  [ "$1" = KILL ] && reap "$ppid"
  wait_ctl
  local tx1=; [ -n "$cg" ] && { sysfs_stat tx_packets; tx1=$REPLY; sig INT "$cg"; reap "$cg"; }
  analyze
  [ -n "$tx1" ] && note "vcan0 tx_packets $tx1 at flexarm-ctl's exit (cangen's 0x7E0 frames included)"
  expect_fault_rc 4  # the plant is gone: no drive can confirm
  if [ "$A_fc_nodes" -eq 0 ]; then
    note "SIG$1 to the plant after its complete answer to SYNC $A_last_node_at"
    expect_fault "plant not answering"
    detection "the plant's last frame" $((A_qs_at - A_last_node_at)) 1
  else
    # the signal landed inside the plant's answer to the fault cycle's SYNC (node frames
    # but not all four TPDO1): by the rule the first node without its TPDO1 is named
    local i m=4
    for i in 3 2 1; do [[ $A_fc_tpdo == *$i* ]] || m=$i; done
    note "SIG$1 to the plant inside its answer to SYNC $A_qs_at: $A_fc_nodes node frame(s), TPDO1 of nodes '$A_fc_tpdo'"
    if [ $m -eq 4 ]; then expect_fault "node 4: strain gauge data stale"
    else expect_fault "node $m: feedback PDO missing past its deadline"; fi
    detection "the plant's last frame" $((A_qs_at - A_last_node_at)) 0
  fi
  check_safe; check_csv
  json_get "$run/ctl.json" safe_cycles
  [ "$REPLY" = "$SAFE_MIN" ] || fail "safe_cycles $REPLY, expected $SAFE_MIN (no node frame in the fault cycle)"
  wall_notes
  end_run
}
plant_stop() { plant_silent STOP; }
plant_kill() { plant_silent KILL; }
# plant_kill_traffic: the same with unrelated traffic on the bus: still "plant not
# answering" in the cycle after the last node frame (not a PDO-missing seconds later).
plant_kill_traffic() { plant_silent KILL traffic; }

# ctl_kill: SIGKILL flexarm-ctl. Reaction (plant, default CiA deadlines, lock-step node
# time): --master-silence-ms 500 of wall clock after the last master frame node time follows
# the wall clock; 3 ms later every drive's RPDO1 deadline (0x1400:05) expires: EMCY 0x8250,
# then (0x6007 = 3) quick stop active, switch on disabled after the 10 ms reaction.
# Bound: EMCY within (500, 500 + EMCY_MARGIN] ms after the last RPDO1 in the candump -L log.
# (A guest stall of more than 500 ms before the kill makes the drives see a dead master
# too: EMCY 0x8130/0x8250 while flexarm-ctl is alive, which it reports as a fault.)
ctl_kill() {
  start_run --master-silence-ms "$KILL_SILENCE_MS" && wait_syncs "$AT" || { end_run; return; }
  bg candump "$run/bus.log" "$run/candump.stderr" stdbuf -oL candump -L "$IF"
  local cd=$REPLY lim=$((SECONDS + 60))
  # The bound is measured from each drive's last RPDO1 in bus.log: kill only once candump
  # has recorded one of every drive (a plant frame alone is not enough: under load the
  # kill could come before the next command batch, leaving no RPDO1 to measure from).
  rpdo1_seen() { grep -q ' 201#' "$run/bus.log" && grep -q ' 202#' "$run/bus.log" && grep -q ' 203#' "$run/bus.log"; }
  while ! rpdo1_seen 2>/dev/null && alive "$cd" && alive "$cpid" && [ $SECONDS -lt $lim ]; do nap 0.02; done
  rpdo1_seen 2>/dev/null || { fail "candump -L recorded no RPDO1 of every drive before the kill"; end_run; return; }
  now_us; t_inj=$REPLY
  sig KILL "$cpid"; reap "$cpid"; rc=$REPLY; now_us; t_exit=$REPLY
  # every drive: EMCY 0x8250 and switch on disabled (statusword & 0x4F = 0x40) in bus.log
  local l n=0 lim2=$((SECONDS + 20))
  exec 6<"$run/bus.log"
  while [ $n -lt 3 ] && [ $SECONDS -lt $lim2 ]; do
    while IFS= read -r -u 6 l; do [[ $l =~ \ 08[123]#5082 ]] && n=$((n + 1)); done
    nap 0.05
  done
  exec 6<&-
  nap 0.5
  sig INT "$cd"; reap "$cd"
  expect_rc 137
  local out i
  for i in 1 2 3; do printf -v "K_emcy$i" %s -1.0; printf -v "K_qs$i" %s -1.0; printf -v "K_sod$i" %s -1.0; printf -v "K_other$i" %s ''; done
  out=$(awk '
    function us(s) { gsub(/[()]/, "", s); sub(/\./, "", s); return s + 0 }
    BEGIN { for (i = 0; i < 256; i++) H[sprintf("%02X", i)] = i }
    { split($3, f, "#"); id = f[1]; d = f[2]; t = us($1); dn = substr(id, 3, 1) }
    id ~ /^20[123]$/ && !(dn in em) { last[dn] = t }
    id ~ /^08[123]$/ && substr(d, 1, 4) == "5082" && !(dn in em) { em[dn] = t }
    id ~ /^08[123]$/ && substr(d, 1, 4) != "5082" { other[dn] = other[dn] " " d }
    id ~ /^28[123]$/ && (dn in em) {
      v = 256 * H[substr(d, 3, 2)] + H[substr(d, 1, 2)]  # statusword, little endian
      low = v % 16; b5 = int(v / 32) % 2; b6 = int(v / 64) % 2
      if (!(dn in qs) && low + 32 * b5 + 64 * b6 == 7) qs[dn] = t           # & 0x6F = 0x07
      if ((dn in qs) && !(dn in sod) && low + 64 * b6 == 64) sod[dn] = t    # & 0x4F = 0x40
    }
    END {
      for (i = 1; i <= 3; i++) {
        e = (i in em) ? (em[i] - last[i]) / 1000 : -1
        printf "K_emcy%d=%.1f K_qs%d=%.1f K_sod%d=%.1f K_other%d=\"%s\"\n", i, e, i, (i in qs) ? (qs[i] - em[i]) / 1000 : -1,
               i, (i in sod) ? (sod[i] - em[i]) / 1000 : -1, i, other[i]
      }
    }' "$run/bus.log")
  eval "$out"
  local i e q s o
  for i in 1 2 3; do
    e=K_emcy$i; q=K_qs$i; s=K_sod$i; o=K_other$i
    note "drive $i: last RPDO1 -> EMCY 0x8250 ${!e} ms (master silence $KILL_SILENCE_MS ms + 3 ms RPDO1 deadline);" \
         "quick stop active ${!q} ms, switch on disabled ${!s} ms after the EMCY${!o:+; other EMCYs:${!o}}"
    if [ "${!e}" = -1.0 ]; then fail "no EMCY 0x8250 from drive $i after its last RPDO1"; continue; fi
    [ "${!e%.*}" -ge "$KILL_SILENCE_MS" ] && [ "${!e%.*}" -lt $((KILL_SILENCE_MS + EMCY_MARGIN_MS)) ] ||
      fail "drive $i: EMCY ${!e} ms after the last RPDO1, bound ($KILL_SILENCE_MS, $((KILL_SILENCE_MS + EMCY_MARGIN_MS))] ms"
    [ "${!e}" != "$KILL_SILENCE_MS.0" ] || fail "drive $i: EMCY exactly at the silence bound (expected later)"
    [ "${!q}" != -1.0 ] || fail "drive $i did not report quick stop active after the EMCY"
    [ "${!s}" != -1.0 ] || fail "drive $i did not reach switch on disabled after quick stop active"
  done
  ms_of $((t_exit - t_inj))
  note "flexarm-ctl SIGKILLed after SYNC $nsync (exit $rc after $REPLY ms)"
  end_run
}

# gauge_stale: flexarm-plant --gauge-stall-after: no 0x184 from plant time AT ms on.
# Reaction: the first cycle whose SYNC gets drives 1-3 but no 0x184 ends at --timeout-ms:
# "node 4: strain gauge data stale", quick stop in that cycle (1 SYNC after the last 0x184).
gauge_stale() {
  local at_s; printf -v at_s '%d.%03d' $((AT / 1000)) $((AT % 1000))
  start_run --gauge-stall-after "$at_s" && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY  # ~ the stall (plant time = SYNCs x 1 ms)
  wait_ctl
  analyze
  note "the gauge's last TPDO1 answered SYNC $A_last184_at (--gauge-stall-after $at_s)"
  expect_fault_rc any; expect_fault "node 4: strain gauge data stale"; check_safe; check_csv
  detection "the last 0x184" $((A_qs_at - A_last184_at)) 1
  wall_notes
  end_run
}

# second_plant: two flexarm-plant processes answer as nodes 1-4. Reaction: a start-up
# failure naming a node (exit 1: both plants' SDO answers, or a second boot-up of a node id:
# under load the second plant powers up only after flexarm-ctl's reset), or the
# duplicate-node fault in the first cycle that gets two TPDO1 of one node (exit 3, during
# enabling, safe state). Neither plant may keep a
# drive in operation enabled.
second_plant() {
  new_run
  start_plant plant || { end_run; return; }
  start_plant plant2 || { end_run; return; }
  SCEN=("${SHORT[@]}")
  bg ctl "$run/ctl.stdout" "$run/ctl.stderr" "$ctl" "${SCEN[@]}" "${CTL_COMMON[@]}" --out "$run"
  cpid=$REPLY; now_us; t_inj=$REPLY
  wait_ctl 120
  follow
  case $rc in
    1) grep_line "$run/ctl.stderr" 'start-up failed: node [1-4]: ' &&
         note "SEEN: exit 1, $REPLY" || fail "exit 1 without 'start-up failed: node N: ...'"
       [ "$nsync" -eq 0 ] || fail "start-up failed after $nsync SYNCs";;
    3|4) analyze
       expect_fault_rc any
       # Which check fires first depends on when the second plant's nodes answer the
       # reset: both plants' TPDO1 in one cycle (duplicate node), or a boot-up of the
       # slower one after NMT start (a reset of that node id): both name a node.
       expect_fault "node [1-4]: (two feedback PDOs for one SYNC \\(node id used twice\\)|node left NMT operational)"
       json_get "$run/ctl.json" run_cycles
       [ "$REPLY" = 0 ] || fail "the fault came after $REPLY running cycles (expected during enabling)"
       note "SEEN: exit 3 during enabling at SYNC $A_qs_at ($(json_get "$run/ctl.json" fault; echo "$REPLY"))"
       check_safe
       wall_notes;;
    *) fail "flexarm-ctl exit status $rc, expected 1 (start-up failure) or 3/4 (duplicate node)";;
  esac
  end_run strict
}

# corrupt_rpdo: RPDO1 with DLC 1 to drive 1 (cansend 201#00; flexarm-ctl does not receive
# 0x201). Reaction: drive 1's EMCY 0x8210 -> "node 1: EMCY code 0x8210", quick stop in the
# cycle that receives the EMCY (0 SYNCs between).
corrupt_rpdo() {
  start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  cansend "$IF" 201#00
  wait_ctl
  analyze '^081#1082'
  injected "EMCY 081#1082" && note "EMCY 081#1082 received after SYNC $A_mark_at"
  expect_fault_rc any; expect_fault "node 1: emergency message \\(EMCY\\) code 0x8210"; check_safe; check_csv
  detection "the EMCY" $((A_qs_at - A_mark_at)) 0
  wall_notes
  end_run
}

# corrupt_dlc: 10 feedback TPDO1 0x181 with DLC 1 during a run. Reaction: rejected and
# counted (ctl.json rx_rejected_frames), nothing else: exit 0 and timeseries.csv
# byte-identical to the flexarm-sim reference.
corrupt_dlc() {
  short_run; start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  cangen "$IF" -I 181 -L 1 -D 00 -n 10 -g 2  # 10 x 181#00, 2 ms apart
  wait_ctl 120
  analyze '^181#00$'
  local seen=0 l
  while IFS= read -r l; do [[ $l == *" 181#00" ]] && seen=$((seen + 1)); done <"$run/candump.log"
  json_get "$run/ctl.json" rx_rejected_frames
  note "10 x 181#00 sent from SYNC $A_mark_at on: $seen logged by flexarm-ctl, rx_rejected_frames $REPLY"
  [ "$seen" -eq 10 ] || fail "flexarm-ctl logged $seen of the 10 corrupt frames"
  [ "$REPLY" = 10 ] || fail "rx_rejected_frames $REPLY, expected 10"
  expect_rc 0; check_csv; expect_identical
  end_run
}

# nmt_reset / nmt_stop: an NMT command from another master (reset node 1 / stop node 2).
# Reaction: "node N: SYNC or NMT from another master on the bus", quick stop in the cycle
# that received the NMT frame (0 SYNCs between).
nmt_foreign() {  # nmt_foreign FRAME NODE (the node reset / stopped cannot confirm: exit 4)
  start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  cansend "$IF" "$1"
  wait_ctl
  analyze "^$1\$"
  injected "$1" && note "$1 received after SYNC $A_mark_at"
  expect_fault_rc 4; expect_fault "node $2: SYNC or NMT from another master on the bus"; check_safe; check_csv
  detection "the NMT frame" $((A_qs_at - A_mark_at)) 0
  wall_notes
  end_run
}
nmt_reset() { nmt_foreign 000#8101 1; }
nmt_stop() { nmt_foreign 000#0202 2; }

# foreign_sync: five SYNCs 080#05 from another master. Reaction: "SYNC or NMT from another
# master on the bus", quick stop in the cycle that received the first (0 SYNCs between).
foreign_sync() {
  start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  local i
  for i in 1 2 3 4 5; do cansend "$IF" 080#05; done
  wait_ctl
  analyze foreign
  injected "a foreign SYNC" && note "first foreign SYNC received after SYNC $A_mark_at; $A_foreign foreign SYNCs in flexarm-ctl's log"
  expect_fault_rc any; expect_fault "SYNC or NMT from another master on the bus"; check_safe; check_csv
  detection "the first foreign SYNC" $((A_qs_at - A_mark_at)) 0
  wall_notes
  end_run
}

# flood: cangen random ids (including those in use), lengths, data, as fast as it goes.
# Reaction: the run completes with the reference result (exit 0, byte-identical CSV) or
# faults cleanly (exit 3, a named cause, safe state, safe phase bounds); the plant survives.
flood() {
  short_run; start_run && wait_syncs "$AT" || { end_run; return; }
  local n=${FLEXARM_FAULT_FLOOD_FRAMES:-5000}
  now_us; t_inj=$REPLY
  cangen "$IF" -g 0 -I r -L r -D r -n "$n"
  now_us; t_done=$REPLY; ms_of $((t_done - t_inj))
  note "cangen: $n random frames (exec included) in $REPLY ms"
  alive "$cpid" || { follow; note "flexarm-ctl had ended (after $nsync SYNCs) when cangen returned"; }
  alive "$ppid" || fail "flexarm-plant died under the flood"
  wait_ctl 120
  analyze
  json_get "$run/ctl.json" rx_unknown_frames; local unk=$REPLY
  json_get "$run/ctl.json" rx_rejected_frames; local rej=$REPLY
  note "ctl.json: rx_rejected_frames $rej, rx_unknown_frames $unk; $A_foreign foreign SYNCs logged"
  case $rc in
    0) note "the run completed under the flood"; check_csv; expect_identical
       [ $((A_foreign + ${unk:-0} + ${rej:-0})) -gt 0 ] ||
         fail "no flood frame reached flexarm-ctl during its run (cangen's exec outlasted the run?)";;
    3|4) expect_fault_rc any
       json_get "$run/ctl.json" fault; note "faulted: $REPLY"
       [ -n "$REPLY" ] && [ "$REPLY" != null ] || fail "exit 3 without a fault in ctl.json"
       grep_line "$run/ctl.stderr" "FAULT: " || fail "exit 3 without a FAULT: line"
       check_safe; check_csv; wall_notes;;
    *) fail "flexarm-ctl exit status $rc (expected 0 with the reference result, or a clean fault 3 / 4)";;
  esac
  end_run
}

# flood_one_id: 5 s of cangen -I 7E0 -L 8 -D r -g 0 (an id nobody uses; both sides' kernel
# filters drop it). Reaction: none: exit 0, timeseries.csv byte-identical to the reference.
flood_one_id() {
  short_run; start_run && wait_syncs "$AT" || { end_run; return; }
  local tx0 tx1 cg
  tx_rate
  now_us; t_inj=$REPLY
  bg cangen "$run/cangen.stdout" "$run/cangen.stderr" cangen "$IF" -I 7E0 -L 8 -D r -g 0
  cg=$REPLY
  wait_cangen "$cg" 1000
  sysfs_stat tx_packets; tx0=$REPLY; follow; note "cangen flooding 0x7E0 from SYNC $nsync on"
  alive "$cpid" || fail "the flood started after flexarm-ctl's run had ended"
  nap 5
  alive "$cg" || fail "cangen ended before 5 s: $(last_line "$run/cangen.stderr"; echo "$REPLY")"
  sig INT "$cg"; reap "$cg"
  sysfs_stat tx_packets; tx1=$REPLY
  follow
  note "cangen 0x7E0 for 5 s (exec included): vcan0 tx_packets +$((tx1 - tx0)); flexarm-ctl at SYNC $nsync"
  wait_ctl 120
  analyze
  json_get "$run/ctl.json" rx_overflow_frames
  note "ctl.json rx_overflow_frames $REPLY"
  # the kernel filter dropped the flood, and the drops were counted (FilterDropCounter)
  json_get "$run/ctl.json" rx_filtered_frames; local filt=$REPLY
  note "ctl.json rx_filtered_frames $filt"
  [[ $filt =~ ^[0-9]+$ ]] && [ "$filt" -gt 0 ] ||
    fail "ctl.json rx_filtered_frames '$filt', expected > 0 (the flood's frames)"
  expect_rc 0; check_csv; expect_identical
  end_run
}

# if_bounce: ip link set vcan0 down; ip link set vcan0 up, back to back (one ip -batch).
# Reaction: "CAN interface down on vcan0" (the link-down event, although up again), quick
# stop in the cycle that polls first after the bounce: 0 SYNCs logged after the bounce
# before the quick stop, or 1 when the bounce fell between two waits (the next SYNC goes out
# before its poll sees the pending ENETDOWN); safe phase: kSafeMinCycles (bus gone).
if_bounce() {
  local SYNC_TOL=60  # SYNCs refused while vcan0 was down are missing from the log
  start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  printf 'link set %s down\nlink set %s up\n' "$IF" "$IF" | ip -batch -
  now_us; t_done=$REPLY
  wait_ctl
  analyze '' "$t_done"
  expect_fault_rc any; expect_fault "CAN interface down on $IF"; check_safe; check_csv
  note "detection: $A_after_t SYNC(s) logged after 'ip' returned before the first quick stop (rule: 0 or 1)"
  [ "$A_after_t" -le 1 ] || fail "$A_after_t SYNCs logged after the bounce before the quick stop (expected <= 1)"
  json_get "$run/ctl.json" safe_cycles
  [ "$REPLY" = "$SAFE_MIN" ] || fail "safe_cycles $REPLY, expected $SAFE_MIN (bus gone)"
  json_get "$run/ctl.json" link_down_events; note "ctl.json link_down_events $REPLY"
  [ "$REPLY" -ge 1 ] || fail "ctl.json link_down_events $REPLY"
  wall_notes
  end_run
}

# if_down_50ms: vcan0 down, and up again 50 ms after the kernel reports it down (one
# ip -batch reading its second command from a pipe). Reaction: "CAN interface down on
# vcan0"; the fault cycle's batch (with the quick stop) cannot go out, but the link is back
# within the safe phase (10 cycles of <= 20 ms): the quick stop must reach the drives then
# (fw/cycle.hpp: zero torque and quick stop go out in the fault cycle's batch and in every
# cycle after it), and the safe state holds as in every other case.
if_down_50ms() {
  local SYNC_TOL=60  # SYNCs refused while vcan0 was down are missing from the log
  start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  {
    printf 'link set %s down\n' "$IF"
    while if_state; [ "$REPLY" = up ]; do nap 0.005; done
    now_us; t_done=$REPLY
    nap 0.05
    printf 'link set %s up\n' "$IF"
  } | ip -batch -
  wait_ctl
  analyze
  expect_fault_rc any; expect_fault "CAN interface down on $IF"; check_csv
  json_get "$run/ctl.json" safe_cycles
  [ "$REPLY" = "$SAFE_MIN" ] || fail "safe_cycles $REPLY, expected $SAFE_MIN (bus gone)"
  local l n=0
  while IFS= read -r l; do [[ $l == *" 080#"* ]] && n=$((n + 1)); done <"$run/candump.log"
  json_get "$run/ctl.json" cycles
  note "$((REPLY - n)) of the $REPLY cycles' SYNCs refused while the link was down"
  check_safe
  wall_notes
  end_run
}

# if_down: ip link set vcan0 down (up again after flexarm-ctl exited). Reaction: "CAN
# interface down on vcan0" in the cycle during or after which it went down; nothing can be
# sent: the safe phase lasts kSafeMinCycles and none of its frames is on the bus (the log
# holds only frames the kernel accepted); the drives' own deadlines make them safe.
if_down() {
  local SYNC_TOL=60  # SYNCs refused while vcan0 was down are missing from the log
  start_run && wait_syncs "$AT" || { end_run; return; }
  now_us; t_inj=$REPLY
  ip link set "$IF" down
  now_us; t_done=$REPLY
  wait_ctl
  analyze '' "$t_done"
  expect_fault_rc 4; expect_fault "CAN interface down on $IF"; check_csv  # nothing can confirm
  json_get "$run/ctl.json" cycles; local cyc=$REPLY
  json_get "$run/ctl.json" safe_cycles; local sc=$REPLY
  local fc=$((cyc - sc))  # index of the fault cycle
  note "fault cycle $fc (ctl.json cycles $cyc - safe_cycles $sc); $A_syncs SYNCs in flexarm-ctl's log"
  [ "$sc" = "$SAFE_MIN" ] || fail "safe_cycles $sc, expected $SAFE_MIN (bus gone)"
  [ "$A_syncs" -eq "$fc" ] || [ "$A_syncs" -eq $((fc + 1)) ] ||
    fail "$A_syncs SYNCs logged, fault cycle $fc: expected the fault cycle to be the one during or right after the down"
  [ "$A_after_t" -eq 0 ] || fail "$A_after_t SYNCs logged after the interface went down"
  [ "$A_qs_line" -eq 0 ] || fail "a quick stop was logged as sent on a down interface"
  wall_notes
  # nothing reached the drives: their own dead-master deadline (--master-silence-ms + 3 ms
  # of RPDO1 deadline) makes them safe; the plant is checked after that
  nap $((SILENCE_MS / 1000 + 1))
  ip link set "$IF" up
  end_run
}

for f in "${faults[@]}"; do
  run=$work/$f
  now_us; t0=$REPLY
  echo "== $f"
  "$f"
  now_us; ms_of $((REPLY - t0))
  if [ $ok -eq 1 ]; then r=PASS; else r=FAIL; overall=1; fi
  echo "$r $f ($REPLY ms)" | tee -a "$run/report.txt"
  cp -r "$run" "$top/$f" || { echo "cannot copy $run to $top/$f" >&2; overall=1; }
done
exit $overall
