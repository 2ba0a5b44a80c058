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
    log "building host release (unit, HIL on vcan, cross, lint tests)"
    build release
    log "running every test (release)"
    ctest --preset release
    log "building host ASan+UBSan"
    build asan
    log "running the unit tests under ASan+UBSan (HIL and cross tests run in the release tree only)"
    ctest --preset asan
    log "all tests passed in $(( $(date +%s) - start )) s"
    ;;
  *)
    echo "usage: bash tools/flexarm.sh demo [demo options] | test" >&2
    exit 2
    ;;
esac
