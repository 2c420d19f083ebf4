#!/usr/bin/python3
"""Figures and tables of docs/thesis.md from the runs of scripts/reproduce.

  scripts/thesis_figures.py RUNS_DIR [OUT_DIR]

RUNS_DIR holds one folder per run (run_c_pp, run_c_spbo, ..., run_a, run_b), each analysed by
`tumbler analyze` (scripts/reproduce does it when a run finishes; run `tumbler analyze DIR` by
hand for one still running). OUT_DIR (default docs/thesis) receives small PNGs and CSVs; a
figure whose runs are absent is left as it is, and runs.csv keeps the rows of absent runs:

  run_c_radial_index.png / .csv       Delta^seg against time, the four Run C mixtures (fig. 4.7),
                                      second seeds dotted, each with its Poisson floor
  run_c_concentration.png / .csv      small particles per unit area at 0.64 R and R (fig. 4.9)
  run_c_radial_distribution.png       small and large per unit area against r/R when the drum
                                      starts and at the end, 1 s of frames each (fig. 4.10)
  run_c_fill_*.png / .csv             the same for the four mixtures at the thesis's fill
                                      (thesis_run_c_*_fill.toml)
  run_a_radial_index.png              Delta^seg of Run A (fig. 4.1)
  run_b_axial.png                     axial segregation ratio against revolutions (fig. 4.3)
  run_b_angle_of_repose.png           angle of repose of each size against revolutions (fig. 4.6)
  run_b_blocks.csv                    axial ratio and each size's angle over blocks of 5 turns
  run_b_space_time_*.png              the space-time maps of tumbler analyze (figs. 4.4, 4.5)
  runs.csv                            per run: particles, simulated time reached, last frame's
                                      indices (means over the last quarter of the run)

Needs matplotlib (Debian: python3-matplotlib, for /usr/bin/python3).
"""
import csv
import math
import os
import sys

import matplotlib

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")  # a run may still be writing its trajectory

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MIXTURES = [
    ("run_c_pp", "prolate–prolate", "C0"),
    ("run_c_spbo", "small prolate–big oblate", "C1"),
    ("run_c_sobp", "small oblate–big prolate", "C2"),
    ("run_c_oo", "oblate–oblate", "C3"),
]
SEEDED = ("run_c_pp", "run_c_oo")  # the mixtures also run on a second seed (run_c_pp_seed2, ...)


def seed_run(name, suffix):
    return name + suffix + "_seed2" if name in SEEDED else None


def table(path):
    """Rows of a tumbler analyze CSV (comment lines skipped) as dicts of floats where possible."""
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    rows = []
    for r in csv.DictReader(lines):
        out = {}
        for k, v in r.items():
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                out[k] = v
        rows.append(out)
    return rows


def analysis(runs, name, file):
    path = os.path.join(runs, name, "analysis", file)
    return table(path) if os.path.exists(path) else None


def poisson_floor(row, n_small):
    """Delta^seg of a random mixture (docs/analysis.md): the Monte Carlo floor of the frame
    (floor_mean, labels shuffled over the frame's positions) where the analysis wrote one; for an
    older radial_segregation.csv without it, the Poisson estimate
    sqrt(2/pi) sqrt(1 + gamma) / (2 sqrt(n_s)), n_s the mean number of small particles per filled
    cell, which runs low when the cells hold few particles."""
    mc = row.get("floor_mean")
    if mc is not None and mc == mc:
        return mc
    cells = row["filled_cells"]
    if not cells or not n_small:
        return float("nan")
    ns = n_small / cells
    return math.sqrt(2 / math.pi) * math.sqrt(1 + row["gamma"]) / (2 * math.sqrt(ns))


def species_counts(runs, name):
    """(small, large) particle counts from the run's log-free source: the scene's total_count and
    the first frame's radial distribution (counts at the last frame)."""
    rows = analysis(runs, name, "radial_distribution.csv")
    if not rows:
        return None, None
    return (sum(r["small_count_last"] for r in rows), sum(r["large_count_last"] for r in rows))


