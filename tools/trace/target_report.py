#!/usr/bin/env python3
"""Compare a board's trace replay with the host replay and the HIL run; write the report.

  target_report.py --board B --scalar S --qemu-out FILE --host-tx FILE --hil-tx FILE
                   --elf FILE --json OUT [--size arm-none-eabi-size] [--nm arm-none-eabi-nm]

--qemu-out is the image's semihosting output ("TX III#DATA" per frame sent, "CY TOTAL
RECEIVE MONITOR ESTIMATE LAW TRANSMIT OTHER" instructions per cycle and phase,
"flexarm target: key=value ..." lines). Frames are split into
cycles at every SYNC (cycle 0 = start-up, before the first SYNC). Checks:
  - board frames == host frames (same scalar), cycle by cycle (identical_cycles);
  - torque against the double controller that produced the trace (HIL): per cycle, the
    largest |difference| of the three RPDO1 target torques (int16, CAN LSB = 1 per mille
    of rated torque = 1e-5 Nm, the raw 0x6071 value) as a log2 histogram, max, p99, mean.
Exit 1 if the board and the host differ in any cycle, the image reported a fault, an
overrun, less than 10 s of SysTick time with the cycle attached, a second pass that
differs from the first, phases that do not add up to the total, or the report lacks a
key of REQUIRED_KEYS.
"""
import argparse
import json
import re
import subprocess
import sys


# The cycle's phases in the order of the "CY" line (fw::CycleSection; "other" is the
# runner's own work between them).
PHASES = ("receive", "monitor", "estimate", "law", "transmit", "other")
# Keys every report has (issue 9), with the per-phase ones.
REQUIRED_KEYS = ("board", "scalar", "cycles", "identical_cycles", "max_instructions_per_cycle",
                 "p99_instructions_per_cycle", "mean_instructions_per_cycle", "text_bytes",
                 "stack_high_water_bytes", "instructions_per_phase", "overruns", "simulated_ms")
MIN_SIMULATED_MS = 10000
# A core that retires one instruction per clock would need this fraction of the 1 ms period.
CLOCKS_MHZ = (168, 72)


def stats(vals):
    sv = sorted(vals)
    return {"max": sv[-1] if sv else None, "p99": pct(sv, 99),
            "mean": round(sum(sv) / len(sv), 1) if sv else None}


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
    cy = [[int(x) for x in l.split()[1:]] for l in raw if l.startswith("CY ")]
    instr = [c[0] for c in cy]
    bad_phase_lines = [i for i, c in enumerate(cy) if len(c) != 1 + len(PHASES) or sum(c[1:]) != c[0]]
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
        "mark_cost_instructions": int(info.get("mark_cost_instructions", -1)),
        "instructions_per_phase": {ph: stats([c[1 + k] for c in cy if len(c) > 1 + k]) for k, ph in enumerate(PHASES)},
        "fraction_of_1ms_if_one_instruction_per_clock": {
            f"{mhz}MHz": {"max": round(si[-1] / (mhz * 1000.0), 4) if si else None,
                          "mean": round(sum(si) / len(si) / (mhz * 1000.0), 4) if si else None}
            for mhz in CLOCKS_MHZ},
        "overruns": int(info.get("overruns_total", -1)),
        "simulated_ms": int(info.get("ticks_cycling", -1)),
        "pass2_identical": info.get("pass2_identical") == "1",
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
    problems = []
    if first_diff is not None:
        problems.append(f"board != host from cycle {first_diff}")
    if rep["fault"] != "none":
        problems.append(f"fault {rep['fault']}")
    if rep["overruns"] != 0:
        problems.append(f"{rep['overruns']} overruns")
    if rep["simulated_ms"] < MIN_SIMULATED_MS:
        problems.append(f"only {rep['simulated_ms']} ms of SysTick time with the cycle (< {MIN_SIMULATED_MS})")
    if not rep["pass2_identical"]:
        problems.append("pass 2 sent other frames than pass 1")
    if not cy or bad_phase_lines:
        problems.append(f"per-phase counts missing or not adding up ({len(bad_phase_lines)} cycles)")
    missing = [k for k in REQUIRED_KEYS if rep.get(k) is None]
    missing += [f"instructions_per_phase.{ph}.{s}" for ph in PHASES for s in ("max", "p99", "mean")
                if rep["instructions_per_phase"].get(ph, {}).get(s) is None]
    if missing:
        problems.append(f"report keys missing: {', '.join(missing)}")
    if problems:
        print(f"FAIL: {a.board} {a.scalar}: " + "; ".join(problems), file=sys.stderr)
        return 1
    print(f"PASS: {a.board} {a.scalar}: {rep['identical_cycles']} of {rep['cycles']} cycles bit-identical to the host")
    return 0


if __name__ == "__main__":
    sys.exit(main())
