#!/usr/bin/env bash
# clang-tidy on the given files (the pre-commit hook passes the changed ones), with the
# repository's .clang-tidy, through a build tree's compile_commands.json
# (FLEXARM_BUILD_DIR, default build/release). A header is checked through the translation
# units of tools/lint/lint-files.sh (HeaderFilterRegex), a source file that is not in the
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
tus=()
for f in "$@"; do
  case $f in
    firmware/include/*|hal/include/*) tus+=("${lint_firmware_hal_tus[@]}") ;;
    *.cpp)
      if grep -qF "\"$root/$f\"" "$build/compile_commands.json"; then tus+=("$f")
      else echo "clang-tidy-changed: $f is not in the compile database, skipped"; fi ;;
  esac
done
((${#tus[@]})) || exit 0
mapfile -t tus < <(printf '%s\n' "${tus[@]}" | sort -u)
exec "$tidy" -p "$build" --quiet "${tus[@]}"
