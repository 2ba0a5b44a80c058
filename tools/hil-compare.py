#!/usr/bin/python3
"""Compare two per-cycle CSV files (flexarm-sim / flexarm-ctl timeseries.csv, or
flexarm-plant truth.csv) sample by sample, aligned on a time column.

    tools/hil-compare.py A.csv B.csv [--check COL=MAX]... [--columns C1,C2] [--time t_s]
                         [--align-nonzero COL] [--from T] [--to T] [--same-length]

Rows are paired by their time (rounded to 1 ns). For every numeric column present in both
files it reports max |A - B| and where it occurs; each --check COL=MAX (default
base_x_m=1e-9) fails when max |A - B| of COL exceeds MAX.

--align-nonzero COL shifts each file's time so that 0 is its first row where COL != 0
(truth files: the plant's time includes the controller's start-up and CiA 402 enabling,
whose length depends on wall-clock timing; the first non-zero applied torque marks the
run's start in both). --from/--to restrict the compared (aligned) time range.

Within the common time range every row must have a partner (a gap means the grids do not
line up); --same-length also requires both files to cover the same times.

Exit status: 0 all checks pass; 1 a check failed, no common rows, or unpaired rows;
2 bad arguments or unreadable files. Standard library only.
"""
import argparse
import csv
import math
import sys


