#!/usr/bin/env bash
# clang-tidy (Debian 14) over the first-party translation units of the compile database
# (tools/lint/lint-files.sh lint_tus: derived from BUILD_DIR/compile_commands.json, not a
# hand list), in one of two profiles:
#   embedded (default; CTest lint.clang_tidy, label lint): firmware/, hal/,
#            plant_sim/canopen_slave/ and the all-headers TU, with the repository's
#            .clang-tidy (headers under firmware/include and hal/include through them);
#   host     (CTest lint.clang_tidy_host, label lint_all): can_bridge, plant_sim, tools,
#            tests, with tools/lint/clang-tidy-host.yaml (the embedded rules dropped).
#   tools/lint/clang-tidy.sh BUILD_DIR [embedded|host]
# Every finding is an error (WarningsAsErrors: '*'). FLEXARM_LINT_JOBS (2) in parallel.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:?usage: clang-tidy.sh BUILD_DIR [embedded|host]}
profile=${2:-embedded}
# shellcheck source=tools/lint/lint-files.sh
source "$root/tools/lint/lint-files.sh"
tidy=$(command -v clang-tidy-14 || command -v clang-tidy)
"$tidy" --version | sed -n 2p
cd "$root"
[[ -f $build/compile_commands.json ]] || { echo "clang-tidy.sh: no $build/compile_commands.json" >&2; exit 1; }
case $profile in
  embedded) config=() ;;
  host) config=(--config-file="$root/tools/lint/clang-tidy-host.yaml") ;;
  *) echo "clang-tidy.sh: profile must be embedded or host, not '$profile'" >&2; exit 2 ;;
esac
mapfile -t tus < <(lint_tus "$build" "$profile")
((${#tus[@]} > 0)) || { echo "clang-tidy.sh: no $profile translation units in $build/compile_commands.json" >&2; exit 1; }
# Two at a time; each TU's output is kept together and printed on failure.
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export LINT_OUT=$out
start=$SECONDS
printf '%s\0' "${tus[@]}" |
  xargs -0 -P "${FLEXARM_LINT_JOBS:-2}" -I{} sh -c \
    'f=$1; shift; "$@" "$f" >"$LINT_OUT/$(echo "$f" | tr / _).log" 2>&1 || touch "$LINT_OUT/$(echo "$f" | tr / _).failed"' \
    _ {} "$tidy" -p "$build" --quiet "${config[@]}" || true
status=0
for f in "${tus[@]}"; do
  key=$(echo "$f" | tr / _)
  if [[ -e "$out/$key.failed" ]]; then
    echo "---- clang-tidy: $f"
    grep -v -E '^[0-9]+ warnings? (and [0-9]+ errors? )?generated\.$|^Suppressed [0-9]+ warnings|^Use -header-filter|NOLINT' "$out/$key.log" || true
    status=1
  fi
done
[[ $status -eq 0 ]] && echo "clang-tidy ($profile): ${#tus[@]} translation units clean in $((SECONDS - start)) s"
[[ $status -eq 0 ]] || echo "clang-tidy ($profile): findings above; ${#tus[@]} translation units in $((SECONDS - start)) s"
exit $status
