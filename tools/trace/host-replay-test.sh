#!/usr/bin/env bash
# CTest driver (target.host_replay_double): the host replay with S = double must send
# exactly the frames flexarm-ctl sent when it recorded the trace (docs/cross.md "The whole cycle on two boards").
#   host-replay-test.sh REPLAY_BIN LOG(.xz) OUTDIR
# Writes OUTDIR/{candump.log, trace.fxtr, hil.tx, double.tx, float.tx, fixed.tx}.
set -euo pipefail
replay=$1 log=$2 out=$3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "$out"
case $log in
  *.xz) xz -dc "$log" >"$out/candump.log" ;;
  *) cp "$log" "$out/candump.log" ;;
esac
python3 "$here/candump_to_trace.py" "$out/candump.log" --bin "$out/trace.fxtr" --tx "$out/hil.tx"
for s in double float fixed; do
  "$replay" "$out/trace.fxtr" --scalar "$s" --out "$out/$s.tx"
done
if ! cmp -s "$out/hil.tx" "$out/double.tx"; then
  echo "FAIL: the double replay's frames differ from flexarm-ctl's (first difference):" >&2
  diff "$out/hil.tx" "$out/double.tx" | head -20 >&2
  exit 1
fi
echo "PASS: double replay == flexarm-ctl: $(wc -l <"$out/hil.tx") frames sent, bit for bit"
