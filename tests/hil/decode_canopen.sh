#!/usr/bin/env bash
# Decode a dumpcap capture of one CANopen control cycle with tshark (on the host) and
# check that every expected CANopen frame type is there, in order.
#   decode_canopen.sh CAPTURE.pcapng
set -euo pipefail
cap=${1:?usage: decode_canopen.sh CAPTURE.pcapng}
command -v tshark >/dev/null || { echo "decode_canopen: tshark not installed (apt-get install tshark)" >&2; exit 1; }
[[ -s $cap ]] || { echo "decode_canopen: no capture at $cap (did hil.socketcan run?)" >&2; exit 1; }
# tshark warns when run as root; the decode itself is unaffected.
out=$(tshark -r "$cap" -d can.subdissector,canopen -T fields -e can.id -e _ws.col.Info 2>/dev/null)
printf '%s\n' "$out"
expected=(
  $'0x00000000\tNMT: Start remote node'
  $'0x00000080\tSYNC \\[1\\]'
  $'0x00000201\tPDO1 \\(rx\\)'
  $'0x00000202\tPDO1 \\(rx\\)'
  $'0x00000203\tPDO1 \\(rx\\)'
  $'0x00000181\tPDO1 \\(tx\\)'
  $'0x00000182\tPDO1 \\(tx\\)'
  $'0x00000183\tPDO1 \\(tx\\)'
  $'0x00000701\tNMT Error Control: Operational'
  $'0x00000702\tNMT Error Control: Operational'
  $'0x00000703\tNMT Error Control: Operational'
  $'0x00000081\tEMCY'
  $'0x00000601\tDefault-SDO \\(rx\\): Initiate upload request'
  $'0x00000581\tDefault-SDO \\(tx\\): Initiate upload response'
  $'0x00000080\tSYNC \\[2\\]'
)
mapfile -t lines <<<"$out"
fail=0
if ((${#lines[@]} != ${#expected[@]})); then
  echo "decode_canopen: expected ${#expected[@]} frames, capture has ${#lines[@]}" >&2; fail=1
fi
for i in "${!expected[@]}"; do
  line=${lines[i]:-}
  # can.id may print as 0x00000080 or 0x080 depending on the tshark version: normalise.
  id=${line%%$'\t'*}; info=${line#*$'\t'}
  want_id=${expected[i]%%$'\t'*}; want_info=${expected[i]#*$'\t'}
  if ((id != want_id)) || ! [[ $info =~ ^$want_info ]]; then
    echo "decode_canopen: frame $((i + 1)): got '$line', want '$want_id  $want_info'" >&2; fail=1
  fi
done
((fail == 0)) && echo "decode_canopen: all ${#expected[@]} CANopen frames decoded as expected"
exit "$fail"