def late_mean(t, v, frac=0.25):
    if not t:
        return float("nan")
    t_end = t[-1]
    t0 = t_end - frac * (t_end - t[0])
    sel = [x for tt, x in zip(t, v) if tt >= t0 and not math.isnan(x)]
    return sum(sel) / len(sel) if sel else float("nan")


def trend(t, v, start, block):
    """Least-squares slope of v against t (per second) from t = start on, fitted to means of
    blocks `block` s long (consecutive frames are correlated; the blocks are nearly independent),
    with its standard error; and the first and last block means."""
    blocks = []
    t0 = start
    while True:
        sel = [(tt, x) for tt, x in zip(t, v) if t0 <= tt < t0 + block and not math.isnan(x)]
        if len(sel) < 2 or t0 + block > t[-1] + 1e-9:
            break
        blocks.append((sum(a for a, _ in sel) / len(sel), sum(b for _, b in sel) / len(sel)))
        t0 += block
    n = len(blocks)
    if n < 3:
        return float("nan"), float("nan"), float("nan"), float("nan")
    mt = sum(a for a, _ in blocks) / n
    mv = sum(b for _, b in blocks) / n
    sxx = sum((a - mt) ** 2 for a, _ in blocks)
    slope = sum((a - mt) * (b - mv) for a, b in blocks) / sxx
    resid = sum((b - mv - slope * (a - mt)) ** 2 for a, b in blocks)
    se = math.sqrt(resid / (n - 2) / sxx)
    return slope, se, blocks[0][1], blocks[-1][1]


def radial_index(runs, name):
    """(rows, t, Delta^seg, floor) of a run's radial_segregation.csv, or None if not analysed."""
    rows = analysis(runs, name, "radial_segregation.csv")
    if not rows:
        return None
    ns, _ = species_counts(runs, name)
    return (rows, [r["time_s"] for r in rows], [r["radial_segregation_index"] for r in rows],
            [poisson_floor(r, ns) for r in rows])


def index_summary(t, d, fl):
    slope, se, first, last = trend(t, d, 2.0, 2.0)
    return {"time": t[-1], "radial_index_late": late_mean(t, d), "floor_late": late_mean(t, fl),
            "radial_index_slope_per_s": slope, "radial_index_slope_se": se,
            "radial_index_first_block": first, "radial_index_last_block": last}


def save(fig, out, name):
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=75)
    plt.close(fig)


