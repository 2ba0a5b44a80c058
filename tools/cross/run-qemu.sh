#!/usr/bin/env bash
# Run a Cortex-M4F image under QEMU's mps2-an386 with semihosting; exit with the image's
# exit status (SYS_EXIT_EXTENDED), 124 on timeout, 77 if qemu-system-arm is missing and
# FLEXARM_CROSS_SKIP_MISSING_QEMU=1.
#   usage: tools/cross/run-qemu.sh [--no-icount | --icount ARG] [--machine M] [--timeout SECONDS]
#          <image.elf> [extra qemu args]   (M: mps2-an386 default, mps2-an385)
# Semihosting output (QEMU writes it to stderr) is forwarded to this script's stdout.
# By default -icount shift=0 is passed: one guest instruction = 1 ns of virtual time, so
# the image's SysTick readings are instruction counts (40 instructions a tick) and runs
# are deterministic.
set -euo pipefail

icount=(-icount shift=0)
machine=mps2-an386
timeout_s=60
while [[ $# -gt 0 ]]; do
  case "$1" in
    --no-icount) icount=(); shift ;;
    --icount) icount=(-icount "$2"); shift 2 ;;     # e.g. shift=0,sleep=off
    --machine) machine="$2"; shift 2 ;;            # mps2-an386 (default), mps2-an385
    --timeout) timeout_s="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) break ;;
  esac
done
[[ $# -ge 1 ]] || { echo "usage: $0 [--no-icount | --icount ARG] [--machine M] [--timeout S] <image.elf> [qemu args]" >&2; exit 2; }
elf="$1"; shift
[[ -f "$elf" ]] || { echo "run-qemu: no such image: $elf" >&2; exit 2; }

qemu="${QEMU_SYSTEM_ARM:-qemu-system-arm}"
if ! command -v "$qemu" >/dev/null 2>&1; then
  echo "run-qemu: $qemu not found" >&2
  [[ "${FLEXARM_CROSS_SKIP_MISSING_QEMU:-0}" == 1 ]] && exit 77
  exit 2
fi

set +e
timeout --kill-after=5 "$timeout_s" "$qemu" -M "$machine" -nographic -monitor none -serial null \
  -semihosting-config enable=on,target=native "${icount[@]}" \
  -kernel "$elf" "$@" </dev/null 2>&1
rc=$?
set -e
if [[ $rc -eq 124 ]]; then
  echo "run-qemu: timeout after ${timeout_s}s" >&2
fi
exit $rc
