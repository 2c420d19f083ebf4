#!/usr/bin/python3
"""Figures and tables of docs/thesis.md from the runs of scripts/reproduce.

  scripts/thesis_figures.py RUNS_DIR [OUT_DIR]

RUNS_DIR holds the runs of scripts/reproduce (run_a, run_c_fill, run_b_bed), each analysed by
`tumbler analyze` (scripts/reproduce does it when a run finishes; run `tumbler analyze DIR` by
hand for one still running). OUT_DIR (default docs/thesis) receives small PNGs and, beside every
figure, the CSV of what it draws. A figure whose run is absent is left as it is.

Every segregation measure is set against its random-mixture floor: the frame's own small and
large particles in a random order, laid into the cells or bins by the solid volume each holds,
200 draws a frame (mean and central 95%, docs/analysis.md). Run C's radial index is taken over the disc both species can
reach (r <= R minus the larger smallest semi-axis), so that the ring a large spheroid cannot enter
for its size does not count as segregation.

  run_a_radial_index.png / .csv         Run A: Delta^seg and its floor against time (fig. 4.1)
  run_a_snapshots.png                   Run A: first and last cross-section
  run_c_fill_radial_index.png / .csv    Run C, 4 mixtures x 3 seeds: Delta^seg over the shared disc,
                                        each seed, and the floor's band (figs. 4.7, 4.8, 4.11, 4.14)
  run_c_fill_margin.png / .csv          Delta^seg - floor against time: mean and range over seeds
  run_c_fill_members.csv                per member: the start (t = 1.5 s) against its band, the last
                                        5 s, the trend, concentrations, within 0.2 R
  run_c_fill_ranking.csv                the mixtures' margins over seeds and every pair's difference
                                        against the seed-to-seed spread (Welch t)
  run_c_fill_concentration.png / .csv   small and large per unit area at 0.64 R and R, mean over
                                        seeds (figs. 4.9, 4.12, 4.15)
  run_c_fill_radial_distribution.png / .csv  per unit area against r/R when the drum starts and at
                                        the end, mean over seeds (figs. 4.10, 4.13, 4.16)
  run_c_*_fill_snapshots.png            each mixture's first and last cross-section (seed 3)
  run_b_bed_axial.png / .csv            Run B: axial segregation ratio and its floor against turns
                                        (fig. 4.3)
  run_b_bed_space_time_small.png / .csv small-particle mass fraction per axial bin against turns
                                        (fig. 4.4)
  run_b_bed_space_time_mass.png / .csv  total mass per axial bin against turns (fig. 4.5)
  run_b_bed_angle_of_repose.png / .csv  each size's angle of repose against turns, over the whole bed and
                                        in its own bands (run_b_bed_band_angles.csv) (fig. 4.6)
  run_b_bed_profile.csv                 the small fraction along the axis over the first and last 5 turns
  run_b_bed_blocks.csv                  the ratio, its floor and each size's angle over blocks of 5 turns
  run_b_bed_side_view.png               the bed seen from above, when the drum starts and at the end
  runs.csv                              per run: what was reached and the quoted numbers

Needs numpy, h5py, scipy and matplotlib (Debian: python3-{numpy,h5py,scipy,matplotlib}, for
/usr/bin/python3).
"""
import csv
import glob
import os
import sys

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")  # a run may still be writing its trajectory

import h5py  # noqa: E402
import matplotlib  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Run C's mixtures in the thesis's order (tables 3.4-3.7), by the shapes of the small and large
# species: prolate (one long semi-axis) or oblate (one short).
MIXTURES = [("prolate", "prolate", "pp", "prolate–prolate", "C0"),
            ("prolate", "oblate", "spbo", "small prolate–big oblate", "C1"),
            ("oblate", "prolate", "sobp", "small oblate–big prolate", "C2"),
            ("oblate", "oblate", "oo", "oblate–oblate", "C3")]
START = 1.5      # Run C: the drum starts turning (s)
LATE = 5.0       # Run C: the late window, the last 5 s (3.2 turns)
BLOCK = 2.0      # trends: fitted to means of 2 s blocks (frames 0.05 s apart are correlated)


def save(fig, out, name):
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=75)
    plt.close(fig)


def write_csv(out, name, comment, header, rows, digits=6):
    with open(os.path.join(out, name), "w", newline="") as f:
        for line in comment.strip().splitlines():
            f.write("# " + line + "\n")
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{x:.{digits}g}" if isinstance(x, (float, np.floating)) else x for x in r])


def with_floor(ax, x, value, group, label):
    """A measure against x with its random-mixture floor: the band (central 95%) shaded, its mean dotted."""
    ax.plot(x, value, lw=1.2, label=label)
    ax.fill_between(x, group["floor_lo95"], group["floor_hi95"], color="0.6", alpha=0.35, label="random mixture, 95%")
    ax.plot(x, group["floor_mean"], ":", color="0.3", lw=1)


