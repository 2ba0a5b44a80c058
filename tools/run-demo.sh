#!/usr/bin/env bash
# The main job: the hardware-in-the-loop demo. The firmware's 1 kHz cycle (flexarm-ctl)
# talks CANopen over a real SocketCAN vcan to a separate plant process (flexarm-plant:
# MuJoCo behind three emulated CiA 402 drives and the strain gauge), in lock-step, for
# the high-speed momentum-conservation run (Fig. 7) with flexarm's CoM anticipation
# (fig7-com, docs/interpretation.md 2.9) by default: the one that crosses the fold once
# with the least base deflection; fig7 is the paper's method alone. The vcan
# comes from tools/with-vcan: the host's own if its kernel has vcan, else a
# user-mode-linux guest. Prints the summary and where the plots and the bus log are.
#   tools/run-demo.sh [--scenario fig3|fig4|fig6|fig7|fig7-com|fig7-anticipate|FILE.toml]
#                     [--profile robust|paper] [--out DIR] [--offline]
# --offline runs the same scenario in flexarm-sim instead (no CAN).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${FLEXARM_BUILD_DIR:-$root/build/release}
scenario=fig7-com
profile=robust
out=""
offline=0
while (($#)); do
  case "$1" in
    --scenario) scenario=${2:?--scenario needs a value}; shift 2 ;;
    --profile) profile=${2:?--profile needs a value}; shift 2 ;;
    --out) out=${2:?--out needs a value}; shift 2 ;;
    --offline) offline=1; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run-demo: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
case "$profile" in robust|paper) ;; *) echo "run-demo: --profile must be robust or paper, not '$profile'" >&2; exit 2 ;; esac
out=${out:-$root/out/demo-$(basename "${scenario%.toml}")-$profile}
for b in tools/flexarm_sim/flexarm-sim can_bridge/ctl/flexarm-ctl plant_sim/app/flexarm-plant; do
  [[ -x $build/$b ]] || { echo "run-demo: $build/$b is not built (run: bash tools/flexarm.sh demo)" >&2; exit 1; }
done
rm -rf "$out"
mkdir -p "$out"
rc=0
if ((offline)); then
  "$build/tools/flexarm_sim/flexarm-sim" "$scenario" --profile "$profile" --out "$out" -q || rc=$?
else
  echo "run-demo: HIL, scenario $scenario, profile $profile: flexarm-ctl and flexarm-plant in lock-step on a vcan (tools/with-vcan: the host's vcan, else a qemu guest)"
  "$root/tools/with-vcan" --timeout 1200 -- "$root/tools/hil-session.sh" "$build" "$out" "$scenario" "$profile" || rc=$?
fi
if [[ -f $out/summary.json ]]; then
  /usr/bin/python3 "$root/tools/plot_run.py" "$out" --panels abcde >/dev/null 2>&1 ||
    echo "run-demo: plotting failed (python3-matplotlib missing?); data are in $out" >&2
  # The demo's rows: the one formatter of a run's summary (flexarm-sim summary, recorder.cpp).
  "$build/tools/flexarm_sim/flexarm-sim" summary --format rows "$out"
fi
echo
echo "  outputs:  $out"
ls "$out"/fig_*.png >/dev/null 2>&1 && echo "  plots:    $(cd "$out" && ls fig_*.png | tr '\n' ' ')"
[[ -f $out/candump.log ]] && echo "  bus log:  $out/candump.log ($(wc -l <"$out/candump.log") frames, candump -l format; replay with canplayer)"
[[ -f $out/ctl.json ]] && echo "  cycle:    $out/ctl.json (cycles, overruns, SYNC-to-command latency)"
exit "$rc"
