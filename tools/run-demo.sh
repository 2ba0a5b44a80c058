#!/usr/bin/env bash
# The main job. Until the hardware-in-the-loop demo lands, it runs the offline
# closed-loop simulation of the high-speed momentum-conservation run (paper Fig. 7)
# and writes its plots. Options: --scenario NAME --profile robust|paper --out DIR
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
scenario=fig7
profile=robust
out=""
while (($#)); do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --profile) profile=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,5p' "$0"; exit 0 ;;
    *) echo "run-demo: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
out=${out:-$root/out/$scenario-$profile}
sim=$root/build/release/tools/flexarm_sim/flexarm-sim
[[ -x $sim ]] || { echo "run-demo: $sim not built (run: bash tools/flexarm.sh demo)" >&2; exit 1; }
"$sim" "$scenario" --profile "$profile" --out "$out" --plot
echo "plots and data: $out"