def run_c(runs, out, summary, suffix=""):
    """The four Run C mixtures of one set: suffix "" the reduced drum (thesis_run_c_*_reduced.toml),
    "_fill" the drum at the thesis's fill (thesis_run_c_*_fill.toml). Skipped when none ran."""
    mixtures = [(name + suffix, label, colour) for name, label, colour in MIXTURES]
    seeds = {name + suffix: seed_run(name, suffix) for name, _, _ in MIXTURES}
    if not any(analysis(runs, name, "radial_segregation.csv") for name, _, _ in mixtures):
        return
    tag = "run_c" + suffix
    where = " at the thesis's fill" if suffix else ""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    with open(os.path.join(out, tag + "_radial_index.csv"), "w") as f:
        f.write("# Delta^seg (thesis eq. 4.2) against time; floor: Poisson expectation of a random mixture\n")
        f.write("run,time_s,revolutions,radial_segregation_index,poisson_floor\n")
        for name, label, colour in mixtures:
            for run, style in ((name, "-"), (seeds.get(name), ":")):
                if not run:
                    continue
                ri = radial_index(runs, run)
                if not ri:
                    continue
                rows, t, d, fl = ri
                for r, floor in zip(rows, fl):
                    f.write(f"{run},{r['time_s']:.4g},{r['revolutions']:.4g},{r['radial_segregation_index']:.5g},{floor:.5g}\n")
                ax.plot(t, d, style, color=colour, lw=1.2, label=label + (" (seed 2)" if style == ":" else ""))
                if style == "-":
                    ax.plot(t, fl, "--", color=colour, lw=0.6, alpha=0.7)
                summary[run] = index_summary(t, d, fl)
    ax.axvline(1.5, color="0.6", lw=0.8)
    ax.text(1.55, ax.get_ylim()[1] * 0.97, "drum starts", fontsize=7, va="top", color="0.4")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("radial segregation index Δ^seg")
    ax.set_title("Run C" + where + ": Δ^seg (eq. 4.2), dashed: random-mixture floor", fontsize=10)
    ax.legend(fontsize=7)
    save(fig, out, tag + "_radial_index.png")

    fig, axes = plt.subplots(2, 2, figsize=(8, 6), sharex=True)
    with open(os.path.join(out, tag + "_concentration.csv"), "w") as f:
        f.write("# small particles per unit area (1/m^2) in the annuli at 0.64 R and at R (width 0.1 R)\n")
        f.write("run,time_s,small_per_area_0.64R,small_per_area_R,large_per_area_0.64R,large_per_area_R\n")
        for (name, label, colour), ax in zip(mixtures, axes.flat):
            rows = analysis(runs, name, "concentration_at_radii.csv")
            ax.set_title(label, fontsize=9)
            if not rows:
                continue
            keys = rows[0].keys()
            k064 = next(k for k in keys if k.startswith("small_per_area_r0.64"))
            k1 = next(k for k in keys if k.startswith("small_per_area_r1"))
            l064 = next(k for k in keys if k.startswith("large_per_area_r0.64"))
            l1 = next(k for k in keys if k.startswith("large_per_area_r1"))
            t = [r["time_s"] for r in rows]
            ax.plot(t, [r[k064] for r in rows], color="C0", lw=1, label="small, 0.64 R")
            ax.plot(t, [r[k1] for r in rows], color="C3", lw=1, label="small, R")
            ax2 = ax.twinx()
            ax2.plot(t, [r[l064] for r in rows], ":", color="C0", lw=1, label="large, 0.64 R")
            ax2.plot(t, [r[l1] for r in rows], ":", color="C3", lw=1, label="large, R")
            ax2.tick_params(labelsize=7)
            ax2.legend(fontsize=6, loc="lower right")
            for r in rows:
                f.write(f"{name},{r['time_s']:.4g},{r[k064]:.5g},{r[k1]:.5g},{r[l064]:.5g},{r[l1]:.5g}\n")
            ax.legend(fontsize=6, loc="upper right")
            entry = summary.setdefault(name, {})
            for key, col in (("small_064", k064), ("small_R", k1), ("large_064", l064), ("large_R", l1)):
                slope, se, first, last = trend(t, [r[col] for r in rows], 2.0, 2.0)
                entry.update({key + "_first_block": first, key + "_last_block": last,
                              key + "_slope_per_s": slope, key + "_slope_se": se})
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("small per m² (solid); large, right axis (dotted)", fontsize=7)
    save(fig, out, tag + "_concentration.png")

    # Radial distributions when the drum starts (the bed has settled) and at the end, each the
    # mean of 1 s of frames (analysis.h5 holds every frame's).
    import h5py
    import numpy as np

    fig, axes = plt.subplots(2, 2, figsize=(8, 6), sharex=True)
    for (name, label, colour), ax in zip(mixtures, axes.flat):
        path = os.path.join(runs, name, "analysis", "analysis.h5")
        ax.set_title(label, fontsize=9)
        if not os.path.exists(path):
            continue
        with h5py.File(path, "r") as f:
            t = f["frames/time"][()]
            edges = f["radial_distribution/edges"][()]
            R = edges[-1]
            r = 0.5 * (edges[1:] + edges[:-1]) / R
            area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
            inner = edges[1:] <= 0.2 * R + 1e-12
            for kind, c in (("small", "C0"), ("large", "C3")):
                d = f[f"radial_distribution/{kind}_per_area"][()]
                first = d[(t >= 1.5) & (t < 2.5)].mean(axis=0)
                last = d[t > t[-1] - 1.0].mean(axis=0)
                ax.plot(r, first, ":", color=c, lw=1, label=f"{kind}, t = 1.5–2.5 s")
                ax.plot(r, last, "-", color=c, lw=1.2, label=f"{kind}, last 1 s")
                if inner.any():  # per unit area within 0.2 R (the thesis's fig. 4.15 near the core)
                    entry = summary.setdefault(name, {})
                    entry[kind + "_within_0.2R_first"] = float((first * area)[inner].sum() / area[inner].sum())
                    entry[kind + "_within_0.2R_last"] = float((last * area)[inner].sum() / area[inner].sum())
        ax.legend(fontsize=6)
    for ax in axes[1]:
        ax.set_xlabel("r / R")
    for ax in axes[:, 0]:
        ax.set_ylabel("particles per m²")
    save(fig, out, tag + "_radial_distribution.png")


