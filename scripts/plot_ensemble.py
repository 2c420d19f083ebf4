#!/usr/bin/python3
"""Plots of an ensemble's statistics across members (tumbler analyze on an ensemble folder).

    plot_ensemble.py ENSEMBLE_ANALYSIS_DIR

Reads ensemble_sets.csv and ensemble_series.csv (docs/analysis.md) and writes, beside them:
- ensemble_<measure>.png: each measure's second-half mean per parameter set with its standard
  error over the replicas, against the first varied key (one line per value of the second key);
- ensemble_<measure>_series.png: each set's mean against time with a band of +-1 standard error.
Needs Debian's python3-matplotlib and python3-numpy (run with /usr/bin/python3).
"""
import csv
import math
import os
import sys

import matplotlib.pyplot as plt

MEASURES = [
    ("angle_of_repose_deg", "dynamic angle of repose (deg)"),
    ("radial_segregation_index", "radial segregation index"),
    ("radial_segregation_floor", "radial index of a random mixture (floor)"),
    ("radial_segregation_shared_disc", "radial index, disc both species reach"),
    ("radial_segregation_shared_disc_floor", "its random-mixture floor"),
    ("axial_segregation_ratio", "axial segregation ratio"),
    ("lacey_index", "Lacey mixing index"),
]


def read(path):
    with open(path) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    return rows[0], rows[1:]


def fnum(s):
    try:
        return float(s)
    except ValueError:
        return math.nan


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    head, sets = read(os.path.join(out, "ensemble_sets.csv"))
    keys = head[1:head.index("replicas")]
    col = {name: i for i, name in enumerate(head)}
    for name, label in MEASURES:
        fig, ax = plt.subplots(figsize=(6, 4))
        if keys:
            groups = {}
            for r in sets:
                g = r[col[keys[1]]] if len(keys) > 1 else ""
                groups.setdefault(g, []).append(r)
            for g, rows in groups.items():
                rows.sort(key=lambda r: fnum(r[col[keys[0]]]))
                x = [fnum(r[col[keys[0]]]) for r in rows]
                y = [fnum(r[col[name + "_mean"]]) for r in rows]
                e = [fnum(r[col[name + "_se"]]) for r in rows]
                e = [0 if math.isnan(v) else v for v in e]
                ax.errorbar(x, y, yerr=e, marker="o", capsize=3, label=f"{keys[1]} = {g}" if g else None)
            ax.set_xlabel(keys[0])
            if len(keys) > 1:
                ax.legend(fontsize=7)
        else:
            y = [fnum(r[col[name + "_mean"]]) for r in sets]
            e = [fnum(r[col[name + "_se"]]) for r in sets]
            ax.errorbar(range(len(y)), y, yerr=[0 if math.isnan(v) else v for v in e], marker="o", capsize=3, ls="none")
            ax.set_xlabel("parameter set")
        ax.set_ylabel(label + ", second half")
        ax.set_title("mean and standard error over seeds", fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"ensemble_{name}.png"), dpi=120)
        plt.close(fig)

    shead, series = read(os.path.join(out, "ensemble_series.csv"))
    scol = {name: i for i, name in enumerate(shead)}
    by_set = {}
    for r in series:
        by_set.setdefault(r[0], []).append(r)
    for name, label in MEASURES:
        fig, ax = plt.subplots(figsize=(6, 4))
        for s, rows in by_set.items():
            t = [fnum(r[scol["time_s"]]) for r in rows]
            m = [fnum(r[scol[name + "_mean"]]) for r in rows]
            e = [fnum(r[scol[name + "_se"]]) for r in rows]
            lab = ", ".join(f"{k} = {rows[0][scol[k]]}" for k in keys) or f"set {s}"
            line, = ax.plot(t, m, lw=1, label=lab)
            lo = [a - (0 if math.isnan(b) else b) for a, b in zip(m, e)]
            hi = [a + (0 if math.isnan(b) else b) for a, b in zip(m, e)]
            ax.fill_between(t, lo, hi, color=line.get_color(), alpha=0.25, lw=0)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(label)
        ax.set_title("mean over seeds, band: +-1 standard error", fontsize=9)
        if len(by_set) <= 12:
            ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"ensemble_{name}_series.png"), dpi=120)
        plt.close(fig)


if __name__ == "__main__":
    main()
