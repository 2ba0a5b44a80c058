#!/usr/bin/env bash
# Benchmarks (docs/benchmarks.md): builds the release preset's benchmark targets, runs
# flexarm-bench with 5 repetitions (mean/median/stddev/cv only), then counts the
# instructions of one control step with callgrind (repeatable, unlike the timings).
#   bash tools/bench.sh [extra flexarm-bench options, e.g. --benchmark_filter=ControlStep]
# Environment: FLEXARM_BENCH_BUILD=<dir> uses an existing release tree instead of the
# preset's build/release (configured with -DCMAKE_BUILD_TYPE=Release if needed).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs=${FLEXARM_JOBS:-$(nproc)}
if [[ -n "${FLEXARM_BENCH_BUILD:-}" ]]; then
  build=$FLEXARM_BENCH_BUILD
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
else
  build=$root/build/release
  cmake --preset release >/dev/null
fi
cmake --build "$build" -j "$jobs" --target flexarm-bench flexarm-step-count
bin=$build/tools/bench

echo "== flexarm-bench ($(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
"$bin/flexarm-bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true "$@"

echo
echo "== callgrind: instructions (Ir) per control_step, inclusive of everything it calls"
if ! command -v valgrind >/dev/null; then
  echo "valgrind not installed (apt-get install valgrind): instruction counts skipped"
  exit 0
fi
# Ir of N steps, collected only inside the outer fw::control_step overload (the one that
# evaluates the model and calls the inner overload; set-up steps included, the same in
# both runs): the difference between N = 2000 and N = 1000 is exactly 1000 steps.
# --toggle-collect toggles collection at every entry and exit of a matching function, so
# the pattern must match the outer overload alone: its demangled name ends in
# "...tag::Time>::type)" (the time argument, Time_s<S>), while the inner overload's ends in
# "ModelTerms<double> const&)" and its lambda's in "() const". The former pattern
# '*control_step<double>*' matched all three, so collection was off inside the inner
# overload and only the model evaluation was counted (1450 / 1125 instead of 2176 / 1905).
ir() {  # ir <scalar> <region> <N>
  local out
  out=$(mktemp)
  # The time argument is Time_s<S>, which demangles as "...tag::Time>::type)"; the
  # inner overload ends in "ModelTerms<S> const&)" and its lambda in "() const".
  local family=$1
  [[ $1 == fixed ]] && family=flexarm::fw::FixedPoint
  local pattern="*control_step<$family>(*tag::Time>::type)"
  valgrind --tool=callgrind --toggle-collect="$pattern" --callgrind-out-file="$out" \
    "$bin/flexarm-step-count" "$1" "$2" "$3" >/dev/null 2>&1
  awk '/^totals:/ {print $2}' "$out"
  rm -f "$out"
}
printf '%-32s %12s\n' "step" "Ir/step"
for s in double float fixed; do
  for r in outside inside; do
    a=$(ir "$s" "$r" 1000)
    b=$(ir "$s" "$r" 2000)
    if [[ -z "$a" || -z "$b" || "$a" -eq 0 ]]; then
      echo "callgrind collected nothing for control_step<$s>: the --toggle-collect pattern matched no function" >&2
      exit 1
    fi
    printf '%-32s %12d\n' "control_step<$s>/$r" $(( (b - a) / 1000 ))
  done
done
