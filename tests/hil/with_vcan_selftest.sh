#!/usr/bin/env bash
# Self-test of tools/with-vcan (three guest boots when the host has no vcan: qemu or
# user-mode linux; the fourth run is interrupted while its guest boots).
#   with_vcan_selftest.sh PATH/TO/with-vcan
set -uo pipefail
wv=${1:?usage: with_vcan_selftest.sh PATH/TO/with-vcan}
case $wv in /*) ;; */*) wv=$PWD/$wv ;; esac  # the test cds away below
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1" >&2; fails=$((fails + 1)); fi; }
work=$(mktemp -d /var/tmp/flexarm-wv-selftest.XXXXXX)
trap 'rm -rf "$work"' EXIT
export FLEXARM_VCAN_TMPDIR=$work/runs
mkdir -p "$FLEXARM_VCAN_TMPDIR" "$work/cwd"
cd "$work/cwd" || exit 1
# processes of this test's guests (qemu or linux.uml: their command lines name the run dir)
guest_procs() { pgrep -f "$FLEXARM_VCAN_TMPDIR/flexarm-vcan" >/dev/null; }
tab=$'\t' cr=$'\r'
runs_empty() { [[ -z $(ls -A "$FLEXARM_VCAN_TMPDIR") ]]; }

# 1. Setup errors are clear and need no boot.
out=$(FLEXARM_UML_KERNEL=/nonexistent/linux.uml "$wv" --mode uml -- true 2>&1); rc=$?
check "missing linux.uml: exit 125" '((rc == 125))'
check "missing linux.uml: message" '[[ $out == *"user-mode-linux is not installed"* ]]'
out=$(FLEXARM_UML_MODULES=/nonexistent "$wv" --mode uml -- true 2>&1); rc=$?
check "missing modules: exit 125 + message" '((rc == 125)) && [[ $out == *"can.ko is missing"* ]]'
out=$(FLEXARM_QEMU_KERNEL=/nonexistent/vmlinuz-0 "$wv" --mode qemu -- true 2>&1); rc=$?
check "missing guest kernel (qemu): exit 125" '((rc == 125))'
check "missing guest kernel (qemu): message" '[[ $out == *"no guest kernel: /nonexistent/vmlinuz-0"* ]]'
# qemu: a module tree of the real kernel without can.ko (the initramfs build stops there)
kmods=/lib/modules/$(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V | tail -n 1 | sed 's|.*/vmlinuz-||')
mkdir -p "$work/mods/kernel"
find "$kmods/kernel" -name '*.ko*' ! -name 'can.ko*' -exec ln -s -t "$work/mods/kernel" {} + 2>/dev/null
out=$(FLEXARM_QEMU_MODULES=$work/mods "$wv" --mode qemu -- true 2>&1); rc=$?
check "missing modules (qemu): exit 125 + message" '((rc == 125)) && [[ $out == *"can.ko is missing"* ]]'
check "missing modules (qemu): run directory removed" 'runs_empty'
out=$("$wv" 2>&1); rc=$?
check "no command: exit 125" '((rc == 125)) && [[ $out == *"no command"* ]]'

# 2. One boot: status, stdout/stderr kept apart and byte exact, env, cwd, and the
# in-guest host paths. The caller's own writes to the same file descriptors before and
# after with-vcan must stay in order around the command's output.
t0=$(date +%s.%N)
{
  echo "caller-before"
  FLEXARM_SELFTEST_VAR='a b$c' "$wv" -- bash -c '
    echo "if=$FLEXARM_CAN_IF mode=$FLEXARM_VCAN_MODE var=$FLEXARM_SELFTEST_VAR cwd=$PWD"
    echo "to-stderr" >&2
    printf "tab\tcr\r\n"
    ip -o link show "$FLEXARM_CAN_IF" | grep -q "UP" || echo "vcan0 not up"
    # nested: this guest kernel has vcan, so with-vcan takes the netns path ...
    "$0" -- sh -c "echo nested=\$FLEXARM_VCAN_MODE:\$FLEXARM_CAN_IF; exit 3"; echo "nested-rc=$?"
    # ... or, forced, the unique-name host path, deleting its interface afterwards.
    "$0" --mode host -- sh -c "echo hostif=\$FLEXARM_CAN_IF"
    ip -o link show | grep -c fxvcan | sed "s/^/leftover=/"
    printf "no-newline-at-end"
    exit 7' "$wv"
  rc=$?
  echo "caller-after"
} >"$work/out" 2>"$work/err"
t1=$(date +%s.%N)
cat "$work/out"; sed 's/^/stderr: /' "$work/err"
check "exit status passed back" '((rc == 7))'
check "stdout has the command output" 'grep -qx "if=vcan0 mode=\(qemu\|uml\) var=a b\$c cwd=$work/cwd" "$work/out" || grep -q "^if=vcan0 mode=\(netns\|host\)" "$work/out"'
check "stdout in order with the caller's writes, bytes exact (CR kept, none added, no newline added)" \
  '[[ $(head -n 1 "$work/out") == caller-before && $(sed -n 2p "$work/out") == if=* &&
     $(tail -n 1 "$work/out") == "no-newline-at-endcaller-after" &&
     $(grep -c "$cr" "$work/out") == 1 && $(grep -cx "tab${tab}cr${cr}" "$work/out") == 1 ]]'
