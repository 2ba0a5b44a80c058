#!/usr/bin/env python3
"""Torque chatter, torque rate and tip error of flexarm-sim / flexarm-ctl runs
(docs/hil.md "Joint-state observer").

    /usr/bin/python3 tools/quantisation_report.py RUN_DIR [RUN_DIR ...]

Per run directory (timeseries.csv; truth.csv when present: --transport canopen, HIL):
  chatter     RMS of the high-pass part of each commanded torque, 4th-order Butterworth,
              zero phase (filtfilt), cut-off 20 Hz (the ideal fig7 run has 0.02-0.07 mNm
              RMS above it: the signal lies below);
  rate        peak |tau_k - tau_k-1| / 1 ms (summary.json's peak_torque_rate_Nm_s);
  tip y       max |tip y error| as the controller saw it (timeseries.csv, summary.json)
              and, with truth.csv, from the plant's true joint angles (Table I link
              lengths 0.1 m, fw::ArmParams), over the running cycles.
Needs numpy and scipy (Debian python3-numpy, python3-scipy).
"""
import csv
import sys

import numpy as np
from scipy import signal

CUTOFF_HZ = 20.0
PERIOD_S = 1e-3
LINK_M = (0.1, 0.1, 0.1)  # fw::ArmParams::length_m (Table I)


def load(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        d = np.array([[float(x) for x in row] for row in r])
    return {k: d[:, i] for i, k in enumerate(head)}


def report(run):
    ts = load(run + "/timeseries.csv")
    tau = np.stack([ts["tau%d_Nm" % i] for i in (1, 2, 3)])
    b, a = signal.butter(4, CUTOFF_HZ / (0.5 / PERIOD_S), "high")
    hp = signal.filtfilt(b, a, tau, axis=1)
    chatter = np.sqrt((hp ** 2).mean(axis=1))
    rate = np.abs(np.diff(tau, axis=1)).max(axis=1) / PERIOD_S
    seen = np.abs(ts["tip_y_error_m"]).max()
    line = "%s: chatter (>%g Hz, RMS) %s mNm; peak torque rate %s Nm/s; max |tip y error| seen %.3g um" % (
        run, CUTOFF_HZ, "/".join("%.3f" % (c * 1e3) for c in chatter), "/".join("%.2f" % r for r in rate), seen * 1e6)
    try:
        tr = load(run + "/truth.csv")
    except FileNotFoundError:
        return line
    n = len(ts["t_s"])  # truth has one row per SYNC, start-up included: the last n are the running cycles
    path_y = ts["tip_y_m"][0] - ts["tip_y_error_m"][0]
    ang = np.zeros(n)
    y = np.zeros(n)
    for j, l in enumerate(LINK_M):
        ang = ang + tr["q%d_rad" % (j + 1)][-n:]
        y = y + l * np.sin(ang)
    return line + ", true %.3g um" % (np.abs(y - path_y).max() * 1e6)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for run in sys.argv[1:]:
        print(report(run))


if __name__ == "__main__":
    main()
