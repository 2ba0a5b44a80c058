#!/usr/bin/env bash
# clang-tidy on the given files (the pre-commit hook passes the changed ones) through a
# build tree's compile_commands.json (FLEXARM_BUILD_DIR, default build/release), in the
# profile of each file (tools/lint/clang-tidy.sh: embedded = the repository's .clang-tidy,
# host = tools/lint/clang-tidy-host.yaml). A firmware/hal header is checked through the
# embedded translation units (HeaderFilterRegex); a source file that is not in the
# compile database is skipped with a note.
#   tools/lint/clang-tidy-changed.sh FILE...
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${FLEXARM_BUILD_DIR:-$root/build/release}
[[ -f $build/compile_commands.json ]] ||
  { echo "clang-tidy-changed: no $build/compile_commands.json (configure first: cmake --preset release)" >&2; exit 1; }
tidy=$(command -v clang-tidy-14 || command -v clang-tidy)
# shellcheck source=tools/lint/lint-files.sh
source "$root/tools/lint/lint-files.sh"
cd "$root"
embedded=() host=()
for f in "$@"; do
  case $f in
    firmware/include/*|hal/include/*|plant_sim/canopen_slave/include/*) mapfile -t -O "${#embedded[@]}" embedded < <(lint_tus "$build" embedded) ;;
    *.cpp)
      if ! grep -qF "\"$root/$f\"" "$build/compile_commands.json"; then
        echo "clang-tidy-changed: $f is not in the compile database, skipped"
      elif [[ $f == firmware/* || $f == hal/* || $f == plant_sim/canopen_slave/* || $f == tests/unit/lint/all_headers.cpp ]]; then
        embedded+=("$f")
      else
        host+=("$f")
      fi ;;
  esac
done
status=0
if ((${#embedded[@]})); then
  mapfile -t embedded < <(printf '%s\n' "${embedded[@]}" | sort -u)
  "$tidy" -p "$build" --quiet "${embedded[@]}" || status=1
fi
if ((${#host[@]})); then
  mapfile -t host < <(printf '%s\n' "${host[@]}" | sort -u)
  "$tidy" -p "$build" --quiet --config-file="$root/tools/lint/clang-tidy-host.yaml" "${host[@]}" || status=1
fi
exit $status
