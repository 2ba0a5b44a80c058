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
bin="$1"; probe="$2"; expect="$3"
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "heap-link-test: no arm-none-eabi-g++: skipping" >&2; exit 77; }
[[ -f "$bin/CMakeCache.txt" ]] || { echo "heap-link-test: $bin is not configured (run tools/cross/build-m4f.sh $bin)" >&2; exit 2; }

target="flexarm_m4f_heap_probe_${probe}.elf"
elf="$bin/firmware/board/cortex_m4f/$target"
rm -f "$elf"
log="$(cmake --build "$bin" --target "$target" 2>&1)"
rc=$?
heap_re="undefined reference to .__wrap_(malloc|free|calloc|realloc|_malloc_r|_free_r|_sbrk|_sbrk_r)'"

case "$expect" in
  fail)
    if [[ $rc -eq 0 ]]; then
      echo "$log"
      echo "heap-link-test: FAIL: $target linked, but it allocates: the heap is NOT a link error" >&2
      exit 1
    fi
    if ! grep -Eq "$heap_re" <<<"$log"; then
      echo "$log"
      echo "heap-link-test: FAIL: $target failed to link, but not on an undefined __wrap_ heap symbol" >&2
      exit 1
    fi
    echo "heap-link-test: ok: $target does not link:"
    grep -Eo "$heap_re" <<<"$log" | sort | uniq -c
    ;;
  link)
    if [[ $rc -ne 0 ]]; then
      echo "$log"
      echo "heap-link-test: FAIL: control probe $target did not link" >&2
      exit 1
    fi
    echo "heap-link-test: ok: control probe $target links"
    ;;
  *) echo "heap-link-test: expect must be fail or link" >&2; exit 2 ;;
esac
