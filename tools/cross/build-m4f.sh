#!/usr/bin/env bash
# Configure (preset cortex-m4f: cmake/toolchain-arm-none-eabi.cmake, MinSizeRel,
# FLEXARM_FIRMWARE_ONLY=ON) and build the Cortex-M4F firmware image.
#   usage: tools/cross/build-m4f.sh [build-dir]     (default: build/cortex-m4f)
# Exits 77 (CTest SKIP_RETURN_CODE) if arm-none-eabi-g++ is not installed.
# Env: FLEXARM_CROSS_JOBS (default 2).
set -euo pipefail

src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${1:-$src/build/cortex-m4f}"
jobs="${FLEXARM_CROSS_JOBS:-2}"

if ! command -v arm-none-eabi-g++ >/dev/null 2>&1; then
  echo "build-m4f: arm-none-eabi-g++ not found (apt-get install gcc-arm-none-eabi" \
       "libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib): skipping" >&2
  exit 77
fi

cd "$src"
# The cross build must not inherit a host compiler choice from the environment.
unset CC CXX CFLAGS CXXFLAGS LDFLAGS
cmake --preset cortex-m4f -B "$bin"
cmake --build "$bin" -j "$jobs"
elf="$bin/firmware/board/cortex_m4f/flexarm_fw_m4f.elf"
[[ -f "$elf" ]] || { echo "build-m4f: $elf was not produced" >&2; exit 1; }
arm-none-eabi-size "$elf"
echo "build-m4f: built $elf"
