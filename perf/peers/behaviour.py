#!/usr/bin/python3
"""The peers' drum, behaviour side by side: bed angle against time for LAMMPS, LIGGGHTS and
Tumbler, measured the same way for all three.

Each frame is put in the drum's own frame (axis a, up = -g, e_x = up x a, centre on the axis) and
two angles are taken:
  com : direction of the bed's centre of mass (mass-weighted) from the axis, against straight
        down: atan2(u_cm, -h_cm). For a flat free surface the bed is a circular segment whose
        centroid lies on the surface normal through the axis, so this is the surface inclination.
  fit : least-squares line through the top of the bed: bins of 4 mm in u over the middle 60 % of
        the chord; in each bin the surface is the median of the five highest (h + r).
Reads LAMMPS and LIGGGHTS 'dump custom' text files (columns x y z and radius or diameter) and
Tumbler's trajectory.h5 (docs/output.md). Needs numpy (and h5py for Tumbler): /usr/bin/python3.

usage: behaviour.py [--lammps DUMP...] [--liggghts DUMP...] [--tumbler trajectory.h5]
                    [--dt-lammps 1e-5] [--dt-liggghts 1e-5] [--tumbler-start 0.4] [--json OUT]
"""
import argparse
import json
import math
import re

import numpy as np

R = 0.07


def read_dump(path):
    with open(path) as f:
        lines = f.read().splitlines()
    step = int(lines[lines.index("ITEM: TIMESTEP") + 1])
    k = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    c = {n: j for j, n in enumerate(cols)}
    rows = np.array([[float(w) for w in line.split()] for line in lines[k + 1:] if line.strip()])
    x = rows[:, [c["x"], c["y"], c["z"]]]
    r = 0.5 * rows[:, c["diameter"]] if "diameter" in c else rows[:, c["radius"]]
    return step, x, r


def angles(x, r, axis, up, centre):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    up = np.asarray(up, float) / np.linalg.norm(up)
    ex = np.cross(up, a)
    p = x - np.asarray(centre, float)
    u, h = p @ ex, p @ up
    m = r ** 3
    com = math.degrees(math.atan2(np.sum(m * u) / np.sum(m), -np.sum(m * h) / np.sum(m)))
    # Free surface: top of the bed per 4 mm bin of u, middle 60 % of the occupied chord.
    top = h + r
    lo, hi = np.min(u), np.max(u)
    mid, half = 0.5 * (lo + hi), 0.3 * (hi - lo)
    us, hs = [], []
    for b0 in np.arange(mid - half, mid + half, 0.004):
        sel = (u >= b0) & (u < b0 + 0.004)
        if np.count_nonzero(sel) < 5:
            continue
        us.append(b0 + 0.002)
        hs.append(np.median(np.sort(top[sel])[-5:]))
    fit = math.degrees(math.atan(abs(np.polyfit(us, hs, 1)[0]))) if len(us) >= 3 else float("nan")
    return abs(com), fit


def series(frames):
    return [{"t": t, "com_deg": c, "fit_deg": f} for t, c, f in frames]


def summary(frames, t_from):
    late = [f for f in frames if f["t"] >= t_from - 1e-9]
    out = {"frames": len(late), "from_t": t_from}
    for k in ("com_deg", "fit_deg"):
        v = np.array([f[k] for f in late if not math.isnan(f[k])])
        out[k + "_mean"] = float(np.mean(v)) if len(v) else float("nan")
        out[k + "_std"] = float(np.std(v)) if len(v) else float("nan")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lammps", nargs="*", default=[])
    ap.add_argument("--liggghts", nargs="*", default=[])
    ap.add_argument("--tumbler")
    ap.add_argument("--dt-lammps", type=float, default=1e-5)
    ap.add_argument("--dt-liggghts", type=float, default=1e-5)
    ap.add_argument("--tumbler-start", type=float, default=0.4, help="time the drum starts turning in the Tumbler scene (s)")
    ap.add_argument("--late", type=float, default=0.5, help="statistics over rotation times >= this (s)")
    ap.add_argument("--json")
    a = ap.parse_args()
    result = {}
    # LAMMPS deck: axis z through (0, 0), gravity -y. LIGGGHTS deck: axis y through the origin, gravity -z.
    for name, files, dt, axis, up in (("lammps", a.lammps, a.dt_lammps, (0, 0, 1), (0, 1, 0)),
                                      ("liggghts", a.liggghts, a.dt_liggghts, (0, 1, 0), (0, 0, 1))):
        if not files:
            continue
        frames = []
        first = None  # the rotation starts at the first dump (a restart may keep the settling steps)
        for fn in sorted(files, key=lambda s: int(re.findall(r"\d+", s)[-1])):
            step, x, r = read_dump(fn)
            first = step if first is None else first
            frames.append(((step - first) * dt, *angles(x, r, axis, up, (0, 0, 0))))
        result[name] = {"series": series(frames)}
    if a.tumbler:
        import h5py
        with h5py.File(a.tumbler, "r") as f:
            sp_radius = f["species/bounding_radius"][:]
            drum = f["drum"].attrs if "drum" in f else None
            axis = tuple(drum["axis"]) if drum is not None and "axis" in drum else (0, 1, 0)
            centre = tuple(drum["center"]) if drum is not None and "center" in drum else (0, 0, 0)
            frames = []
            for k in sorted((k for k in f["frames"].keys()), key=lambda s: int(re.findall(r"\d+", s)[-1])):
                g = f["frames"][k]
                t = float(g.attrs["time"]) - a.tumbler_start
                if t < -1e-9:
                    continue
                frames.append((t, *angles(g["position"][:], sp_radius[g["species"][:]], axis, (0, 0, 1), centre)))
        result["tumbler"] = {"series": series(frames)}
    for name, d in result.items():
        d["summary"] = summary(d["series"], a.late)
        s = d["summary"]
        print(f"{name:9s} com {s['com_deg_mean']:5.1f} ± {s['com_deg_std']:4.1f} deg   fit {s['fit_deg_mean']:5.1f} ± "
              f"{s['fit_deg_std']:4.1f} deg   ({s['frames']} frames from t = {s['from_t']:g} s of rotation)")
        print("          " + "  ".join(f"{f['t']:.1f}:{f['com_deg']:.1f}/{f['fit_deg']:.1f}" for f in d["series"]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