def trend(t, v, start, block=BLOCK):
    """Least-squares slope (per s) of v against t from `start`, fitted to block means, with its
    standard error, and the first and last block means."""
    means = []
    t0 = start
    while t0 + block <= t[-1] + 1e-9:
        sel = (t >= t0) & (t < t0 + block) & np.isfinite(v)
        if sel.sum() >= 2:
            means.append((t[sel].mean(), v[sel].mean()))
        t0 += block
    if len(means) < 3:
        return np.nan, np.nan, np.nan, np.nan
    a = np.array(means)
    fit = stats.linregress(a[:, 0], a[:, 1])
    return fit.slope, fit.stderr, a[0, 1], a[-1, 1]


class Analysis:
    """One run's analysis.h5 (tumbler analyze)."""

    def __init__(self, run_dir):
        self.path = os.path.join(run_dir, "analysis", "analysis.h5")
        self.dir = run_dir
        with h5py.File(self.path, "r") as f:
            self.t = f["frames/time"][()]
            self.rev = f["frames/revolutions"][()]
            self.R = float(f["drum"].attrs["radius"])
            self.L = float(f["drum"].attrs["length"])
            self.names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["species/name"][()]]
            self.small = int(f.attrs["small_species"])
            self.large = int(f.attrs["large_species"])
            rs = f["radial_segregation"]
            self.rs = {k: rs[k][()] for k in rs}
            ax = f["axial_segregation"]
            self.ax = {k: ax[k][()] for k in ax}
            c = f["concentration"]
            self.conc = {k: c[k][()] for k in c}
            d = f["radial_distribution"]
            self.dist = {k: d[k][()] for k in d}
            st = f["space_time"]
            self.space_time = {k: st[k][()] for k in st}
            self.angle_species = f["angle_of_repose/species_deg"][()]
            self.angle_all = f["angle_of_repose/all_deg"][()]

    def at(self, t):
        return int(np.argmin(np.abs(self.t - t)))

    def late(self, v, window=LATE):
        sel = (self.t > self.t[-1] - window) & np.isfinite(v)
        return float(v[sel].mean()) if sel.any() else np.nan


def analysed(run_dir):
    return os.path.exists(os.path.join(run_dir, "analysis", "analysis.h5"))


def snapshots(run_dir, out, name, label):
    """The first and last snapshot PNGs of tumbler analyze, side by side, small."""
    import matplotlib.image as mpimg

    files = sorted(glob.glob(os.path.join(run_dir, "analysis", "snapshot_*.png")))
    if len(files) < 2:
        return
    fig, axes = plt.subplots(1, 2, figsize=(8, 4))
    for ax, f in zip(axes, (files[0], files[-1])):
        ax.imshow(mpimg.imread(f))
        ax.axis("off")
    fig.suptitle(label, fontsize=10)
    save(fig, out, name)


# ---- Run A ------------------------------------------------------------------------------------

def run_a(runs, out, summary):
    d = os.path.join(runs, "run_a")
    if not analysed(d):
        return
    a = Analysis(d)
    rs = a.rs
    write_csv(out, "run_a_radial_index.csv",
              "Run A (thesis_run_a_reduced.toml): radial segregation index (eq. 4.2) over the drum and its random-mixture\n"
              "floor (the frame's particles laid in a random order by volume, 200 draws: mean, central 95%); the drum turns from t = 1 s",
              ["time_s", "revolutions", "index", "floor_mean", "floor_lo95", "floor_hi95"],
              zip(a.t, a.rev, rs["index"], rs["floor_mean"], rs["floor_lo95"], rs["floor_hi95"]))
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    with_floor(ax, a.t, rs["index"], rs, "Δ^seg")
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("radial segregation index")
    ax.set_title("Run A (3,400 spheres, mixed start): radial core", fontsize=10)
    ax.legend(fontsize=8)
    save(fig, out, "run_a_radial_index.png")
    k0 = a.at(1.0)
    margin = rs["index"] - rs["floor_mean"]
    slope, se, first, last = trend(a.t, margin, 2.0)
    # When the index first leaves its band for good: the first frame after which it stays above hi.
    above = rs["index"] > rs["floor_hi95"]
    leave = next((a.t[k] for k in range(k0, len(a.t)) if above[k:].all()), np.nan)
    summary["run_a"] = {"time_reached_s": a.t[-1], "start_index": rs["index"][k0], "start_floor_lo95": rs["floor_lo95"][k0],
                        "start_floor_hi95": rs["floor_hi95"][k0], "late_index": a.late(rs["index"]),
                        "late_floor": a.late(rs["floor_mean"]), "late_margin": a.late(margin),
                        "late_margin_sd": float(np.nanstd(margin[a.t > a.t[-1] - LATE])),
                        "margin_slope_per_s": slope, "margin_slope_se": se, "above_band_from_s": leave}
    snapshots(d, out, "run_a_snapshots.png", "Run A: first and last snapshot")


