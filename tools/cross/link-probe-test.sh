#!/usr/bin/env bash
# Negative link test, shared by heap-link-test.sh and float-link-test.sh: build one probe
# target in an already configured cross tree (the image's own flags, linker script and
# link options) and expect the link to fail with an undefined reference matching REGEX
# (fail), or to succeed (link: the control, so that a failure of the others is due to
# what they reference and not to the set-up).
#   usage: tools/cross/link-probe-test.sh NAME BINDIR TARGET fail|link REGEX WHAT
#     NAME: the caller's name for messages; WHAT: what a fail probe must not link (text)
# Exits 77 if arm-none-eabi-g++ is not installed.
set -uo pipefail
[[ $# -eq 6 ]] || { echo "usage: $0 NAME BINDIR TARGET fail|link REGEX WHAT" >&2; exit 2; }
name="$1"; bin="$2"; target="$3"; expect="$4"; re="$5"; what="$6"
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "$name: no arm-none-eabi-g++: skipping" >&2; exit 77; }
[[ -f "$bin/CMakeCache.txt" ]] || { echo "$name: $bin is not configured" >&2; exit 2; }
rm -f "$bin/firmware/board/cortex_m4f/$target"
log="$(cmake --build "$bin" --target "$target" 2>&1)"
rc=$?
case "$expect" in
  fail)
    if [[ $rc -eq 0 ]]; then
      echo "$log"; echo "$name: FAIL: $target linked: $what is NOT a link error" >&2; exit 1
    fi
    if ! grep -Eq "$re" <<<"$log"; then
      echo "$log"; echo "$name: FAIL: $target failed to link, but not on an undefined reference to $what" >&2; exit 1
    fi
    echo "$name: ok: $target does not link:"
    grep -Eo "$re" <<<"$log" | sort | uniq -c ;;
  link)
    if [[ $rc -ne 0 ]]; then echo "$log"; echo "$name: FAIL: control $target did not link" >&2; exit 1; fi
    echo "$name: ok: control $target links" ;;
  *) echo "$name: expect must be fail or link" >&2; exit 2 ;;
esac
