#!/usr/bin/env bash
# CTest driver (target.float_*): link one no-floating-point probe in a configured board
# tree (preset mps2-an385) and expect it to fail on an undefined floating-point routine
# (--wrap'ed libgcc soft-float entry point or a libm function), or, for the control, to link.
#   tools/cross/float-link-test.sh <board-build-dir> <probe> <fail|link>
set -uo pipefail
[[ $# -eq 3 ]] || { echo "usage: $0 <board-build-dir> <probe> <fail|link>" >&2; exit 2; }
bin="$1"; probe="$2"; expect="$3"
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "float-link-test: no arm-none-eabi-g++: skipping" >&2; exit 77; }
[[ -f "$bin/CMakeCache.txt" ]] || { echo "float-link-test: $bin is not configured" >&2; exit 2; }
target="flexarm_float_probe_${probe}.elf"
rm -f "$bin/firmware/board/cortex_m4f/$target"
log="$(cmake --build "$bin" --target "$target" 2>&1)"
rc=$?
re="undefined reference to .(__wrap___aeabi_[a-z0-9]+|__wrap___[a-z0-9]+[sd]f[0-9]|sinf?|cosf?|sqrtf?|[a-z]+f)'"
case "$expect" in
  fail)
    if [[ $rc -eq 0 ]]; then
      echo "$log"; echo "float-link-test: FAIL: $target linked: floating point is NOT a link error" >&2; exit 1
    fi
    if ! grep -Eq "$re" <<<"$log"; then
      echo "$log"; echo "float-link-test: FAIL: $target failed to link, but not on a floating-point routine" >&2; exit 1
    fi
    echo "float-link-test: ok: $target does not link:"
    grep -Eo "$re" <<<"$log" | sort | uniq -c ;;
  link)
    if [[ $rc -ne 0 ]]; then echo "$log"; echo "float-link-test: FAIL: control $target did not link" >&2; exit 1; fi
    echo "float-link-test: ok: control $target links" ;;
  *) echo "float-link-test: expect must be fail or link" >&2; exit 2 ;;
esac
