#!/usr/bin/python3
"""Plot a flexarm-sim run in the layout of Hara et al., Figs. 3, 4, 6, 7.

usage: /usr/bin/python3 tools/plot_run.py RUN_DIR [--tmax T | --full] [--panels abcde]
       /usr/bin/python3 tools/plot_run.py --montecarlo OUT.png MC_DIR [MC_DIR...]

Reads RUN_DIR/timeseries.csv (and RUN_DIR/summary.json if present) and writes
RUN_DIR/fig_a.png ... fig_e.png:
  (a) CoM x speed (upper), base deflection (lower)
  (b) det A (upper), beta (lower)
  (c) joint speeds, (d) joint torques, (e) tip y error (upper), tip x speed (lower)
(c)-(e) are drawn for the fast runs (planned duration <= 5 s) or when --panels asks.
The singularity neighbourhood [t_in, t_out] is shaded. Exit status 3: matplotlib missing.
--montecarlo: the peak base deflection of every draw of `flexarm-sim sweep --monte-carlo`
(MC_DIR/montecarlo.csv, .json), one row per directory, clean crossings and the others
apart, with p50/p95/max, written to OUT.png.
Uses only the standard library and matplotlib (Debian python3-matplotlib, Agg backend).
"""
import argparse
import csv
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_run.py: matplotlib is not available "
                     "(apt-get install python3-matplotlib; run with /usr/bin/python3)\n")
    sys.exit(3)


