#!/usr/bin/env bash
# Configure a board preset (CMakePresets.json: mps2-an386, ...) into BINDIR and build one
# image. Exit 77 if arm-none-eabi-g++ is missing. Jobs: FLEXARM_CROSS_JOBS (default 2).
#   tools/cross/build-board.sh PRESET BINDIR TARGET
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
preset=$1 bin=$2 target=$3
jobs="${FLEXARM_CROSS_JOBS:-2}"
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "build-board: no arm-none-eabi-g++: skipping" >&2; exit 77; }
cd "$src"
unset CC CXX CFLAGS CXXFLAGS LDFLAGS
cmake --preset "$preset" -B "$bin"
cmake --build "$bin" -j "$jobs" --target "$target"
