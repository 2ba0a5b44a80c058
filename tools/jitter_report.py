#!/usr/bin/python3
"""Report of tools/jitter.sh: cyclictest next to flexarm-ctl's real-time cycle.

usage: /usr/bin/python3 tools/jitter_report.py DIR

Reads DIR/env.txt, DIR/cyclictest.hist (cyclictest -h: one line per microsecond bin),
DIR/bus.log (candump -L of the run: kernel receive stamps) and DIR/ctl/ctl.json,
DIR/ctl/summary.json (flexarm-ctl). Writes DIR/jitter.json, DIR/jitter.md (the table)
and DIR/jitter.png (both distributions on one axis; needs python3-matplotlib, skipped with
a note when it is missing). Prints the table.
  - cyclictest: wake-up latency of a 1 kHz SCHED_FIFO 80 thread;
  - sync_period_error: |t(SYNC k+1) - t(SYNC k) - 1 ms| on the bus;
  - sync_to_command: SYNC to the last of the three RPDO1 (0x201-0x203) after it, on the bus;
  - compute: flexarm-ctl's newest receive stamp of a cycle to after its command batch.
Exit status: 0, 1 when an input is missing or unreadable.
"""
import json
import os
import sys

KEYS = ("p50_us", "p99_us", "p999_us", "max_us")


def pct(values, p):
    if not values:
        return None
    v = sorted(values)
    return v[min(len(v) - 1, int(p * (len(v) - 1) + 0.5))]


def stats(values):
    d = {k: pct(values, p) for k, p in zip(KEYS, (0.5, 0.99, 0.999, 1.0))}
    d["n"] = len(values)
    return d


def read_env(path):
    env = {}
    with open(path) as f:
        for line in f:
            if "=" in line:
                k, v = line.rstrip("\n").split("=", 1)
                env[k] = v
    return env


def read_hist(path):
    """cyclictest -h output: 'NNNNNN CCCCCC' per microsecond; max and overflows in comments."""
    values, overflows, maxv = [], 0, None
    with open(path) as f:
        for line in f:
            if line.startswith("# Histogram Overflows:"):
                overflows = int(line.split(":")[1].split()[0])
            elif line.startswith("# Max Latencies:"):
                maxv = int(line.split(":")[1].split()[0])
            elif line and line[0].isdigit():
                us, count = line.split()[:2]
                values.extend([int(us)] * int(count))
    return values, overflows, maxv


def read_bus(path):
    """(t_s, id) per line of candump -L: '(1700000000.123456) vcan0 080#01'."""
    frames = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) < 3 or not parts[0].startswith("("):
                continue
            frames.append((float(parts[0][1:-1]), int(parts[2].split("#")[0], 16)))
    return frames


def bus_timing(frames):
    syncs = [t for t, i in frames if i == 0x080]
    period_err = [abs((b - a) - 1e-3) * 1e6 for a, b in zip(syncs, syncs[1:])]
    s2c, cur, last_cmd = [], None, None
    for t, i in frames:
        if i == 0x080:
            if cur is not None and last_cmd is not None:
                s2c.append((last_cmd - cur) * 1e6)
            cur, last_cmd = t, None
        elif 0x201 <= i <= 0x203 and cur is not None:
            last_cmd = t
    if cur is not None and last_cmd is not None:
        s2c.append((last_cmd - cur) * 1e6)
    return syncs, period_err, s2c


