#!/usr/bin/env bash
# The one plant-then-controller launcher of the HIL scripts (docs/hil.md "Launching a
# session"): starts flexarm-plant in the background, waits until it is ready, runs the
# controller in the foreground, then stops the plant (SIGTERM) and reaps it.
#
#   hil-launch.sh [--ready-timeout S] [--plant-stdout F] [--plant-stderr F] [--plant-rc F]
#                 PLANT [PLANT ARGS...] -- CTL [CTL ARGS...]
#
# Ready = the plant's start-up line on its stderr ("flexarm-plant: IF, MODE, ..., nodes
# 1-4"), which flexarm-plant writes after its nodes have sent their boot-up frames, i.e.
# once its socket is bound, the model loaded and frames queued before are discarded: from
# then on every frame the controller sends reaches the nodes. Do not pass the plant -q
# (it suppresses that line). Bounded: --ready-timeout (default $FLEXARM_PLANT_READY_S or
# 90 s; a loaded guest was seen taking tens of seconds to load the model).
#
# Exit status: the controller's; 125 when the plant exited or was not ready in time (the
# controller is then not started; the message names the cause and the plant's stderr).
# The plant's own exit status goes to --plant-rc F (and a message to stderr if not 0).
#
# Sourced (". hil-launch.sh"), it only defines hil_wait_plant_ready, for scripts that
# manage the plant's process themselves (tests/hil/fault_injection.sh, plant_smoke.sh).

# hil_wait_plant_ready PID STDERR_FILE TIMEOUT_S: 0 once STDERR_FILE has the start-up line;
# 1 (message on stderr, REPLY = the reason) if PID exited first or TIMEOUT_S passed.
hil_wait_plant_ready() {
  local pid=$1 err=$2 limit=$((SECONDS + $3))
  while :; do
    if grep -Eq '^flexarm-plant: [^ ]+, (lockstep|realtime), .*nodes 1-4' "$err" 2>/dev/null; then
      return 0
    fi
    if ! kill -0 "$pid" 2>/dev/null || [[ $(ps -o stat= -p "$pid" 2>/dev/null) == Z* ]]; then
      # shellcheck disable=SC2034  # REPLY: for the caller
      REPLY="flexarm-plant exited before it was ready: $(tail -3 "$err" 2>/dev/null | tr '\n' ' ')"
      echo "hil-launch: $REPLY" >&2
      return 1
    fi
    if ((SECONDS >= limit)); then
      REPLY="flexarm-plant not ready after $3 s (no start-up line on its stderr: $(tail -3 "$err" 2>/dev/null | tr '\n' ' '))"
      echo "hil-launch: $REPLY" >&2
      return 1
    fi
    sleep 0.05
  done
}

[[ ${BASH_SOURCE[0]} != "$0" ]] && return 0

set -u
timeout_s=${FLEXARM_PLANT_READY_S:-90}
pout=/dev/null perr= prc_file=
while [[ $# -gt 0 && $1 == --* ]]; do
  case $1 in
    --ready-timeout) timeout_s=$2; shift 2 ;;
    --plant-stdout) pout=$2; shift 2 ;;
    --plant-stderr) perr=$2; shift 2 ;;
    --plant-rc) prc_file=$2; shift 2 ;;
    *) echo "hil-launch: unknown option $1" >&2; exit 2 ;;
  esac
done
plant=()
while [[ $# -gt 0 && $1 != -- ]]; do plant+=("$1"); shift; done
[[ $# -gt 1 && ${#plant[@]} -gt 0 ]] || {
  echo "usage: hil-launch.sh [--ready-timeout S] [--plant-stdout F] [--plant-stderr F] [--plant-rc F] PLANT [ARGS...] -- CTL [ARGS...]" >&2
  exit 2
}
shift
tmp_err=
if [[ -z $perr ]]; then tmp_err=$(mktemp); perr=$tmp_err; fi
: >"$perr"
"${plant[@]}" >"$pout" 2>"$perr" &
ppid=$!
stop_plant() {
  kill -TERM "$ppid" 2>/dev/null
  wait "$ppid"
}
if ! hil_wait_plant_ready "$ppid" "$perr" "$timeout_s"; then
  kill -KILL "$ppid" 2>/dev/null; wait "$ppid" 2>/dev/null
  [[ -n $prc_file ]] && echo 125 >"$prc_file"
  [[ -n $tmp_err ]] && rm -f "$tmp_err"
  exit 125
fi
"$@"
rc=$?
stop_plant
prc=$?
[[ -n $prc_file ]] && echo "$prc" >"$prc_file"
((prc == 0)) || echo "hil-launch: flexarm-plant exited with $prc" >&2
[[ -n $tmp_err ]] && rm -f "$tmp_err"
exit "$rc"