check "stderr kept apart" 'grep -qx "to-stderr" "$work/err" && ! grep -q "to-stderr" "$work/out"'
check "no kernel or emulator noise on stdout/stderr" '! grep -qE "Linux version|reboot:|Power down|Halting|Warning: tempdir|Kernel panic|Probing EDD|SeaBIOS|qemu-system|with-vcan \(initramfs\)" "$work/out" "$work/err"'
check "nested netns path" 'grep -qx "nested=netns:vcan0" "$work/out" && grep -qx "nested-rc=3" "$work/out"'
check "host path, unique interface" 'grep -qE "^hostif=fxvcan[0-9]+$" "$work/out"'
check "host path cleaned up" 'grep -qx "leftover=0" "$work/out"'
guest=0; grep -q "^if=vcan0 mode=\(qemu\|uml\) " "$work/out" && guest=1

# 3. Timeout kills the guest and reports 124.
t2=$(date +%s.%N)
"$wv" --timeout 8 -- sleep 100 >"$work/out" 2>"$work/err"; rc=$?
t3=$(date +%s.%N)
check "timeout: exit 124" '((rc == 124))'
check "timeout: message" 'grep -q "timed out after 8s" "$work/err"'
check "timeout: no guest process left" '! guest_procs'
check "run directories removed, nothing in ~/.uml" 'runs_empty'

# 4. SIGTERM while the command runs, SIGINT while the guest boots: the guest is stopped
# and nothing is left behind. (env --default-signal: a background job of a script
# starts with SIGINT ignored, which a bash script cannot trap.)
if ((guest)); then
  t4=$(date +%s.%N)
  env --default-signal=INT,TERM "$wv" -- sh -c ': >"$0"; sleep 100' "$work/started" \
    >"$work/out" 2>"$work/err" &
  pid=$!
  for ((i = 0; i < 1200; i++)); do [[ -e $work/started ]] && break; sleep 0.1; done
  check "signal: the command started in the guest" '[[ -e $work/started ]]'
  kill -TERM "$pid"; wait "$pid"; rc=$?
  t5=$(date +%s.%N)
  check "SIGTERM: exit 143 + message" '((rc == 143)) && grep -q "interrupted (SIGTERM)" "$work/err"'
  check "SIGTERM: no guest process left, run directory removed" '! guest_procs && runs_empty'
  env --default-signal=INT,TERM "$wv" -- sleep 100 >"$work/out" 2>"$work/err" &
  pid=$!
  for ((i = 0; i < 300; i++)); do guest_procs && break; sleep 0.1; done
  sleep 1
  kill -INT "$pid"; wait "$pid"; rc=$?
  check "SIGINT: exit 130 + message" '((rc == 130)) && grep -q "interrupted (SIGINT)" "$work/err"'
  check "SIGINT: no guest process left, run directory removed" '! guest_procs && runs_empty'
  awk -v a="$t4" -v b="$t5" 'BEGIN { printf "timing: boot + SIGTERM %.2f s\n", b - a }'
fi
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" 'BEGIN {
  printf "timing: boot+checks+2 nested %.2f s; timeout run %.2f s\n", b - a, d - c }'
((fails == 0)) && echo "with-vcan self-test passed" || echo "with-vcan self-test: $fails failure(s)" >&2
exit $((fails != 0))