def load_csv(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols = {name: [] for name in header}
        for row in reader:
            for name, value in zip(header, row):
                cols[name].append(float(value))
    return cols


def intervals_from_mode(t, mode):
    out, start = [], None
    for ti, m in zip(t, mode):
        if m == 1 and start is None:
            start = ti
        elif m != 1 and start is not None:
            out.append((start, ti))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def shade(ax, intervals):
    for a, b in intervals:
        ax.axvspan(a, b, color="0.85", zorder=0, lw=0)


def clip(t, ys, tmax):
    n = len(t)
    if tmax is not None:
        n = next((i for i, ti in enumerate(t) if ti > tmax), len(t))
    return t[:n], [y[:n] for y in ys]


def two_row(path, title, t, upper, lower, intervals, tmax):
    """upper/lower: (label, [(series, legend)])"""
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.2))
    for ax, (ylabel, series) in zip(axes, (upper, lower)):
        shade(ax, intervals)
        tt, ys = clip(t, [s for s, _ in series], tmax)
        for y, (_, legend) in zip(ys, series):
            ax.plot(tt, y, lw=1.0, label=legend)
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3)
        if len(series) > 1:
            ax.legend(fontsize=8, loc="best")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def one_row(path, title, t, ylabel, series, intervals, tmax):
    fig, ax = plt.subplots(1, 1, figsize=(6.4, 3.4))
    shade(ax, intervals)
    tt, ys = clip(t, [s for s, _ in series], tmax)
    for y, (_, legend) in zip(ys, series):
        ax.plot(tt, y, lw=1.0, label=legend)
    ax.set_ylabel(ylabel)
    ax.set_xlabel("time [s]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def nearest_rank(sorted_values, p):
    import math
    k = max(1, math.ceil(p / 100.0 * len(sorted_values)))
    return sorted_values[min(k, len(sorted_values)) - 1]


def plot_montecarlo(png, dirs):
    fig, ax = plt.subplots(figsize=(8, 1.2 + 1.0 * len(dirs)))
    labels = []
    for row, d in enumerate(dirs):
        with open(os.path.join(d, "montecarlo.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        meta = {}
        mj = os.path.join(d, "montecarlo.json")
        if os.path.isfile(mj):
            with open(mj) as f:
                meta = json.load(f)
        peaks = [float(r["peak_deflection_m"]) * 1e6 for r in rows]
        clean = [r["crossed_cleanly"] == "1" for r in rows]
        for ok, colour, name in ((True, "tab:green", "crossed cleanly"), (False, "tab:red", "not clean / fault")):
            xs = [p for p, c in zip(peaks, clean) if c == ok]
            ax.scatter(xs, [row + 0.15 * (0.5 - (i % 7) / 6.0) for i in range(len(xs))], s=8, color=colour,
                       alpha=0.6, label=name if row == 0 else None)
        sp = sorted(peaks)
        if sp:
            for p, mark in ((50, "|"), (95, "|")):
                ax.plot([nearest_rank(sp, p)], [row + 0.3], marker=mark, color="k", markersize=10)
            ax.annotate("p50 %.3g, p95 %.3g, max %.3g um; clean %d/%d" %
                        (nearest_rank(sp, 50), nearest_rank(sp, 95), sp[-1], sum(clean), len(clean)),
                        (sp[0], row + 0.38), fontsize=8)
        labels.append("%s (%s)" % (meta.get("scenario", os.path.basename(os.path.normpath(d))),
                                   meta.get("profile", "?")))
    ax.set_yticks(range(len(dirs)))
    ax.set_yticklabels(labels)
    ax.set_ylim(-0.5, len(dirs) - 0.3)
    ax.set_xscale("log")
    ax.set_xlabel("peak base deflection [um]")
    ax.set_title("Monte Carlo: plant parameters drawn around Table I, CAN sensor noise")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    print("wrote", png)
    return 0


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--montecarlo":
        mp = argparse.ArgumentParser(description="Monte Carlo plot")
        mp.add_argument("--montecarlo", required=True, metavar="OUT.png")
        mp.add_argument("dirs", nargs="+")
        a = mp.parse_args()
        return plot_montecarlo(a.montecarlo, a.dirs)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--tmax", type=float, help="last time plotted [s] (default: end of motion + 2 s)")
    ap.add_argument("--full", action="store_true", help="plot the whole run, hold included")
    ap.add_argument("--panels", help="panels to draw, e.g. ab or abcde (default: by duration)")
    args = ap.parse_args()

    csv_path = os.path.join(args.run_dir, "timeseries.csv")
    if not os.path.isfile(csv_path):
        sys.stderr.write("plot_run.py: %s not found\n" % csv_path)
        return 2
    c = load_csv(csv_path)
    t = c["t_s"]
    if not t:
        sys.stderr.write("plot_run.py: %s has no samples\n" % csv_path)
        return 2
    summary = {}
    sj = os.path.join(args.run_dir, "summary.json")
    if os.path.isfile(sj):
        with open(sj) as f:
            summary = json.load(f)

    intervals = []
    for iv in summary.get("neighbourhood_intervals", []):
        intervals.append((iv["t_in_s"], iv["t_out_s"] if iv["t_out_s"] is not None else t[-1]))
    if not summary:
        intervals = intervals_from_mode(t, c["mode"])

    tmax = None if args.full else args.tmax
    if tmax is None and not args.full:
        end = summary.get("motion_time_s")
        tmax = (end + 2.0) if end is not None else None
    duration = summary.get("duration_s", t[-1])
    panels = args.panels if args.panels else ("abcde" if duration <= 5.0 else "ab")
    name = "%s, %s profile, %s" % (summary.get("scenario", os.path.basename(os.path.normpath(args.run_dir))),
                                  summary.get("profile", "?"), summary.get("strategy", "?"))
    if summary.get("fault"):
        name += " (FAULT: %s)" % summary["fault"]

    written = []
    def out(p):
        path = os.path.join(args.run_dir, "fig_%s.png" % p)
        written.append(path)
        return path

    if "a" in panels:
        two_row(out("a"), "(a) " + name, t,
                ("CoM x speed [m/s]", [(c["com_vx_m_s"], "v_cx")]),
                ("base deflection [m]", [(c["base_x_m"], "x_b")]), intervals, tmax)
    if "b" in panels:
        two_row(out("b"), "(b) " + name, t,
                ("det A", [(c["det_a"], "det A")]),
                ("beta [1/(kg m^3)]", [(c["beta"], "beta")]), intervals, tmax)
    if "c" in panels:
        one_row(out("c"), "(c) " + name, t, "joint speed [rad/s]",
                [(c["q%dd_rad_s" % i], "q%d dot" % i) for i in (1, 2, 3)], intervals, tmax)
    if "d" in panels:
        one_row(out("d"), "(d) " + name, t, "joint torque [Nm]",
                [(c["tau%d_Nm" % i], "tau%d" % i) for i in (1, 2, 3)], intervals, tmax)
    if "e" in panels:
        two_row(out("e"), "(e) " + name, t,
                ("tip y error [m]", [(c["tip_y_error_m"], "e_y")]),
                ("tip x speed [m/s]", [(c["tip_vx_m_s"], "v_ex")]), intervals, tmax)
    for p in written:
        print("wrote", p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
