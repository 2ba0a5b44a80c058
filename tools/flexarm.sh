#!/usr/bin/env bash
# The two entry points of the README:
#   bash tools/flexarm.sh demo   install, build, run the main job (HIL demo on vcan)
#   bash tools/flexarm.sh test   install, build, run every test (what CI runs)
# Options after the verb are passed to the demo (e.g. --scenario fig6 --profile paper).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
verb=${1:-}
shift || true
jobs=${FLEXARM_JOBS:-$(nproc)}

log() { printf '\n== %s\n' "$*"; }

build() {  # build <preset>
  cmake --preset "$1" >/dev/null
  cmake --build --preset "$1" -j "$jobs"
}

build_clang() {  # the libraries only, with clang++
  cmake --preset clang >/dev/null
  cmake --build --preset clang -j "$jobs" --target flexarm_firmware flexarm_hal flexarm_socketcan flexarm_simlib
}

case "$verb" in
  demo)
    log "installing dependencies (tools/setup.sh)"
    bash tools/setup.sh
    log "building (release)"
    build release
    log "running the main job"
    exec bash tools/run-demo.sh "$@"
    ;;
  test)
    log "installing dependencies (tools/setup.sh)"
    bash tools/setup.sh
    start=$(date +%s)
    # Every stage runs even when an earlier one failed; the summary names what failed.
    failed=()
    failed_tests=()
    stage() {  # stage NAME COMMAND...: runs it, records NAME when it fails
      local name=$1 rc=0
      shift
      "$@" || rc=$?
      if ((rc != 0)); then failed+=("$name (exit $rc)"); fi
      return 0
    }
    tests() {  # tests PRESET: ctest, then the names of the tests that failed
      local rc=0
      ctest --preset "$1" || rc=$?
      if ((rc != 0)) && [[ -f build/$1/Testing/Temporary/LastTestsFailed.log ]]; then
        local t
        while IFS= read -r t; do failed_tests+=("$1: ${t#*:}"); done <"build/$1/Testing/Temporary/LastTestsFailed.log"
      fi
      return "$rc"
    }
    log "building host release (unit, HIL on vcan, cross, lint tests)"
    stage "release build" build release
    log "running every test (release)"
    stage "release tests" tests release
    # clang: the same -Werror warning set with a second compiler, on the libraries only
    # (firmware, hal, SocketCAN, simlib with its recorder): the whole tree with clang costs
    # more than the CI budget leaves (README "test", measured there).
    log "building the libraries with clang (preset clang, warnings as errors)"
    stage "clang build" build_clang
    log "building host ASan+UBSan"
    stage "asan build" build asan
    log "running the unit tests under ASan+UBSan (HIL and cross tests run in the release tree only)"
    stage "asan tests" tests asan
    if ((${#failed[@]})); then
      log "FAILED after $(( $(date +%s) - start )) s: ${failed[*]}"
      ((${#failed_tests[@]})) && printf '  failed test: %s\n' "${failed_tests[@]}"
      exit 1
    fi
    log "all tests passed in $(( $(date +%s) - start )) s"
    ;;
  *)
    echo "usage: bash tools/flexarm.sh demo [demo options] | test" >&2
    exit 2
    ;;
esac
