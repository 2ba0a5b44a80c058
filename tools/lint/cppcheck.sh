#!/usr/bin/env bash
# cppcheck (Debian 2.10) over firmware/, hal/, can_bridge/src and plant_sim/src.
#   tools/lint/cppcheck.sh BUILD_DIR     (BUILD_DIR/compile_commands.json: flags, -I, -D)
# The TU list is explicit (tools/lint/lint-files.sh). cppcheck is given the project's
# include directories but not Eigen's or the system's (its -isystem entries are not
# imported): third-party headers are treated as unknown code, which is cppcheck's
# recommended use; tools/lint/cppcheck-suppressions.txt covers what remains of them.
# Exit 1 on any finding. CTest lint.cppcheck (tests/unit/lint).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:?usage: cppcheck.sh BUILD_DIR}
build=$(cd "$build" && pwd)
# shellcheck source=tools/lint/lint-files.sh
source "$root/tools/lint/lint-files.sh"
cd "$root"
filters=()
for f in "${lint_firmware_hal_tus[@]}" "${lint_host_tus[@]}"; do
  [[ -f "$f" ]] || { echo "cppcheck.sh: listed TU $f does not exist" >&2; exit 1; }
  filters+=("--file-filter=$root/$f")  # absolute, like the project file's paths
done
cache="$build/lint/cppcheck"
mkdir -p "$cache"
cppcheck --version
cppcheck --project="$build/compile_commands.json" "${filters[@]}" \
  --enable=warning,performance,portability --std=c++20 --inline-suppr \
  --suppressions-list="$root/tools/lint/cppcheck-suppressions.txt" \
  --error-exitcode=1 --quiet -j "${FLEXARM_LINT_JOBS:-2}" --cppcheck-build-dir="$cache" \
  --template='{file}:{line}:{column}: {severity}: {message} [{id}]'
echo "cppcheck: ${#filters[@]} translation units clean"