def run_a(runs, out, summary):
    ri = radial_index(runs, "run_a")
    if not ri:
        return
    rows, t, d, fl = ri
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(t, d, lw=1.2, label="Δ^seg")
    ax.plot(t, fl, "--", lw=0.8, label="random-mixture floor")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("radial segregation index")
    ax.set_title("Run A (3,400 spheres): radial core")
    ax.legend(fontsize=8)
    save(fig, out, "run_a_radial_index.png")
    summary["run_a"] = index_summary(t, d, fl)


def run_b(runs, out, summary):
    rows = analysis(runs, "run_b", "axial_segregation.csv")
    if rows:
        rev = [r["revolutions"] for r in rows]
        fig, ax = plt.subplots(figsize=(6, 3.6))
        ax.plot(rev, [r["axial_segregation_ratio"] for r in rows], lw=1.2)
        ax.set_xlabel("revolutions")
        ax.set_ylabel("axial segregation ratio Δ (eq. 4.1)")
        ax.set_title("Run B (L = 4 D)")
        save(fig, out, "run_b_axial.png")
        summary["run_b"] = {"time": rows[-1]["time_s"],
                            "axial_ratio_late": late_mean(rev, [r["axial_segregation_ratio"] for r in rows])}
    rows = analysis(runs, "run_b", "angle_of_repose.csv")
    if rows:
        rev = [r["revolutions"] for r in rows]
        fig, ax = plt.subplots(figsize=(6, 3.6))
        for k in rows[0]:
            if k.startswith("angle_") and k.endswith("_deg"):
                ax.plot(rev, [r[k] for r in rows], lw=1, label=k[6:-4])
        ax.set_xlabel("revolutions")
        ax.set_ylabel("dynamic angle of repose (°)")
        ax.legend(fontsize=8)
        save(fig, out, "run_b_angle_of_repose.png")
        for k in rows[0]:
            if k.startswith("angle_") and k.endswith("_deg"):
                summary.setdefault("run_b", {})[k] = late_mean(rev, [r[k] for r in rows])
    # Means over blocks of 5 turns from the start of rotation: the axial ratio and each size's
    # angle of repose (does the difference between the sizes grow with the turns? fig. 4.6).
    axial = analysis(runs, "run_b", "axial_segregation.csv")
    if axial and rows:
        keys = [k for k in rows[0] if k.startswith("angle_") and k.endswith("_deg")]
        with open(os.path.join(out, "run_b_blocks.csv"), "w") as f:
            f.write("# Run B: means over blocks of 5 revolutions (frames with revolutions in [first, last), turning)\n")
            f.write("first_rev,last_rev,frames,axial_segregation_ratio," + ",".join(keys) + "\n")
            b = 0.0
            while b < axial[-1]["revolutions"]:
                a_sel = [r["axial_segregation_ratio"] for r in axial if b <= r["revolutions"] < b + 5 and r["revolutions"] > 0]
                r_sel = [r for r in rows if b <= r["revolutions"] < b + 5 and r["revolutions"] > 0]
                if a_sel:
                    means = [sum(r[k] for r in r_sel) / len(r_sel) if r_sel else float("nan") for k in keys]
                    f.write(f"{b:g},{b + 5:g},{len(a_sel)},{sum(a_sel) / len(a_sel):.4f}," +
                            ",".join(f"{m:.3f}" for m in means) + "\n")
                b += 5
    # The space-time maps drawn by tumbler analyze (figs. 4.4, 4.5).
    import shutil

    for name in ("space_time_large_mass_fraction.png", "space_time_total_mass.png"):
        src = os.path.join(runs, "run_b", "analysis", name)
        if os.path.exists(src):
            shutil.copyfile(src, os.path.join(out, "run_b_" + name))