# ---- Run C at the thesis's fill: the ensemble ------------------------------------------------------

def shape(a, b, c):
    """prolate (one semi-axis longer than the other two) or oblate (one shorter)."""
    s = sorted((a, b, c))
    return "prolate" if s[2] - s[1] > s[1] - s[0] else "oblate"


def members(runs):
    """{mixture tag: [(seed, Analysis), ...]} of the Run C ensemble's analysed members."""
    d = os.path.join(runs, "run_c_fill")
    path = os.path.join(d, "members.csv")
    if not os.path.exists(path):
        return {}
    out = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            ss = shape(*(float(row[f"species.small.semi_axes[{i}]"]) for i in range(3)))
            ls = shape(*(float(row[f"species.large.semi_axes[{i}]"]) for i in range(3)))
            tag = next(m[2] for m in MIXTURES if m[0] == ss and m[1] == ls)
            md = os.path.join(d, "member_%03d" % int(row["member"]))
            if analysed(md):
                out.setdefault(tag, []).append((int(row["seed"]), Analysis(md)))
    return out


def common_time(series):
    """The frames every member has reached (members may have run to different times)."""
    n = min(len(a.t) for _, a in series)
    return series[0][1].t[:n], n


def run_c(runs, out, summary):
    mem = members(runs)
    if not mem:
        return
    mix = [m for m in MIXTURES if m[2] in mem]
    # 1. The index over the shared disc, each seed, and the floor's band (mean over seeds).
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.4), sharex=True, sharey=True)
    rows = []
    for (ss, ls, tag, label, colour), ax in zip(mix, axes.flat):
        for seed, a in mem[tag]:
            rs = a.rs
            ax.plot(a.t, rs["shared_index"], color=colour, lw=0.9, alpha=0.9)
            for k in range(len(a.t)):
                rows.append((tag, seed, a.t[k], a.rev[k], rs["shared_index"][k], rs["shared_floor_mean"][k],
                             rs["shared_floor_lo95"][k], rs["shared_floor_hi95"][k], rs["index"][k], rs["floor_mean"][k],
                             rs["floor_lo95"][k], rs["floor_hi95"][k]))
        t, n = common_time(mem[tag])
        lo = np.mean([a.rs["shared_floor_lo95"][:n] for _, a in mem[tag]], axis=0)
        hi = np.mean([a.rs["shared_floor_hi95"][:n] for _, a in mem[tag]], axis=0)
        ax.fill_between(t, lo, hi, color="0.6", alpha=0.35, label="random mixture, 95%")
        ax.axvline(START, color="0.6", lw=0.8)
        ax.set_title(f"{label} (seeds {', '.join(str(s) for s, _ in mem[tag])})", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("Δ^seg over the shared disc")
    save(fig, out, "run_c_fill_radial_index.png")
    write_csv(out, "run_c_fill_radial_index.csv",
              "Run C at the thesis's fill (thesis_run_c_fill_ensemble.toml): radial segregation index (eq. 4.2) per member and\n"
              "frame, over the disc both species reach (shared_*) and over the drum, each with its random-mixture floor\n"
              "(the frame's particles laid in a random order by volume, 200 draws: mean, central 95%); the drum turns from t = 1.5 s",
              ["mixture", "seed", "time_s", "revolutions", "shared_index", "shared_floor_mean", "shared_floor_lo95",
               "shared_floor_hi95", "index", "floor_mean", "floor_lo95", "floor_hi95"], rows, digits=4)

    # 2. The margin above the floor, mean and range over seeds (fig. 4.7). Drawn as 1 s running
    # means (20 frames; a frame's own scatter is the floor's band); the CSV has every frame.
    def running(v, w=20):
        return np.convolve(v, np.ones(w) / w, mode="same")

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    rows = []
    for ss, ls, tag, label, colour in mix:
        t, n = common_time(mem[tag])
        m = np.array([a.rs["shared_index"][:n] - a.rs["shared_floor_mean"][:n] for _, a in mem[tag]])
        band = np.mean([a.rs["shared_floor_hi95"][:n] - a.rs["shared_floor_mean"][:n] for _, a in mem[tag]], axis=0)
        sm = np.array([running(x) for x in m])
        show = (t >= 1.0) & (t <= t[-1] - 0.5)
        ax.plot(t[show], sm.mean(axis=0)[show], color=colour, lw=1.2, label=label)
        ax.fill_between(t[show], sm.min(axis=0)[show], sm.max(axis=0)[show], color=colour, alpha=0.2)
        ax.plot(t[show], band[show], ":", color=colour, lw=0.8)
        for k in range(n):
            rows.append((tag, t[k], m[:, k].mean(), m[:, k].min(), m[:, k].max(), band[k]))
    ax.axhline(0, color="0.3", lw=0.8)
    ax.axvline(START, color="0.6", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("Δ^seg − random-mixture floor")
    ax.set_title("Run C at the thesis's fill: 1 s running means, mean and range of the seeds;\n"
                 "dotted: a single frame's floor band (upper 95%)", fontsize=9)
    ax.legend(fontsize=7)
    save(fig, out, "run_c_fill_margin.png")
    write_csv(out, "run_c_fill_margin.csv",
              "Run C at the thesis's fill: shared-disc index minus its floor mean, over the seeds of each mixture (mean, min,\n"
              "max) per frame; floor_hi95_above_mean: how far the floor's upper 95% lies above its mean (mean over seeds)",
              ["mixture", "time_s", "margin_mean", "margin_min", "margin_max", "floor_hi95_above_mean"], rows, digits=4)

    # 3. Per member: start, late, trend, concentrations.
    rows = []
    per_mix = {}
    for ss, ls, tag, label, colour in mix:
        for seed, a in mem[tag]:
            rs = a.rs
            k0 = a.at(START)
            margin = rs["shared_index"] - rs["shared_floor_mean"]
            slope, se, first, last = trend(a.t, margin, START + 1.0)
            late_sel = a.t > a.t[-1] - LATE
            c = a.conc
            def conc(key, j):
                s, e, f0, f1 = trend(a.t, c[key][:, j], START + 1.0)
                return f0, f1, s, e
            edges = a.dist["edges"]
            area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
            inner = edges[1:] <= 0.2 * a.R + 1e-12
            first_sel = (a.t >= START) & (a.t < START + 1.0)
            within = [float((a.dist["small_per_area"][sel].mean(axis=0) * area)[inner].sum() / area[inner].sum())
                      for sel in (first_sel, late_sel)]
            row = {"mixture": tag, "seed": seed, "time_reached_s": a.t[-1],
                   "start_shared_index": rs["shared_index"][k0], "start_floor_lo95": rs["shared_floor_lo95"][k0],
                   "start_floor_hi95": rs["shared_floor_hi95"][k0],
                   "start_inside_band": int(rs["shared_floor_lo95"][k0] <= rs["shared_index"][k0] <= rs["shared_floor_hi95"][k0]),
                   "start_margin": margin[k0],
                   "late_shared_index": a.late(rs["shared_index"]), "late_shared_floor": a.late(rs["shared_floor_mean"]),
                   "late_shared_floor_hi95": a.late(rs["shared_floor_hi95"]), "late_margin": a.late(margin),
                   "rise": a.late(margin) - margin[k0],
                   "late_index_whole_drum": a.late(rs["index"]), "late_floor_whole_drum": a.late(rs["floor_mean"]),
                   "margin_slope_per_s": slope, "margin_slope_se": se, "margin_first_block": first, "margin_last_block": last,
                   "small_within_0.2R_first": within[0], "small_within_0.2R_last": within[1]}
            for j, where in enumerate(("064", "R")):
                for kind in ("small", "large"):
                    f0, f1, s, e = conc(f"{kind}_per_area", j)
                    row.update({f"{kind}_{where}_first_block": f0, f"{kind}_{where}_last_block": f1,
                                f"{kind}_{where}_slope_per_s": s, f"{kind}_{where}_slope_se": e})
            rows.append(row)
            per_mix.setdefault(tag, []).append(row)
    keys = list(rows[0].keys())
    write_csv(out, "run_c_fill_members.csv",
              "Run C at the thesis's fill, per member: the shared-disc index when the drum starts (t = 1.5 s) against its floor's\n"
              f"95% band; means over the last {LATE:g} s; the margin's trend (per s, fitted to {BLOCK:g} s block means from t = 2.5 s,\n"
              "with its standard error); small and large per unit area (1/m^2) in the annuli at 0.64 R and R (width 0.1 R), first and\n"
              "last block and trend; small per unit area within 0.2 R over t = 1.5-2.5 s and over the last 5 s",
              keys, [[r[k] for k in keys] for r in rows])

    # 4. The ranking against the seed-to-seed spread.
    rank = []
    stat = {}
    for ss, ls, tag, label, colour in mix:
        m = np.array([r["late_margin"] for r in per_mix[tag]])
        stat[tag] = m
        one = stats.ttest_1samp(m, 0.0) if len(m) > 1 else None
        rank.append((tag, "floor", len(m), m.mean(), m.std(ddof=1) if len(m) > 1 else np.nan,
                     m.std(ddof=1) / np.sqrt(len(m)) if len(m) > 1 else np.nan, one.statistic if one else np.nan,
                     one.pvalue if one else np.nan, ("yes" if one.pvalue < 0.05 else "no") if one else ""))
        summary["run_c_fill_" + tag] = {"seeds": len(m), "late_margin_mean": m.mean(),
                                         "late_margin_sd": m.std(ddof=1) if len(m) > 1 else np.nan,
                                         "late_floor_hi95_above_mean": np.mean([r["late_shared_floor_hi95"] - r["late_shared_floor"]
                                                                                for r in per_mix[tag]]),
                                         "starts_inside_band": sum(r["start_inside_band"] for r in per_mix[tag]),
                                         "start_margin_mean": np.mean([r["start_margin"] for r in per_mix[tag]]),
                                         "small_within_0.2R_ratio_mean": np.mean([r["small_within_0.2R_last"] / r["small_within_0.2R_first"]
                                                                                  for r in per_mix[tag]]),
                                         "time_reached_s": min(r["time_reached_s"] for r in per_mix[tag])}
    tags = [m[2] for m in mix]
    for i in range(len(tags)):
        for j in range(i + 1, len(tags)):
            a, b = stat[tags[i]], stat[tags[j]]
            if len(a) < 2 or len(b) < 2:
                continue
            w = stats.ttest_ind(a, b, equal_var=False)
            se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
            rank.append((tags[i], tags[j], len(a) + len(b), a.mean() - b.mean(), np.nan, se, w.statistic, w.pvalue,
                         "yes" if w.pvalue < 0.05 else "no"))
    write_csv(out, "run_c_fill_ranking.csv",
              f"Run C at the thesis's fill: the margin above the floor (shared disc, last {LATE:g} s) of each mixture over its seeds\n"
              "(mean, sample sd, standard error) against 0 (against = floor: one-sample t and its two-sided p), and for each pair of\n"
              "mixtures the difference of the means against the seeds' spread (Welch's t, two-sided p); resolved = p < 0.05",
              ["mixture", "against", "seeds", "margin_or_difference", "sd", "standard_error", "t", "p", "resolved"], rank)

    # 5. Concentrations at 0.64 R and R, mean over seeds.
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.4), sharex=True)
    rows = []
    for (ss, ls, tag, label, colour), ax in zip(mix, axes.flat):
        t, n = common_time(mem[tag])
        mean = {k: np.mean([a.conc[k][:n] for _, a in mem[tag]], axis=0) for k in ("small_per_area", "large_per_area")}
        ax.plot(t, mean["small_per_area"][:, 0], color="C0", lw=1, label="small, 0.64 R")
        ax.plot(t, mean["small_per_area"][:, 1], color="C3", lw=1, label="small, R")
        ax.plot(t, mean["large_per_area"][:, 0], ":", color="C0", lw=1, label="large, 0.64 R")
        ax.plot(t, mean["large_per_area"][:, 1], ":", color="C3", lw=1, label="large, R")
        ax.axvline(START, color="0.6", lw=0.8)
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=6)
        for k in range(n):
            rows.append((tag, t[k], mean["small_per_area"][k, 0], mean["small_per_area"][k, 1],
                         mean["large_per_area"][k, 0], mean["large_per_area"][k, 1]))
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("particles per m²")
    save(fig, out, "run_c_fill_concentration.png")
    write_csv(out, "run_c_fill_concentration.csv",
              "Run C at the thesis's fill: small and large particles per unit area (1/m^2) in the annuli at 0.64 R and at R\n"
              "(width 0.1 R), mean over the seeds; a large spheroid's centre cannot come within its smallest semi-axis of the\n"
              "mantle, so its count at R is small or zero",
              ["mixture", "time_s", "small_0.64R", "small_R", "large_0.64R", "large_R"], rows, digits=5)

    # 6. Radial distributions when the drum starts and at the end, mean over seeds.
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.4), sharex=True)
    rows = []
    for (ss, ls, tag, label, colour), ax in zip(mix, axes.flat):
        a0 = mem[tag][0][1]
        edges = a0.dist["edges"]
        r = 0.5 * (edges[1:] + edges[:-1]) / a0.R
        curves = {}
        for kind, c in (("small", "C0"), ("large", "C3")):
            first = np.mean([a.dist[kind + "_per_area"][(a.t >= START) & (a.t < START + 1.0)].mean(axis=0) for _, a in mem[tag]], axis=0)
            last = np.mean([a.dist[kind + "_per_area"][a.t > a.t[-1] - LATE].mean(axis=0) for _, a in mem[tag]], axis=0)
            curves[kind] = (first, last)
            ax.plot(r, first, ":", color=c, lw=1, label=f"{kind}, t = 1.5–2.5 s")
            ax.plot(r, last, "-", color=c, lw=1.2, label=f"{kind}, last {LATE:g} s")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=6)
        for k in range(len(r)):
            rows.append((tag, r[k], curves["small"][0][k], curves["small"][1][k], curves["large"][0][k], curves["large"][1][k]))
    for ax in axes[1]:
        ax.set_xlabel("r / R")
    for ax in axes[:, 0]:
        ax.set_ylabel("particles per m²")
    save(fig, out, "run_c_fill_radial_distribution.png")
    write_csv(out, "run_c_fill_radial_distribution.csv",
              f"Run C at the thesis's fill: particles per unit area (1/m^2) in 20 rings, over t = 1.5-2.5 s (first) and the last\n"
              f"{LATE:g} s (last), mean over the seeds",
              ["mixture", "r_over_R", "small_first", "small_last", "large_first", "large_last"], rows)

    for ss, ls, tag, label, colour in mix:
        seed, a = mem[tag][0]
        snapshots(a.dir, out, f"run_c_{tag}_fill_snapshots.png", f"Run C {label} at the thesis's fill, seed {seed}: first and last")


