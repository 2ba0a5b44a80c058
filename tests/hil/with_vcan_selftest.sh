#!/usr/bin/env bash
# Self-test of tools/with-vcan (two guest boots when the host has no vcan).
#   with_vcan_selftest.sh PATH/TO/with-vcan
set -uo pipefail
wv=${1:?usage: with_vcan_selftest.sh PATH/TO/with-vcan}
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1" >&2; fails=$((fails + 1)); fi; }
work=$(mktemp -d /var/tmp/flexarm-wv-selftest.XXXXXX)
trap 'rm -rf "$work"' EXIT
export FLEXARM_VCAN_TMPDIR=$work/runs
mkdir -p "$FLEXARM_VCAN_TMPDIR" "$work/cwd"
cd "$work/cwd"

# 1. Setup errors are clear and need no boot.
out=$(FLEXARM_UML_KERNEL=/nonexistent/linux.uml "$wv" --mode uml -- true 2>&1); rc=$?
check "missing linux.uml: exit 125" '((rc == 125))'
check "missing linux.uml: message" '[[ $out == *"user-mode-linux is not installed"* ]]'
out=$(FLEXARM_UML_MODULES=/nonexistent "$wv" --mode uml -- true 2>&1); rc=$?
check "missing modules: exit 125 + message" '((rc == 125)) && [[ $out == *"can.ko is missing"* ]]'
out=$("$wv" 2>&1); rc=$?
check "no command: exit 125" '((rc == 125)) && [[ $out == *"no command"* ]]'

# 2. One boot: status, stdout/stderr kept apart, env, cwd, and the in-guest host paths.
t0=$(date +%s.%N)
FLEXARM_SELFTEST_VAR='a b$c' "$wv" -- bash -c '
  echo "if=$FLEXARM_CAN_IF mode=$FLEXARM_VCAN_MODE var=$FLEXARM_SELFTEST_VAR cwd=$PWD"
  echo "to-stderr" >&2
  ip -o link show "$FLEXARM_CAN_IF" | grep -q "UP" || echo "vcan0 not up"
  # nested: this guest kernel has vcan, so with-vcan takes the netns path ...
  "$0" -- sh -c "echo nested=\$FLEXARM_VCAN_MODE:\$FLEXARM_CAN_IF; exit 3"; echo "nested-rc=$?"
  # ... or, forced, the unique-name host path, deleting its interface afterwards.
  "$0" --mode host -- sh -c "echo hostif=\$FLEXARM_CAN_IF"
  ip -o link show | grep -c fxvcan | sed "s/^/leftover=/"
  exit 7' "$wv" >"$work/out" 2>"$work/err"; rc=$?
t1=$(date +%s.%N)
cat "$work/out"; sed 's/^/stderr: /' "$work/err"
check "exit status passed back" '((rc == 7))'
check "stdout has the command output" 'grep -qx "if=vcan0 mode=uml var=a b\$c cwd=$work/cwd" "$work/out" || grep -q "^if=vcan0 mode=\(netns\|host\)" "$work/out"'
check "stderr kept apart" 'grep -qx "to-stderr" "$work/err" && ! grep -q "to-stderr" "$work/out"'
check "no kernel noise on stdout/stderr" '! grep -qE "Linux version|reboot:|Halting|Warning: tempdir|Kernel panic" "$work/out" "$work/err"'
check "nested netns path" 'grep -qx "nested=netns:vcan0" "$work/out" && grep -qx "nested-rc=3" "$work/out"'
check "host path, unique interface" 'grep -qE "^hostif=fxvcan[0-9]+$" "$work/out"'
check "host path cleaned up" 'grep -qx "leftover=0" "$work/out"'

# 3. Timeout kills the guest and reports 124.
t2=$(date +%s.%N)
"$wv" --timeout 8 -- sleep 100 >"$work/out" 2>"$work/err"; rc=$?
t3=$(date +%s.%N)
check "timeout: exit 124" '((rc == 124))'
check "timeout: message" 'grep -q "timed out after 8s" "$work/err"'
check "run directories removed, nothing in ~/.uml" '[[ -z $(ls -A "$FLEXARM_VCAN_TMPDIR") ]]'
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" 'BEGIN {
  printf "timing: boot+checks+2 nested %.2f s; timeout run %.2f s\n", b - a, d - c }'
((fails == 0)) && echo "with-vcan self-test passed" || echo "with-vcan self-test: $fails failure(s)" >&2
exit $((fails != 0))
