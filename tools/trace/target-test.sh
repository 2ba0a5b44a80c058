#!/usr/bin/env bash
# CTest driver (target.<board>_replay): run a board's trace replay image under QEMU and
# compare it with the host replay of the same trace and scalar, cycle by cycle; write
# OUTDIR/target-report.json (tools/trace/target_report.py; docs/cross.md "The whole cycle on two boards").
#   target-test.sh BOARD SCALAR ELF HOST_OUTDIR OUTDIR
# HOST_OUTDIR: the output of host-replay-test.sh (hil.tx, <scalar>.tx).
set -uo pipefail
board=$1 scalar=$2 elf=$3 host=$4 out=$5
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "target-test: no arm-none-eabi-g++: skipping" >&2; exit 77; }
mkdir -p "$out"
# -icount shift=0: one instruction = 1 ns (instruction counts per cycle); sleep=off: the
# idle time between SysTick interrupts (WFI) takes no wall time.
"$here/../cross/run-qemu.sh" --machine "$board" --icount shift=0,sleep=off --timeout 600 "$elf" >"$out/qemu.out"
rc=$?
grep -v '^TX \|^CY ' "$out/qemu.out"
if [[ $rc -ne 0 ]]; then echo "target-test: FAIL: image exit status $rc" >&2; exit 1; fi
python3 "$here/target_report.py" --board "$board" --scalar "$scalar" --qemu-out "$out/qemu.out" \
  --host-tx "$host/$scalar.tx" --hil-tx "$host/hil.tx" --elf "$elf" --json "$out/target-report.json"
