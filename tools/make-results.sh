#!/usr/bin/env bash
# Regenerates the figures and tables of docs/results.md:
#   bash tools/make-results.sh [OUT_DIR]      (default out/results; needs a release build)
# Runs the four Sec. IV.C scenarios in both profiles, Fig. 7 both as the paper's method
# (fig7) and with flexarm's CoM anticipation (fig7-com, fig7-anticipate), plots into
# docs/figures/ for the robust ones, prints the summary table in Markdown, runs the four
# sweeps (extension c = 0.3, paper's method, c = 1, the fold planner) and the Monte Carlo
# of fig7-com and fig7 (docs/figures/montecarlo.png).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
sim=$root/build/release/tools/flexarm_sim/flexarm-sim
out=${1:-$root/out/results}
[[ -x $sim ]] || { echo "make-results: build first: cmake --preset release && cmake --build --preset release" >&2; exit 1; }
mkdir -p "$out" "$root/docs/figures"
for profile in robust paper; do
  for fig in fig3 fig4 fig6 fig7 fig7-com fig7-anticipate; do
    "$sim" "$fig" --profile "$profile" --out "$out/$fig-$profile" --plot -q || true  # paper runs fault (exit 3)
  done
done
for fig in fig3 fig4 fig6 fig7 fig7-com fig7-anticipate; do
  for p in "$out/$fig-robust"/fig_*.png; do cp "$p" "$root/docs/figures/$fig-$(basename "$p")"; done
done
# The Markdown table: the one formatter of a run's summary (flexarm-sim summary, recorder.cpp).
runs=()
for profile in robust paper; do
  for fig in fig3 fig4 fig6 fig7 fig7-com fig7-anticipate; do runs+=("$out/$fig-$profile"); done
done
"$sim" summary --format markdown "${runs[@]}"
lengths=0.016,0.02,0.024,0.028,0.032,0.036,0.04,0.05,0.06,0.08,0.1,0.125,0.15,0.175,0.2
"$sim" sweep --scenario fig7-com --lengths "$lengths" --durations 3.5,9 --out "$out/sweep-robust"
"$sim" sweep --scenario fig7 --lengths "$lengths" --durations 3.5,9 --out "$out/sweep-paper-method"
"$sim" sweep --scenario fig7-anticipate --lengths "$lengths" --durations 3.5,9 --out "$out/sweep-anticipate"
"$sim" sweep --scenario fold-planner --lengths "$lengths" --durations 3.5,9 --workers 1 --out "$out/sweep-fold-planner"
for fig in fig7-com fig7; do
  "$sim" sweep --monte-carlo 200 --seed 1 --scenario "$fig" --no-progress --out "$out/montecarlo-$fig"
done
/usr/bin/python3 "$root/tools/plot_run.py" --montecarlo "$root/docs/figures/montecarlo.png" \
  "$out/montecarlo-fig7-com" "$out/montecarlo-fig7"
echo "tables: $out/sweep-robust/sweep.md $out/sweep-paper-method/sweep.md $out/sweep-anticipate/sweep.md $out/sweep-fold-planner/sweep.md"
echo "Monte Carlo: $out/montecarlo-fig7-com/montecarlo.md $out/montecarlo-fig7/montecarlo.md"