def snapshots(runs, out, name, label):
    """The first and last snapshot PNGs of tumbler analyze, side by side, small."""
    import glob

    import matplotlib.image as mpimg

    files = sorted(glob.glob(os.path.join(runs, name, "analysis", "snapshot_*.png")))
    if len(files) < 2:
        return
    fig, axes = plt.subplots(1, 2, figsize=(8, 4))
    for ax, f in zip(axes, (files[0], files[-1])):
        ax.imshow(mpimg.imread(f))
        ax.axis("off")
    fig.suptitle(label, fontsize=10)
    save(fig, out, f"{name}_snapshots.png")


def side_view(runs, out, name):
    """Run B seen from the side: particle centres on the (axial, height) plane when the drum starts
    and at the last frame, small and large coloured (the thesis's fig. 4.2)."""
    path = os.path.join(runs, name, "trajectory.h5")
    if not os.path.exists(path):
        return
    import h5py
    import numpy as np

    with h5py.File(path, "r") as f:
        n = int(f["frames"].attrs["count"])
        if n < 2:
            return
        radius = f["species/semi_axes"][()][:, 0]
        # The settled bed when the drum starts (t = 1.5 s in the reduced scenes) and the last frame.
        first = next((k for k in range(n) if float(f["frames/%06d" % k].attrs["time"]) >= 1.5 - 1e-9), 0)
        fig, axes = plt.subplots(2, 1, figsize=(8, 3.4), sharex=True)
        for ax, k in zip(axes, (first, n - 1)):
            g = f["frames/%06d" % k]
            x, sp = g["position"][()], g["species"][()]
            order = np.argsort(x[:, 0])
            big = radius[sp[order]] > radius.min()
            ax.scatter(x[order, 1][~big], x[order, 2][~big], s=1.5, c="C0", lw=0, label="small")
            ax.scatter(x[order, 1][big], x[order, 2][big], s=5, c="C1", lw=0, label="large")
            ax.set_aspect("equal")
            ax.set_ylabel("height (m)", fontsize=7)
            ax.set_title(f"t = {float(g.attrs['time']):g} s", fontsize=8)
        axes[0].legend(fontsize=6, loc="upper right", markerscale=3)
        axes[1].set_xlabel("axial position (m)")
    save(fig, out, f"{name}_side_view.png")


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    runs = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "docs", "thesis")
    os.makedirs(out, exist_ok=True)
    summary = {}
    run_c(runs, out, summary)
    run_c(runs, out, summary, "_fill")
    run_a(runs, out, summary)
    run_b(runs, out, summary)
    for name, label, _ in MIXTURES:
        snapshots(runs, out, name, "Run C " + label + ": first and last snapshot")
        snapshots(runs, out, name + "_fill", "Run C " + label + " at the thesis's fill: first and last snapshot")
    snapshots(runs, out, "run_a", "Run A: first and last snapshot")
    side_view(runs, out, "run_b")
    # runs.csv keeps the rows of runs not present this time (a set may be run in several sittings).
    path = os.path.join(out, "runs.csv")
    if os.path.exists(path):
        for row in table(path):
            run = row.pop("run")
            if run not in summary:
                summary[run] = {k: v for k, v in row.items() if isinstance(v, float) and not math.isnan(v)}
    keys = sorted({k for v in summary.values() for k in v})
    with open(path, "w") as f:
        f.write("# per run: simulated time reached (s) and means over the last quarter of it\n")
        f.write("run," + ",".join(keys) + "\n")
        for run in sorted(summary):
            f.write(run + "," + ",".join(f"{summary[run].get(k, float('nan')):.5g}" for k in keys) + "\n")
    for run in sorted(summary):
        print(run, ", ".join(f"{k} {v:.4g}" for k, v in summary[run].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
