#!/usr/bin/env bash
# CTest driver (target.float_*): link one no-floating-point probe in a configured board
# tree (preset mps2-an385) and expect it to fail on an undefined floating-point routine
# (--wrap'ed libgcc soft-float entry point or a libm function), or, for the control, to link.
#   tools/cross/float-link-test.sh <board-build-dir> <probe> <fail|link>
set -uo pipefail
[[ $# -eq 3 ]] || { echo "usage: $0 <board-build-dir> <probe> <fail|link>" >&2; exit 2; }
exec "$(dirname "${BASH_SOURCE[0]}")/link-probe-test.sh" float-link-test "$1" "flexarm_float_probe_$2.elf" "$3" \
  "undefined reference to .(__wrap___aeabi_[a-z0-9]+|__wrap___[a-z0-9]+[sd]f[0-9]|sinf?|cosf?|sqrtf?|[a-z]+f)'" \
  "floating point"