def read_csv(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise SystemExit(f"hil-compare: error: cannot read {path}: {e.strerror}") from None
    if not rows:
        raise SystemExit(f"hil-compare: error: {path} is empty")
    header = rows[0]
    data = []
    for n, r in enumerate(rows[1:], start=2):
        if not r:
            continue
        if len(r) != len(header):
            raise SystemExit(f"hil-compare: error: {path}:{n}: {len(r)} fields, header has {len(header)}")
        vals = []
        for v in r:
            try:
                vals.append(float(v))
            except ValueError:
                vals.append(math.nan)
        data.append(vals)
    return header, data


def aligned(header, data, time_col, align_col, path):
    if time_col not in header:
        raise SystemExit(f"hil-compare: error: {path} has no column {time_col}")
    ti = header.index(time_col)
    shift = 0.0
    if align_col:
        if align_col not in header:
            raise SystemExit(f"hil-compare: error: {path} has no column {align_col}")
        ai = header.index(align_col)
        first = next((r[ti] for r in data if r[ai] != 0.0 and not math.isnan(r[ai])), None)
        if first is None:
            raise SystemExit(f"hil-compare: error: {path}: {align_col} is never non-zero")
        shift = first
    out = {}
    for r in data:
        key = round((r[ti] - shift) * 1e9)
        out[key] = r
    return out, shift


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--check", action="append", default=[], metavar="COL=MAX",
                    help="fail when max |A-B| of COL exceeds MAX (default base_x_m=1e-9)")
    ap.add_argument("--columns", default="", help="report only these columns (comma-separated)")
    ap.add_argument("--time", default="t_s", help="time column (default t_s)")
    ap.add_argument("--align-nonzero", default="", metavar="COL",
                    help="time 0 of each file = its first row where COL != 0")
    ap.add_argument("--from", dest="t_from", type=float, default=-math.inf, help="first (aligned) time compared")
    ap.add_argument("--to", dest="t_to", type=float, default=math.inf, help="last (aligned) time compared")
    ap.add_argument("--same-length", action="store_true", help="both files must cover the same times")
    ap.add_argument("-q", "--quiet", action="store_true", help="only the check lines")
    args = ap.parse_args()

    checks = []
    for c in args.check or ["base_x_m=1e-9"]:
        name, sep, lim = c.partition("=")
        try:
            checks.append((name, float(lim)))
        except ValueError:
            sep = ""
        if not sep or not name:
            print(f"hil-compare: error: --check wants COL=MAX, got '{c}'", file=sys.stderr)
            return 2

    ha, da = read_csv(args.a)
    hb, db = read_csv(args.b)
    ma, sa = aligned(ha, da, args.time, args.align_nonzero, args.a)
    mb, sb = aligned(hb, db, args.time, args.align_nonzero, args.b)
    lo, hi = round(args.t_from * 1e9) if math.isfinite(args.t_from) else -math.inf, \
        round(args.t_to * 1e9) if math.isfinite(args.t_to) else math.inf
    ka = {k for k in ma if lo <= k <= hi}
    kb = {k for k in mb if lo <= k <= hi}
    common = sorted(ka & kb)
    if not common:
        print("hil-compare: FAIL: no rows with a common time", file=sys.stderr)
        return 1
    c_lo, c_hi = max(min(ka), min(kb)), min(max(ka), max(kb))
    gaps = sorted(k for k in (ka ^ kb) if c_lo <= k <= c_hi)
    only_a = len(ka - kb)
    only_b = len(kb - ka)

    cols = [c for c in ha if c in hb and c != args.time]
    if args.columns:
        want = [c.strip() for c in args.columns.split(",") if c.strip()]
        missing = [c for c in want if c not in cols]
        if missing:
            print(f"hil-compare: error: column(s) not in both files: {', '.join(missing)}", file=sys.stderr)
            return 2
        cols = want
    for name, _ in checks:
        if name not in ha or name not in hb:
            print(f"hil-compare: error: check column {name} not in both files", file=sys.stderr)
            return 2
        if name not in cols:
            cols.append(name)

    stats = {}
    for c in cols:
        ia, ib = ha.index(c), hb.index(c)
        worst, at, rel = 0.0, None, 0.0
        for k in common:
            x, y = ma[k][ia], mb[k][ib]
            if math.isnan(x) and math.isnan(y):
                continue
            d = abs(x - y) if not (math.isnan(x) or math.isnan(y)) else math.inf
            if d > worst or at is None:
                if d > worst:
                    worst, at = d, k
                elif at is None:
                    at = k
            scale = max(abs(x), abs(y))
            if scale > 0 and d / scale > rel:
                rel = d / scale
        stats[c] = (worst, at, rel)

    if not args.quiet:
        print(f"hil-compare: A {args.a} ({len(da)} rows), B {args.b} ({len(db)} rows)")
        if args.align_nonzero:
            print(f"  aligned on the first non-zero {args.align_nonzero}: A shifted by {sa:.6f} s, "
                  f"B by {sb:.6f} s")
        print(f"  {len(common)} common rows, {args.time} {common[0] * 1e-9:.6f} .. {common[-1] * 1e-9:.6f} s; "
              f"only in A {only_a}, only in B {only_b}")
        print(f"  {'column':<20} {'max |A-B|':>12} {'at t [s]':>10} {'max rel':>10}")
        for c in cols:
            worst, at, rel = stats[c]
            t = f"{at * 1e-9:.6f}" if at is not None else "-"
            print(f"  {c:<20} {worst:12.3e} {t:>10} {rel:10.2e}")

    fail = False
    if gaps:
        print(f"hil-compare: FAIL: {len(gaps)} rows without a partner inside the common time range "
              f"(first at {gaps[0] * 1e-9:.6f} s)", file=sys.stderr)
        fail = True
    if args.same_length and (only_a or only_b):
        print(f"hil-compare: FAIL: --same-length: {only_a} rows only in A, {only_b} only in B", file=sys.stderr)
        fail = True
    for name, lim in checks:
        worst, at, _ = stats[name]
        ok = worst <= lim
        t = f"{at * 1e-9:.6f} s" if at is not None else "-"
        print(f"hil-compare: {'ok' if ok else 'FAIL'}: max |d {name}| = {worst:.3e} (at {t}) "
              f"{'<=' if ok else '>'} {lim:g} over {len(common)} rows")
        fail = fail or not ok
    return 1 if fail else 0


if __name__ == "__main__":
    sys.exit(main())