# ---- Run B at the thesis's bed ------------------------------------------------------------------

def run_b(runs, out, summary):
    d = os.path.join(runs, "run_b_bed")
    if not analysed(d):
        return
    a = Analysis(d)
    turning = a.rev > 0
    ax_ = a.ax
    write_csv(out, "run_b_bed_axial.csv",
              "Run B at the thesis's bed (thesis_run_b_bed.toml): axial segregation ratio (eq. 4.1, 100 bins) and its\n"
              "random-mixture floor (the frame's particles laid in a random order by volume, 200 draws: mean, central 95%)",
              ["time_s", "revolutions", "ratio", "floor_mean", "floor_lo95", "floor_hi95"],
              zip(a.t, a.rev, ax_["ratio"], ax_["floor_mean"], ax_["floor_lo95"], ax_["floor_hi95"]))
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    with_floor(ax, a.rev, ax_["ratio"], ax_, "axial segregation ratio")
    ax.set_xlabel("revolutions")
    ax.set_ylabel("axial segregation ratio Δ (eq. 4.1)")
    ax.set_title("Run B at the thesis's bed (L = 4 D)", fontsize=10)
    ax.legend(fontsize=8)
    save(fig, out, "run_b_bed_axial.png")

    centres = a.space_time["bin_centers"]
    total = a.space_time["total_mass"]
    small_frac = np.where(total > 0, 1 - a.space_time["large_mass"] / np.where(total > 0, total, 1), np.nan)
    for name, data, label, cmap, lim in (("space_time_small", small_frac, "small-particle mass fraction", "coolwarm_r", (0, 1)),
                                         ("space_time_mass", total, "mass per bin (kg)", "viridis", None)):
        fig, ax = plt.subplots(figsize=(7, 3.8))
        m = ax.pcolormesh(a.rev, centres, data.T, cmap=cmap, shading="nearest",
                          **({"vmin": lim[0], "vmax": lim[1]} if lim else {}))
        fig.colorbar(m, ax=ax, label=label)
        ax.set_xlabel("revolutions")
        ax.set_ylabel("axial position (m)")
        ax.set_title("Run B at the thesis's bed: " + label, fontsize=10)
        save(fig, out, f"run_b_bed_{name}.png")
        write_csv(out, f"run_b_bed_{name}.csv",
                  f"Run B at the thesis's bed: {label} in 100 axial bins (columns: bin centres, m from the end plate) per frame",
                  ["time_s", "revolutions"] + [f"{c:.4f}" for c in centres],
                  ([t, r] + [float(x) for x in row] for t, r, row in zip(a.t, a.rev, data)))

    # Each size's angle in its own bands, once there are bands (fig. 4.6).
    bands = band_angles(d, a, small_frac, centres, turning)
    write_csv(out, "run_b_bed_band_angles.csv",
              "Run B at the thesis's bed: the angle of repose (deg) of the particles in the axial bins that are nearly pure small\n"
              "(small mass fraction >= 0.8) and nearly pure large (<= 0.3) in each frame, with the bins' counts (of 100); the same\n"
              "fit over every particle beside tumbler analyze's angle_all, as a check of the fit",
              ["time_s", "revolutions", "small_bins", "large_bins", "angle_small_bands_deg", "angle_large_bands_deg",
               "angle_all_refit_deg", "angle_all_analyze_deg"], bands)
    small, large = a.small, a.large
    write_csv(out, "run_b_bed_angle_of_repose.csv",
              "Run B at the thesis's bed: dynamic angle of repose of the free surface (deg), all particles and each size's own surface",
              ["time_s", "revolutions", "all_deg", "small_deg", "large_deg"],
              zip(a.t, a.rev, a.angle_all, a.angle_species[:, small], a.angle_species[:, large]))
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.plot(a.rev[turning], a.angle_species[turning, small], lw=1, label="small")
    ax.plot(a.rev[turning], a.angle_species[turning, large], lw=1, label="large")
    if bands:
        bb = np.array([r[:6] for r in bands], dtype=float)
        ax.plot(bb[:, 1], bb[:, 4], "--", lw=1, color="C0", label="small bands (small fraction ≥ 0.8)")
        ax.plot(bb[:, 1], bb[:, 5], "--", lw=1, color="C1", label="large bands (small fraction ≤ 0.3)")
    ax.set_xlabel("revolutions")
    ax.set_ylabel("dynamic angle of repose (°)")
    ax.legend(fontsize=7)
    save(fig, out, "run_b_bed_angle_of_repose.png")

    # Block means over 5 turns of the ratio, its floor and each size's angle.
    blocks = []
    bb = np.array([r[:6] for r in bands], dtype=float) if bands else np.zeros((0, 6))
    b = 0.0
    while b < a.rev[-1]:
        sel = turning & (a.rev >= b) & (a.rev < b + 5)
        bsel = (bb[:, 1] >= b) & (bb[:, 1] < b + 5)
        if sel.sum() >= 2:
            blocks.append((b, min(b + 5, a.rev[-1]), ax_["ratio"][sel].mean(), ax_["floor_mean"][sel].mean(),
                           ax_["floor_hi95"][sel].mean(), np.nanmean(a.angle_species[sel, small]),
                           np.nanmean(a.angle_species[sel, large]),
                           np.nanmean(bb[bsel, 4]) if bsel.any() else np.nan, np.nanmean(bb[bsel, 5]) if bsel.any() else np.nan))
        b += 5
    write_csv(out, "run_b_bed_blocks.csv",
              "Run B at the thesis's bed: means over blocks of 5 revolutions (frames while turning)",
              ["first_rev", "last_rev", "ratio", "floor_mean", "floor_hi95", "angle_small_deg", "angle_large_deg",
               "angle_small_bands_deg", "angle_large_bands_deg"], blocks)
    k0 = int(np.argmax(turning)) if turning.any() else 0
    # Along the axis over the last 5 turns: the small fraction's range over the bins (bands) and
    # the total mass's spread over the bins (fig. 4.5: uniform).
    last5 = turning & (a.rev > a.rev[-1] - 5)
    first5 = turning & (a.rev <= a.rev[k0] + 5)
    prof_last = np.nanmean(small_frac[last5], axis=0) if last5.any() else np.full(len(centres), np.nan)
    prof_first = np.nanmean(small_frac[first5], axis=0) if first5.any() else np.full(len(centres), np.nan)
    mass_cv = float(np.mean([np.std(m) / np.mean(m) for m in total[last5]])) if last5.any() else np.nan
    write_csv(out, "run_b_bed_profile.csv",
              "Run B at the thesis's bed: small-particle mass fraction per axial bin, mean over the first 5 and the last 5 turns",
              ["axial_m", "small_fraction_first_5_turns", "small_fraction_last_5_turns"], zip(centres, prof_first, prof_last))
    summary["run_b_bed"] = {"small_fraction_min_last5": float(np.nanmin(prof_last)), "small_fraction_max_last5": float(np.nanmax(prof_last)),
                            "small_fraction_min_first5": float(np.nanmin(prof_first)), "small_fraction_max_first5": float(np.nanmax(prof_first)),
                            "total_mass_cv_last5": mass_cv, "time_reached_s": a.t[-1], "revolutions": a.rev[-1], "start_ratio": ax_["ratio"][k0],
                            "start_floor_mean": ax_["floor_mean"][k0], "start_floor_hi95": ax_["floor_hi95"][k0], "last_block_ratio": blocks[-1][2] if blocks else np.nan,
                            "last_block_floor": blocks[-1][3] if blocks else np.nan,
                            "angle_large_minus_small_last_block": blocks[-1][6] - blocks[-1][5] if blocks else np.nan}
    side_view(d, out, k0)


