#!/usr/bin/env bash
# clang-tidy (Debian 14) with the repository's .clang-tidy over the firmware and hal
# translation units (explicit list: tools/lint/lint-files.sh); headers under
# firmware/include and hal/include are checked through them (HeaderFilterRegex).
#   tools/lint/clang-tidy.sh BUILD_DIR     (BUILD_DIR/compile_commands.json)
# Every finding is an error (WarningsAsErrors: '*'). CTest lint.clang_tidy.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:?usage: clang-tidy.sh BUILD_DIR}
# shellcheck source=tools/lint/lint-files.sh
source "$root/tools/lint/lint-files.sh"
tidy=$(command -v clang-tidy-14 || command -v clang-tidy)
"$tidy" --version | sed -n 2p
cd "$root"
for f in "${lint_firmware_hal_tus[@]}"; do
  [[ -f "$f" ]] || { echo "clang-tidy.sh: listed TU $f does not exist" >&2; exit 1; }
  grep -qF "\"$root/$f\"" "$build/compile_commands.json" ||
    { echo "clang-tidy.sh: $f is not in $build/compile_commands.json" >&2; exit 1; }
done
# Two at a time; each TU's output is kept together and printed on failure.
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%s\0' "${lint_firmware_hal_tus[@]}" |
  xargs -0 -P "${FLEXARM_LINT_JOBS:-2}" -I{} sh -c \
    '"$1" -p "$2" --quiet "$3" >"$4/$(echo "$3" | tr / _).log" 2>&1 || touch "$4/$(echo "$3" | tr / _).failed"' \
    _ "$tidy" "$build" {} "$out" || true
status=0
for f in "${lint_firmware_hal_tus[@]}"; do
  key=$(echo "$f" | tr / _)
  if [[ -e "$out/$key.failed" ]]; then
    echo "---- clang-tidy: $f"
    grep -v -E '^[0-9]+ warnings? (and [0-9]+ errors? )?generated\.$|^Suppressed [0-9]+ warnings|^Use -header-filter|NOLINT' "$out/$key.log" || true
    status=1
  fi
done
[[ $status -eq 0 ]] && echo "clang-tidy: ${#lint_firmware_hal_tus[@]} translation units clean"
exit $status
