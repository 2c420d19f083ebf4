#!/usr/bin/python3
"""Plots of a Tumbler analysis.h5 (written by `tumbler analyze DIR`); see docs/analysis.md.

usage: plot_analysis.py DIR/analysis/analysis.h5 [--out DIR/analysis]

Needs numpy, matplotlib and h5py (Debian: python3-matplotlib python3-h5py; use /usr/bin/python3).
Writes into --out (default: the folder of the file):
  axial_segregation.png                 axial segregation ratio vs drum revolutions (thesis fig. 4.3)
  space_time_large_mass_fraction.png    large-particle mass fraction, axial position vs revolutions (fig. 4.4)
  space_time_total_mass.png             total mass per axial bin, axial position vs revolutions (fig. 4.5)
  angle_of_repose.png                   free-surface angle vs time, all particles and per species (fig. 4.6)
  radial_segregation.png                radial segregation index vs time (fig. 4.7)
  concentration_at_radii.png            small and large concentrations at the chosen radii vs time (fig. 4.9)
  radial_distribution.png               radial distributions at the first and last frame (fig. 4.10)
  snapshot_NNNNNN.png                   cross-section coloured by species, one per snapshot frame (figs 4.1, 4.8)
  lacey_index.png                       Lacey mixing index vs time
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray"]


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def edges_of(centres):
    """Cell edges around (possibly unevenly spaced) centres, for pcolormesh."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def save(fig, out, name):
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=120)
    plt.close(fig)


def with_floor(ax, x, group, key, prefix, colour, label, band_label):
    """group[key] against x with its random-mixture floor group[prefix + floor_*]: the 95% band
    shaded, its mean dotted."""
    ax.plot(x, group[key][()], color=colour, label=label)
    ax.fill_between(x, group[prefix + "floor_lo95"][()], group[prefix + "floor_hi95"][()], color=colour, alpha=0.2,
                    label=band_label)
    ax.plot(x, group[prefix + "floor_mean"][()], color=colour, ls=":", lw=1)


def finish_floor_plot(fig, ax, out, name, xlabel, ylabel, title):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)