def surface_angle(x, h, sel, R, fit_fraction=0.6, bin_width_fraction=0.05, top_count=3, min_bins=3):
    """The free surface's angle (deg) as tumbler analyze fits it (analysis/angle_of_repose.hpp): the
    bed's extent from all particles (0.5-99.5% of x), its central fit_fraction cut into bins
    ~bin_width_fraction R wide, in each bin the mean (x, height) of the top_count highest selected
    centres, and a least-squares line through them."""
    lo, hi = np.percentile(x, [0.5, 99.5])
    margin = 0.5 * (1 - fit_fraction) * (hi - lo)
    a, b = lo + margin, hi - margin
    nb = max(1, int(round((b - a) / (bin_width_fraction * R))))
    edges = np.linspace(a, b, nb + 1)
    px, ph = [], []
    xs, hs = x[sel], h[sel]
    for k in range(nb):
        m = (xs >= edges[k]) & (xs < edges[k + 1])
        if not m.any():
            continue
        top = np.argsort(hs[m])[-top_count:]
        px.append(xs[m][top].mean())
        ph.append(hs[m][top].mean())
    if len(px) < min_bins:
        return np.nan
    return float(np.degrees(np.arctan(np.polyfit(px, ph, 1)[0])))


def band_angles(run_dir, a, small_frac, centres, turning):
    """Each size's angle of repose in its own bands (the thesis's fig. 4.6): per frame, the free
    surface of the particles in the axial bins that are nearly pure small (small mass fraction
    >= 0.8) and of those nearly pure large (<= 0.3), fitted as tumbler analyze fits a surface;
    and the same fit over every particle, to check against tumbler analyze's own angle."""
    path = os.path.join(run_dir, "trajectory.h5")
    with h5py.File(os.path.join(run_dir, "analysis", "analysis.h5"), "r") as f:
        e_x, e_up = f.attrs["e_x"], f.attrs["e_up"]
        centre, axis = f["drum"].attrs["center"], f["drum"].attrs["axis"]
    rows = []
    with h5py.File(path, "r") as f:
        for k in range(len(a.t)):
            if not turning[k]:
                continue
            g = f["frames/%06d" % k]
            rel = g["position"][()] - centre
            x, h = rel @ e_x, rel @ e_up
            axial = rel @ axis + 0.5 * a.L
            b = np.clip((axial / a.L * len(centres)).astype(int), 0, len(centres) - 1)
            small_bins, large_bins = small_frac[k] >= 0.8, small_frac[k] <= 0.3
            rows.append((a.t[k], a.rev[k], int(small_bins.sum()), int(large_bins.sum()),
                         surface_angle(x, h, small_bins[b], a.R) if small_bins.sum() >= 3 else np.nan,
                         surface_angle(x, h, large_bins[b], a.R) if large_bins.sum() >= 3 else np.nan,
                         surface_angle(x, h, np.ones(len(x), bool), a.R), a.angle_all[k]))
    return rows


