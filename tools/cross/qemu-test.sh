#!/usr/bin/env bash
# CTest driver: run the Cortex-M4F image under QEMU (tools/cross/run-qemu.sh, -icount
# shift=0) and check its report.
#   usage: tools/cross/qemu-test.sh <image.elf> [expected compute_model<float> checksum, 0x...]
# Passes if the image exits 0, prints "self-check ok" (float results on the M4 agree with
# the double instantiation), the SysTick calibration reads 5000 ticks for 200000
# instructions, and, when given, the bit-exact compute_model<float> checksum matches.
# Exits 77 if arm-none-eabi-g++ is not installed (no image can have been built).
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[[ $# -ge 1 ]] || { echo "usage: $0 <image.elf> [0xCHECKSUM]" >&2; exit 2; }
elf="$1"; want="${2:-}"
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "qemu-test: no arm-none-eabi-g++: skipping" >&2; exit 77; }

out="$("$here/run-qemu.sh" --timeout 120 "$elf")"
rc=$?
echo "$out"
fail=0
if [[ $rc -ne 0 ]]; then echo "qemu-test: FAIL: image exit status $rc (want 0)" >&2; fail=1; fi
grep -q "self-check ok" <<<"$out" || { echo "qemu-test: FAIL: no 'self-check ok'" >&2; fail=1; }
grep -q "200000 instructions = 5000 ticks" <<<"$out" ||
  { echo "qemu-test: FAIL: SysTick calibration is not 40 instructions/tick" >&2; fail=1; }
if [[ -n "$want" ]]; then
  got="$(grep -Eo 'compute_model<float> states=[0-9]+ checksum=0x[0-9a-f]{8}' <<<"$out" | grep -Eo '0x[0-9a-f]{8}')"
  if [[ "$got" != "$want" ]]; then
    echo "qemu-test: FAIL: compute_model<float> checksum $got, expected $want" >&2
    echo "  (if model.hpp changed on purpose, update FLEXARM_M4F_MODEL_CHECKSUM in tests/unit/cross/CMakeLists.txt)" >&2
    fail=1
  fi
fi
exit $fail