def line_plot(out, name, x, ys, xlabel, ylabel, title, ylim=None):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, y in ys:
        ax.plot(x, y, marker="o" if len(x) < 30 else None, ms=3, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.grid(alpha=0.3)
    if len(ys) > 1:
        ax.legend()
    save(fig, out, name)


def space_time(out, name, rev, centres, data, label, title, cmap, vmin=None, vmax=None):
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    masked = np.ma.masked_invalid(np.asarray(data).T)
    m = ax.pcolormesh(edges_of(rev), edges_of(centres), masked, cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
    fig.colorbar(m, ax=ax, label=label)
    ax.set_xlabel("drum revolutions")
    ax.set_ylabel("axial position (m)")
    ax.set_title(title)
    save(fig, out, name)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("analysis_h5")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or os.path.dirname(os.path.abspath(a.analysis_h5))
    os.makedirs(out, exist_ok=True)
    with h5py.File(a.analysis_h5, "r") as f:
        names = [text(n) for n in f["species/name"][()]]
        small, large = int(f.attrs["small_species"]), int(f.attrs["large_species"])
        sname = names[small] if small >= 0 else "small"
        lname = names[large] if large >= 0 else "large"
        t = f["frames/time"][()]
        rev = f["frames/revolutions"][()]
        R = float(f["drum"].attrs["radius"])

        ax_g = f["axial_segregation"]
        if "floor_mean" in ax_g:
            # The ratio above its random-mixture floor (mean and 95% band of shuffled labels).
            fig, ax = plt.subplots(figsize=(7, 4))
            with_floor(ax, rev, ax_g, "ratio", "", "C0", "axial segregation ratio", "random mixture, 95%")
            finish_floor_plot(fig, ax, out, "axial_segregation.png", "drum revolutions", "axial segregation ratio",
                              "Axial segregation (eq. 4.1) and its random-mixture floor")
        else:
            line_plot(out, "axial_segregation.png", rev, [("", ax_g["ratio"][()])],
                      "drum revolutions", "axial segregation ratio", "Axial segregation (eq. 4.1)")
        centres = f["space_time/bin_centers"][()]
        space_time(out, "space_time_large_mass_fraction.png", rev, centres, f["space_time/large_mass_fraction"][()],
                   f"mass fraction of {lname}", "Large-particle mass fraction", "coolwarm", 0.0, 1.0)
        space_time(out, "space_time_total_mass.png", rev, centres, f["space_time/total_mass"][()],
                   "mass per bin (kg)", "Total mass along the axis", "viridis")

        ys = [("all", f["angle_of_repose/all_deg"][()])]
        per = f["angle_of_repose/species_deg"][()]
        for s, n in enumerate(names):
            ys.append((n, per[:, s]))
        line_plot(out, "angle_of_repose.png", t, ys, "time (s)", "angle of repose (deg)",
                  "Dynamic angle of repose of the free surface")

        rs = f["radial_segregation"]
        if "floor_mean" in rs:
            # The index above its random-mixture floor (mean and 95% band of shuffled labels), over
            # the drum and over the disc both species can reach.
            fig, ax = plt.subplots(figsize=(7, 4))
            with_floor(ax, t, rs, "index", "", "C0", "index, whole drum", "random mixture, 95%")
            if "shared_index" in rs and np.isfinite(rs["shared_index"][()]).any():
                with_floor(ax, t, rs, "shared_index", "shared_", "C1", "index, disc both species reach", None)
            finish_floor_plot(fig, ax, out, "radial_segregation.png", "time (s)", "radial segregation index",
                              "Radial segregation (eq. 4.2) and its random-mixture floor")
        else:
            line_plot(out, "radial_segregation.png", t, [("", rs["index"][()])], "time (s)",
                      "radial segregation index", "Radial segregation (eq. 4.2)")

        radii = f["concentration/radii_fraction"][()]
        cs, cl = f["concentration/small_per_area"][()], f["concentration/large_per_area"][()]
        fig, axs = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
        for j, r in enumerate(radii):
            axs[0].plot(t, cs[:, j], label=f"r = {r:g} R")
            axs[1].plot(t, cl[:, j], label=f"r = {r:g} R")
        for ax, n in zip(axs, (sname, lname)):
            ax.set_xlabel("time (s)")
            ax.set_ylabel("particles per unit area (1/m²)")
            ax.set_title(f"{n}")
            ax.grid(alpha=0.3)
            ax.legend()
        fig.suptitle(f"Concentration at radii (from the {text(f['concentration'].attrs['origin']).replace('_', ' ')})")
        save(fig, out, "concentration_at_radii.png")

        e = f["radial_distribution/edges"][()]
        mid = 0.5 * (e[1:] + e[:-1]) / R
        ds, dl = f["radial_distribution/small_per_area"][()], f["radial_distribution/large_per_area"][()]
        fig, axs = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
        for ax, d, n in zip(axs, (ds, dl), (sname, lname)):
            ax.plot(mid, d[0], marker="o", ms=3, label=f"first, t = {t[0]:g} s")
            ax.plot(mid, d[-1], marker="s", ms=3, label=f"last, t = {t[-1]:g} s")
            ax.set_xlabel("r / R")
            ax.set_ylabel("particles per unit area (1/m²)")
            ax.set_title(n)
            ax.grid(alpha=0.3)
            ax.legend()
        fig.suptitle("Radial distribution")
        save(fig, out, "radial_distribution.png")

        line_plot(out, "lacey_index.png", t, [("", f["lacey/index"][()])], "time (s)", "Lacey index M",
                  "Lacey mixing index (0 segregated, 1 random)", ylim=(-0.05, 1.1))

        for key in sorted(f["snapshots"].keys()):
            g = f["snapshots"][key]
            x, y = g["x"][()], g["y"][()]
            sp = g["species"][()].astype(int)
            fig, ax = plt.subplots(figsize=(5.6, 5.6))
            if "wall_segments" in g:
                # Mesh walls cut by the cross-section (a lifter drum's outline); the circle is the
                # cylinder holding them.
                ax.add_patch(plt.Circle((0, 0), R, fill=False, color="0.7", lw=0.8, ls="--"))
                sg = g["wall_segments"][()].reshape(-1, 4)
                for x0, y0, x1, y1 in sg:
                    ax.plot([x0, x1], [y0, y1], color="k", lw=1.2)
            else:
                ax.add_patch(plt.Circle((0, 0), R, fill=False, color="k", lw=1.2))
            colours = [COLOURS[s % len(COLOURS)] for s in sp]
            if len(x):
                ec = EllipseCollection(2 * g["semi_major"][()], 2 * g["semi_minor"][()], g["angle_deg"][()],
                                       units="xy", offsets=np.column_stack([x, y]), offset_transform=ax.transData,
                                       facecolors=colours, edgecolors="k", linewidths=0.1)
                ax.add_collection(ec)
            for s in sorted(set(sp.tolist())):
                ax.plot([], [], "o", color=COLOURS[s % len(COLOURS)], label=names[s])
            ax.set_xlim(-1.05 * R, 1.05 * R)
            ax.set_ylim(-1.05 * R, 1.05 * R)
            ax.set_aspect("equal")
            ax.set_xlabel("x (m), e_x = e_up × axis")
            ax.set_ylabel("height (m)")
            ax.set_title(f"frame {int(g.attrs['frame'])}, t = {float(g.attrs['time']):g} s, "
                         f"{float(g.attrs['revolutions']):.2f} rev")
            ax.legend(loc="upper right", fontsize=8)
            save(fig, out, f"snapshot_{key}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