def side_view(run_dir, out, first):
    """Run B seen from above the bed: particle centres on the (axial, across) plane when the drum
    starts and at the last frame, small and large coloured (the thesis's fig. 4.2)."""
    path = os.path.join(run_dir, "trajectory.h5")
    if not os.path.exists(path):
        return
    with h5py.File(path, "r") as f:
        n = int(f["frames"].attrs["count"])
        if n < 2:
            return
        radius = f["species/semi_axes"][()][:, 0]
        fig, axes = plt.subplots(2, 1, figsize=(9, 3.2), sharex=True)
        for ax, k in zip(axes, (min(first, n - 1), n - 1)):
            g = f["frames/%06d" % k]
            x, sp = g["position"][()], g["species"][()]
            big = radius[sp] > radius.min()
            ax.scatter(x[~big, 1], x[~big, 0], s=0.3, c="C0", lw=0, label="small")
            ax.scatter(x[big, 1], x[big, 0], s=1.2, c="C1", lw=0, label="large")
            ax.set_ylabel("across (m)", fontsize=7)
            ax.set_title(f"t = {float(g.attrs['time']):g} s, seen from above", fontsize=8)
        axes[0].legend(fontsize=6, loc="upper right", markerscale=4)
        axes[1].set_xlabel("axial position (m)")
    save(fig, out, "run_b_bed_side_view.png")


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    runs = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "docs", "thesis")
    os.makedirs(out, exist_ok=True)
    summary = {}
    run_a(runs, out, summary)
    run_c(runs, out, summary)
    run_b(runs, out, summary)
    # runs.csv keeps the rows of runs not present this time (a set may be run in several sittings).
    path = os.path.join(out, "runs.csv")
    if os.path.exists(path):
        with open(path) as f:
            for row in csv.DictReader(line for line in f if not line.startswith("#")):
                run = row.pop("run")
                if run not in summary:
                    summary[run] = {k: float(v) for k, v in row.items() if v not in ("", "nan")}
    keys = sorted({k for v in summary.values() for k in v})
    write_csv(out, "runs.csv", "per run: what it reached and the numbers docs/thesis.md quotes (see the figures' CSVs for how)",
              ["run"] + keys, ([run] + [summary[run].get(k, np.nan) for k in keys] for run in sorted(summary)))
    for run in sorted(summary):
        print(run, ", ".join(f"{k} {v:.4g}" for k, v in summary[run].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
