#!/usr/bin/env python3
"""Compare a board's trace replay with the host replay and the HIL run; write the report.

  target_report.py --board B --scalar S --qemu-out FILE --host-tx FILE --hil-tx FILE
                   --elf FILE --json OUT [--size arm-none-eabi-size] [--nm arm-none-eabi-nm]

--qemu-out is the image's semihosting output ("TX III#DATA" per frame sent, "CY N"
instructions per cycle, "flexarm target: key=value ..." lines). Frames are split into
cycles at every SYNC (cycle 0 = start-up, before the first SYNC). Checks:
  - board frames == host frames (same scalar), cycle by cycle (identical_cycles);
  - torque against the double controller that produced the trace (HIL): per cycle, the
    largest |difference| of the three RPDO1 target torques (int16, CAN LSB = 1 per mille
    of rated torque = 1e-5 Nm, the raw 0x6071 value) as a log2 histogram, max, p99, mean.
Exit 1 if the board and the host differ in any cycle, or the image reported a fault.
"""
import argparse
import json
import re
import subprocess
import sys


def cycles_of(lines):
    out, cur = [], []
    for l in lines:
        if l.startswith("080#"):
            out.append(cur)
            cur = []
        cur.append(l)
    out.append(cur)
    return out


def torques(cycle):
    t = {}
    for l in cycle:
        cob = int(l[:3], 16)
        if 0x201 <= cob <= 0x203:
            d = bytes.fromhex(l[4:])
            if len(d) >= 2:
                t[cob - 0x200] = int.from_bytes(d[:2], "little", signed=True)
    return t


def pct(sorted_vals, p):
    if not sorted_vals:
        return 0
    k = min(len(sorted_vals) - 1, int(round(p / 100.0 * (len(sorted_vals) - 1))))
    return sorted_vals[k]


def main():
    ap = argparse.ArgumentParser()
    for a in ("--board", "--scalar", "--qemu-out", "--host-tx", "--hil-tx", "--elf", "--json"):
        ap.add_argument(a, required=True)
    ap.add_argument("--size", default="arm-none-eabi-size")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    a = ap.parse_args()

    raw = open(a.qemu_out, errors="replace").read().splitlines()
    board_tx = [l[3:].strip() for l in raw if l.startswith("TX ")]
    instr = [int(l.split()[1]) for l in raw if l.startswith("CY ")]
    info = {}
    for l in raw:
        if l.startswith("flexarm target:"):
            for kv in re.findall(r"(\w+)=(\S+)", l):
                info[kv[0]] = kv[1]
    host_tx = [l.strip() for l in open(a.host_tx)]
    hil_tx = [l.strip() for l in open(a.hil_tx)]

    b, h, d = cycles_of(board_tx), cycles_of(host_tx), cycles_of(hil_tx)
    n = max(len(b), len(h))
    identical = sum(1 for i in range(min(len(b), len(h))) if b[i] == h[i])
    first_diff = next((i for i in range(n) if i >= len(b) or i >= len(h) or b[i] != h[i]), None)

    diffs = []
    for i in range(min(len(b), len(d))):
        tb, td = torques(b[i]), torques(d[i])
        common = set(tb) & set(td)
        if common:
            diffs.append(max(abs(tb[j] - td[j]) for j in common))
    ds = sorted(diffs)
    hist = {}
    for v in diffs:
        key = "0" if v == 0 else f"{1 << (v.bit_length() - 1)}-{(1 << v.bit_length()) - 1}"
        hist[key] = hist.get(key, 0) + 1
    hist = dict(sorted(hist.items(), key=lambda kv: int(kv[0].split("-")[0])))

    si = sorted(instr)
    text = data = bss = trace_bytes = None
    try:
        out = subprocess.run([a.size, a.elf], check=True, capture_output=True, text=True).stdout.splitlines()
        text, data, bss = (int(x) for x in out[1].split()[:3])
        nm = subprocess.run([a.nm, "-S", "-C", a.elf], check=True, capture_output=True, text=True).stdout
        trace_bytes = sum(int(l.split()[1], 16) for l in nm.splitlines()
                          if "flexarm::trace::" in l and len(l.split()) >= 4)
    except (OSError, subprocess.CalledProcessError, IndexError, ValueError) as e:
        print(f"target_report: size/nm failed: {e}", file=sys.stderr)

    rep = {
        "board": a.board,
        "scalar": a.scalar,
        "cycles": len(b) - 1,
        "identical_cycles": identical - 1 if identical > 0 else 0,  # cycle 0 = start-up
        "startup_identical": bool(b and h and b[0] == h[0]),
        "first_differing_cycle": first_diff,
        "frames_sent": len(board_tx),
        "max_instructions_per_cycle": si[-1] if si else None,
        "p99_instructions_per_cycle": pct(si, 99),
        "mean_instructions_per_cycle": round(sum(si) / len(si), 1) if si else None,
        "min_instructions_per_cycle": si[0] if si else None,
        "instruction_resolution": 40,
        "overruns": int(info.get("overruns", -1)),
        "text_bytes": text,
        "text_bytes_without_trace": text - trace_bytes if text is not None and trace_bytes else None,
        "trace_bytes": trace_bytes,
        "data_bytes": data,
        "bss_bytes": bss,
        "stack_high_water_bytes": int(info["stack_high_water_bytes"]) if "stack_high_water_bytes" in info else None,
        "fault": info.get("fault"),
        "torque_vs_double_lsb": {
            "cycles_compared": len(diffs),
            "max": ds[-1] if ds else None,
            "p99": pct(ds, 99),
            "mean": round(sum(ds) / len(ds), 3) if ds else None,
            "histogram": hist,
        },
    }
    with open(a.json, "w") as f:
        json.dump(rep, f, indent=2)
        f.write("\n")
    print(json.dumps(rep, indent=2))
    ok = first_diff is None and rep["fault"] == "none"
    if not ok:
        print(f"FAIL: board != host from cycle {first_diff}, or fault {rep['fault']}", file=sys.stderr)
        return 1
    print(f"PASS: {a.board} {a.scalar}: {rep['identical_cycles']} of {rep['cycles']} cycles bit-identical to the host")
    return 0


if __name__ == "__main__":
    sys.exit(main())
