#!/usr/bin/env python3
"""candump -L log of a flexarm-ctl run -> compact replay trace (docs/cross.md "The whole cycle on two boards").

The log is flexarm-ctl's own (can_bridge/ctl/main.cpp LoggingPort): every frame the
controller sent and every frame it received, in the order the controller saw them. The
direction is not in the log; it follows from the COB-ID (the controller sends NMT 0x000,
SYNC 0x080, RPDO1 0x201-0x27F, RPDO2 0x301-0x37F, SDO requests 0x601-0x67F and its heartbeat 0x77F; it
receives everything else). A frame from another master with one of those ids (a fault
scenario) would be mistaken for the controller's own.

Received frames are grouped by WHEN the controller received them, in the controller's
own terms: the key (sync, tx) = number of SYNCs the controller had sent, and frames it had
sent since (and including) the last SYNC (before the first SYNC: all frames sent). In the
cycle phase every group is (k, 1) or (k, 2): the answers to SYNC k, received in cycle k
(after SYNC, or SYNC + master heartbeat). A replay port delivers a group at the first
receive() after the controller reached its key.

Receive bursts: the log's stamps (CLOCK_REALTIME when flexarm-ctl logged the frame) also
tell which frames one Master::receive() got together: frames of one burst are logged
back to back (< 20 us apart), frames of two bursts have a wait between them (ppoll; >= 100
us in the qemu guest). A received frame more than --burst-gap-us (default 50) after the
previous received frame, with no sent frame between them, starts a new group with flag 1
("after a wait"): the replay delivers it only after the platform waited again. This
matters in start-up only, where every wait is one more simulated millisecond (e.g. the
four boot-ups arriving in four waits), and is applied only there; in a cycle all frames
get the SYNC's time, so the frames of one cycle stay one group. It is a
heuristic on wall-clock stamps; the replay's master heartbeats (due on simulated time)
check it.

Outputs (any of):
  --bin FILE     binary trace, little endian:
                 "FXTR" u16 version=1 u16 0 u32 n_groups u32 n_frames
                 n_groups x {u32 sync, u16 tx, u8 count, u8 flags}  (8 bytes)
                 n_frames x {u16 id, u8 len, u8 flags=0, u8 data[8]}  (12 bytes)
  --header FILE  the same as a C++ header (constexpr arrays in flexarm::trace)
  --tx FILE      the frames the controller sent, one "III#DATA" line each (the reference
                 that a replay's output is compared with)
"""
import argparse
import re
import struct
import sys

LINE = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)\s*$")


def is_controller_tx(cob):
    return (cob in (0x000, 0x080, 0x77F) or 0x201 <= cob <= 0x27F or 0x301 <= cob <= 0x37F
            or 0x601 <= cob <= 0x67F)


def parse(path):
    frames = []  # (tx?, id, bytes)
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            m = LINE.match(line)
            if not m:
                sys.exit(f"{path}:{n}: not a classical candump -L frame: {line!r}")
            cob = int(m.group(3), 16)
            data = bytes.fromhex(m.group(4))
            if len(data) > 8:
                sys.exit(f"{path}:{n}: more than 8 data bytes")
            frames.append((float(m.group(1)), is_controller_tx(cob), cob, data))
    return frames


def group(frames, burst_gap_s, cycle_bursts=False):
    syncs, tx_since = 0, 0
    groups = []  # [sync, tx, [(id, data)], flags]
    txs = []
    last_rx = None  # stamp of the previous received frame, None after a sent one
    for t, tx, cob, data in frames:
        if tx:
            last_rx = None
            txs.append((cob, data))
            if cob == 0x080:
                syncs += 1
                tx_since = 1
            else:
                tx_since += 1
            continue
        same_key = bool(groups) and groups[-1][0] == syncs and groups[-1][1] == tx_since
        # Bursts matter only before the first SYNC (start-up: one wait = one more simulated
        # millisecond); in a cycle every frame gets the SYNC's time, so a cycle's frames
        # stay one group (a smaller trace).
        new_burst = (syncs == 0 or cycle_bursts) and last_rx is not None and t - last_rx > burst_gap_s
        last_rx = t
        if same_key and not new_burst and len(groups[-1][2]) < 255:
            groups[-1][2].append((cob, data))
        else:
            if tx_since > 0xFFFF:
                sys.exit("more than 65535 frames sent without a SYNC")
            groups.append([syncs, tx_since, [(cob, data)], 1 if (same_key and new_burst) else 0])
    return groups, txs


def frame_text(cob, data):
    return f"{cob:03X}#{data.hex().upper()}"


def write_bin(path, groups):
    n_frames = sum(len(g[2]) for g in groups)
    out = bytearray(b"FXTR" + struct.pack("<HHII", 1, 0, len(groups), n_frames))
    for s, t, fr, fl in groups:
        out += struct.pack("<IHBB", s, t, len(fr), fl)
    for s, t, fr, fl in groups:
        for cob, data in fr:
            out += struct.pack("<HBB", cob, len(data), 0) + data.ljust(8, b"\0")
    with open(path, "wb") as f:
        f.write(out)


def write_header(path, groups, source):
    n_frames = sum(len(g[2]) for g in groups)
    w = []
    w.append("// Generated by tools/trace/candump_to_trace.py from " + source + "; do not edit.")
    w.append("// Received frames grouped by (SYNCs sent, frames sent since the last SYNC):")
    w.append("// docs/cross.md \"The trace\".")
    w.append("#pragma once")
    w.append("#include \"flexarm/hal/trace_can_port.hpp\"")
    w.append("namespace flexarm::trace {")
    w.append(f"inline constexpr hal::TraceGroup kGroups[{len(groups)}] = {{")
    for s, t, fr, fl in groups:
        w.append(f"{{{s},{t},{len(fr)},{fl}}},")
    w.append("};")
    w.append(f"inline constexpr hal::TraceFrame kFrames[{n_frames}] = {{")
    for s, t, fr, fl in groups:
        for cob, data in fr:
            d = ",".join(f"0x{b:02X}" for b in data.ljust(8, b"\0"))
            w.append(f"{{0x{cob:03X},{len(data)},0,{{{d}}}}},")
    w.append("};")
    w.append("}  // namespace flexarm::trace")
    with open(path, "w") as f:
        f.write("\n".join(w) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--bin")
    ap.add_argument("--header")
    ap.add_argument("--tx")
    ap.add_argument("--burst-gap-us", type=float, default=50.0)
    ap.add_argument("--cycle-bursts", action="store_true",
                    help="keep the receive bursts in the cycles too (the cycle then polls once per burst, "
                         "as in the HIL run: same frames, more work per cycle)")
    a = ap.parse_args()
    frames = parse(a.log)
    groups, txs = group(frames, a.burst_gap_us * 1e-6, a.cycle_bursts)
    if a.bin:
        write_bin(a.bin, groups)
    if a.header:
        write_header(a.header, groups, a.log.split("/")[-1])
    if a.tx:
        with open(a.tx, "w") as f:
            for cob, data in txs:
                f.write(frame_text(cob, data) + "\n")
    n_rx = sum(len(g[2]) for g in groups)
    syncs = sum(1 for c, _ in txs if c == 0x080)
    first_sync = next((i for i, g in enumerate(groups) if g[0] > 0), len(groups))
    split = sum(g[3] for g in groups[:first_sync])
    print(f"candump_to_trace: {len(frames)} frames: {len(txs)} sent ({syncs} SYNC), {n_rx} received "
          f"in {len(groups)} groups ({split} start-up groups after a wait)", file=sys.stderr)


if __name__ == "__main__":
    main()
