#!/usr/bin/env bash
# Negative test of "the heap is a link error": link one heap probe of
# firmware/board/cortex_m4f/heap_probes/ in an already configured cross tree, with the
# image's own flags and linker script (same CMake function, flexarm_m4f_link).
#   usage: tools/cross/heap-link-test.sh <cross-build-dir> <probe> <expect>
#     probe:  none | new | matrixxf
#     expect: fail  - pass only if the link FAILS with an undefined __wrap_<heap fn>
#             link  - pass only if the link succeeds (control: the probe set-up itself links)
# Exits 77 if arm-none-eabi-g++ is not installed.
set -uo pipefail
[[ $# -eq 3 ]] || { echo "usage: $0 <cross-build-dir> <probe> <fail|link>" >&2; exit 2; }
exec "$(dirname "${BASH_SOURCE[0]}")/link-probe-test.sh" heap-link-test "$1" "flexarm_m4f_heap_probe_$2.elf" "$3" \
  "undefined reference to .__wrap_(malloc|free|calloc|realloc|_malloc_r|_free_r|_sbrk|_sbrk_r)'" "the heap"
