#!/usr/bin/env bash
# Every first-party C++ file is in the repository's .clang-format style (clang-format 14,
# Debian): exit 1 and name the files that are not, with the command that fixes them.
# CTest lint.clang_format; the pre-commit hook formats changed files.
#   tools/lint/clang-format-check.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$root"
fmt=$(command -v clang-format-14 || command -v clang-format) ||
  { echo "clang-format not installed (tools/setup.sh)"; exit 77; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h')
else
  mapfile -t files < <(find firmware hal can_bridge plant_sim tools tests \
    \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) -not -path '*/build/*' | sort)
fi
[[ ${#files[@]} -gt 0 ]] || { echo "clang-format-check: no C++ files found under $root" >&2; exit 1; }
bad=()
for f in "${files[@]}"; do
  "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [[ ${#bad[@]} -gt 0 ]]; then
  echo "clang-format: ${#bad[@]} of ${#files[@]} files are not formatted; fix with:"
  printf '  %s -i %s\n' "$fmt" "${bad[@]}"
  exit 1
fi
echo "clang-format: ${#files[@]} files formatted ($("$fmt" --version))"