def main():
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        return 1
    d = sys.argv[1]
    try:
        env = read_env(os.path.join(d, "env.txt"))
        if os.path.exists(os.path.join(d, "host.txt")):  # with-vcan: the host's load too
            env.update(read_env(os.path.join(d, "host.txt")))
        cyc, cyc_over, cyc_max = read_hist(os.path.join(d, "cyclictest.hist"))
        frames = read_bus(os.path.join(d, "bus.log"))
        with open(os.path.join(d, "ctl", "ctl.json")) as f:
            ctl = json.load(f)
        summary = None
        sp = os.path.join(d, "ctl", "summary.json")
        if os.path.exists(sp):
            with open(sp) as f:
                summary = json.load(f)
    except (OSError, ValueError, IndexError) as e:
        sys.stderr.write(f"jitter_report.py: cannot read the run in {d}: {e}\n")
        return 1
    syncs, period_err, s2c = bus_timing(frames)
    cstat = stats(cyc)
    if cyc_max is not None and cyc_over > 0:
        cstat["max_us"] = cyc_max  # beyond the histogram
    compute = ctl.get("compute_us", {})
    calls = ctl.get("syscalls_per_cycle", {})
    where = env.get("environment", "host")
    out = {
        "environment": where,
        "kernel": env.get("kernel"),
        "cpus": int(env.get("cpus", "0") or 0),
        "load_before": env.get("load_before"),
        "load_after": env.get("load_after"),
        "host_load_before": env.get("host_load_before", env.get("load_before")),
        "host_load_after": env.get("host_load_after", env.get("load_after")),
        "deadlines": ctl.get("deadlines", "cia"),
        "cyclictest": dict(cstat, overflows=cyc_over),
        "sync_period_error": stats(period_err),
        "sync_to_command": stats(s2c),
        "compute": {"p50_us": compute.get("p50"), "p99_us": compute.get("p99"),
                    "p999_us": compute.get("p999"), "max_us": compute.get("max"),
                    "n": compute.get("n", 0)},
        "overruns": ctl.get("overruns"),
        "skipped_slots": ctl.get("skipped_slots"),
        "cycles": ctl.get("cycles"),
        "syncs_on_bus": len(syncs),
        "syscalls_per_cycle": calls.get("mean"),
        "fault": ctl.get("fault"),
        "summary": summary,
    }
    p99c, p99s = out["cyclictest"]["p99_us"], out["sync_period_error"]["p99_us"]
    out["sync_p99_over_cyclictest_p99"] = (p99s / p99c) if (p99c and p99s is not None) else None
    with open(os.path.join(d, "jitter.json"), "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")

    def cell(v):
        return "-" if v is None else f"{v:.1f}"
    rows = [("cyclictest wake-up latency", out["cyclictest"]),
            ("SYNC period error (bus)", out["sync_period_error"]),
            ("SYNC to last command (bus)", out["sync_to_command"]),
            ("compute (receive to commands sent)", out["compute"])]
    lines = [f"jitter: {where}, kernel {out['kernel']}, {out['cpus']} CPU(s), load {out['load_before']} -> "
             f"{out['load_after']} (host {out['host_load_before']} -> {out['host_load_after']}), deadlines {out['deadlines']}",
             "", "| us | p50 | p99 | p99.9 | max | n |", "|---|---|---|---|---|---|"]
    for name, s in rows:
        lines.append(f"| {name} | " + " | ".join(cell(s[k]) for k in KEYS) + f" | {s.get('n', 0)} |")
    lines += ["", f"flexarm-ctl: {out['cycles']} cycles, {out['overruns']} overruns, {out['skipped_slots']} skipped "
              f"slots, {cell(out['syscalls_per_cycle'])} system calls per cycle (outside the safe phase), fault: {out['fault']}"]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(d, "jitter.md"), "w") as f:
        f.write(text)
    sys.stdout.write(text)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stdout.write("jitter_report.py: matplotlib missing, no jitter.png\n")
        return 0
    fig, ax = plt.subplots(figsize=(8, 4.5))
    top = max([1.0] + cyc + period_err)
    bins = [x * top / 80 for x in range(81)]
    if cyc:
        ax.hist(cyc, bins=bins, histtype="step", label=f"cyclictest wake-up latency (n={len(cyc)})")
    if period_err:
        ax.hist(period_err, bins=bins, histtype="step", label=f"flexarm SYNC period error (n={len(period_err)})")
    ax.set_yscale("log")
    ax.set_xlabel("us")
    ax.set_ylabel("count")
    ax.set_title(f"1 kHz jitter in {where} ({out['kernel']}, host load {out['host_load_before']}, deadlines {out['deadlines']})",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "jitter.png"), dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
