#!/usr/bin/env python3
"""Projected scaling of a run divided among MPI ranks (docs/scaling.md).

Time per step on P ranks = compute + halo compute + messages + reductions + rebuild messages:
  compute      c * N/P                  c: measured seconds per particle-step on one core
  halo         c * N/P * kappa * g(P)   g: ghosts / owned on the busiest rank, from the decomposition
                                        of the bed (RCB as kernels/engine/decomposition.cpp does it);
                                        kappa: the measured cost of a ghost relative to an owned particle
  messages     sum over neighbour ranks of 2 alpha + bytes / beta   (13 doubles a ghost, each step)
  reductions   2 allreduces of a few doubles: 2 * alpha_r * ceil(log2 P)
  rebuilds     every k steps: alltoall of counts and migrants, and the new ghosts: (P alpha + bytes/beta) / k
  imbalance    the decomposition keeps the heaviest rank within `imbalance` of the mean
Inputs: --rate (particle-steps/s on one core), --kappa, the bed geometry (drum R, L, fill by particle
count and sizes), the halo (2 r_max + skin) and the interconnect (alpha, beta, alpha_r).
Prints strong- and weak-scaling tables as JSON lines and a Markdown table.
"""
import argparse
import json
import math

import numpy as np


def bed_points(n, R, L, r_small, r_large, frac_large_mass, packing, rng, axis_len=None):
    """n particle centres filling a settled bed (a circular segment at the bottom of a drum of
    radius R, axis y, length L): the segment's area holds the particles' bulk volume."""
    vs, vl = 4 / 3 * math.pi * r_small ** 3, 4 / 3 * math.pi * r_large ** 3
    # Equal mass fractions by default: number ratio from the mass fraction.
    nl_over_ns = (frac_large_mass / vl) / ((1 - frac_large_mass) / vs)
    n_large = n * nl_over_ns / (1 + nl_over_ns)
    solid = n_large * vl + (n - n_large) * vs
    area = solid / packing / L
    # Depth h of the segment with this area (bisection).
    lo, hi = 0.0, 2 * R
    for _ in range(80):
        h = 0.5 * (lo + hi)
        a = R * R * math.acos((R - h) / R) - (R - h) * math.sqrt(max(2 * R * h - h * h, 0.0))
        lo, hi = (h, hi) if a < area else (lo, h)
    h = 0.5 * (lo + hi)
    pts = []
    while len(pts) < n:
        m = 4 * n
        x = rng.uniform(-R, R, m)
        z = rng.uniform(-R, -R + h, m)
        ok = x * x + z * z < R * R
        y = rng.uniform(-L / 2, L / 2, m)
        pts.extend(zip(x[ok], y[ok], z[ok]))
    p = np.array(pts[:n])
    large = rng.random(n) < n_large / n
    return p, large, h


def bisect(p, w, parts):
    """RCB as kernels/engine/decomposition.cpp: a cut across the longest extent at the weighted
    median giving each side its share of the ranks. Returns boxes (lo, hi) of 3 each."""
    inf = float("inf")
    boxes = [None] * parts

    def split(idx, parts_, first, lo, hi):
        if parts_ == 1:
            boxes[first] = (lo.copy(), hi.copy())
            return
        left = parts_ // 2
        q = p[idx]
        ext = q.max(axis=0) - q.min(axis=0) if len(idx) else np.zeros(3)
        axis = int(np.argmax(ext))
        order = idx[np.argsort(q[:, axis], kind="stable")]
        cw = np.cumsum(w[order])
        target = cw[-1] * left / parts_ if len(order) else 0
        m = int(np.searchsorted(cw - 0.5 * w[order], target))
        m = min(max(m, 1), len(order) - 1) if len(order) > 1 else 0
        cut = 0.5 * (p[order[m - 1], axis] + p[order[m], axis]) if len(order) > 1 else 0.0
        lhi, rlo = hi.copy(), lo.copy()
        lhi[axis] = cut
        rlo[axis] = cut
        split(order[:m], left, first, lo, lhi)
        split(order[m:], parts_ - left, first + left, rlo, hi)

    split(np.arange(len(p)), parts, 0, np.full(3, -inf), np.full(3, inf))
    return boxes


def ghosts(p, boxes, halo):
    """Per rank: owned particles, ghosts (others' particles within their reach `halo` (one per
    particle: r + r_max + skin, as the engine) of its box), neighbours."""
    P = len(boxes)
    owner = np.zeros(len(p), dtype=int)
    for r, (lo, hi) in enumerate(boxes):
        inside = np.all((p >= lo) & (p < hi), axis=1)
        owner[inside] = r
    owned = np.bincount(owner, minlength=P)
    ghost = np.zeros(P)
    neighbours = np.zeros(P)
    pairs = np.zeros((P, P))
    for r, (lo, hi) in enumerate(boxes):
        d = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        near = (np.sqrt((d * d).sum(axis=1)) < halo) & (owner != r)
        ghost[r] = near.sum()
        src = np.bincount(owner[near], minlength=P)
        pairs[r] = src
        neighbours[r] = (src > 0).sum()
    return owned, ghost, neighbours, pairs


def step_time(N_per_rank, g, neighbours, ghosts_per_neighbour, P, a):
    compute = N_per_rank / a.rate
    halo = compute * a.kappa * g
    msgs = neighbours * (2 * a.alpha + ghosts_per_neighbour * 13 * 8 / a.beta) if P > 1 else 0.0
    reduce_ = 2 * a.alpha_r * math.ceil(math.log2(P)) if P > 1 else 0.0
    rebuild = (P * a.alpha + 2 * neighbours * ghosts_per_neighbour * 15 * 8 / a.beta) / a.rebuild_every if P > 1 else 0.0
    wait = (compute + halo) * a.imbalance if P > 1 else 0.0
    return {"compute": compute, "halo": halo, "messages": msgs, "reductions": reduce_, "rebuilds": rebuild, "imbalance": wait,
            "total": compute + halo + msgs + reduce_ + rebuild + wait}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--name", default="run")
    ap.add_argument("--particles", type=int, default=50000)
    ap.add_argument("--radius", type=float, default=0.1, help="drum radius (m)")
    ap.add_argument("--length", type=float, default=1.6, help="drum length (m)")
    ap.add_argument("--r-small", type=float, default=0.0012)
    ap.add_argument("--r-large", type=float, default=0.0024, help="largest bounding radius (m)")
    ap.add_argument("--large-mass-fraction", type=float, default=0.5)
    ap.add_argument("--packing", type=float, default=0.6)
    ap.add_argument("--skin", type=float, default=None, help="neighbour skin (m); default 0.2 r_small as the engine")
    ap.add_argument("--bound-small", type=float, default=None, help="bounding radius of the small particles (m; default r_small: "
                    "spheres); for non-spheres r_small/r_large are then volume-equivalent radii")
    ap.add_argument("--bound-large", type=float, default=None, help="bounding radius of the large particles (m; default r_large)")
    ap.add_argument("--rate", type=float, required=True, help="particle-steps/s on one core (measured)")
    ap.add_argument("--kappa", type=float, default=1.0, help="cost of a ghost over an owned particle (measured)")
    ap.add_argument("--weight", type=float, default=1.0, help="RCB weight of a particle (6 for a superquadric; uniform beds: any)")
    ap.add_argument("--alpha", type=float, default=1.5e-6, help="point-to-point latency (s)")
    ap.add_argument("--beta", type=float, default=10e9, help="bandwidth (bytes/s)")
    ap.add_argument("--alpha-r", type=float, default=2e-6, help="latency of one stage of a small allreduce (s)")
    ap.add_argument("--rebuild-every", type=float, default=40, help="steps between rebuilds (measured)")
    ap.add_argument("--imbalance", type=float, default=0.05, help="mean wait of the ranks for the heaviest (fraction)")
    ap.add_argument("--ranks", default="1,2,4,8,16,32,64")
    ap.add_argument("--weak-slab", type=float, default=0.2, help="weak scaling: drum length per rank (m)")
    ap.add_argument("--seed", type=int, default=3)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    skin = a.skin if a.skin is not None else 0.2 * a.r_small
    r_big = a.bound_large if a.bound_large is not None else a.r_large
    r_sml = a.bound_small if a.bound_small is not None else a.r_small
    halo = 2 * r_big + skin
    reach = lambda large: np.where(large, 2 * r_big + skin, r_sml + r_big + skin)
    ranks = [int(x) for x in a.ranks.split(",")]
    rows = []
    def row(scaling, P, p, large):
        """The decomposition of bed p on P ranks and the busiest rank's step."""
        owned, gh, nb, _ = ghosts(p, bisect(p, np.full(len(p), a.weight), P), reach(large))
        busiest = int(np.argmax(owned + a.kappa * gh))
        g = gh[busiest] / max(owned[busiest], 1)
        t = step_time(owned[busiest], g, nb[busiest], gh[busiest] / max(nb[busiest], 1), P, a)
        return {"model": a.name, "scaling": scaling, "ranks": P, "particles": len(p), "per_rank": int(owned[busiest]),
                "ghost_fraction_busiest": round(float(g), 4), "ghost_fraction_mean": round(float(gh.sum() / owned.sum()), 4),
                "neighbours": int(nb[busiest]), "step_s": t["total"], "parts": {k: v for k, v in t.items() if k != "total"}}

    # Strong scaling: the scene's N on P ranks.
    p, large, depth = bed_points(a.particles, a.radius, a.length, a.r_small, a.r_large, a.large_mass_fraction, a.packing, rng)
    t1 = None
    for P in ranks:
        r = row("strong", P, p, large)
        t1 = t1 or r["step_s"]
        r.update(speedup=t1 / r["step_s"], efficiency=t1 / r["step_s"] / P)
        rows.append(r)
    # Weak scaling: a slab of the same bed per rank; the drum P slabs long.
    n_slab = int(round(a.particles * a.weak_slab / a.length))
    t1 = None
    for P in ranks:
        q, qlarge, _ = bed_points(n_slab * P, a.radius, a.weak_slab * P, a.r_small, a.r_large, a.large_mass_fraction, a.packing, rng)
        r = row("weak", P, q, qlarge)
        t1 = t1 or r["step_s"]
        r.update(efficiency=t1 / r["step_s"])
        rows.append(r)
    for r in rows:
        print(json.dumps(r))
    print(f"\n{a.name}: bed depth {depth * 1000:.1f} mm, halo up to {halo * 1000:.2f} mm, {a.rate:.3g} particle-steps/s a core, kappa {a.kappa}")
    print("| scaling | ranks | particles | per rank | ghosts / owned (busiest; mean) | step (ms) | comm share | efficiency |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        comm = sum(r["parts"][k] for k in ("messages", "reductions", "rebuilds")) / r["step_s"]
        print(f"| {r['scaling']} | {r['ranks']} | {r['particles']} | {r['per_rank']} | {100 * r['ghost_fraction_busiest']:.1f}%; {100 * r['ghost_fraction_mean']:.1f}% | "
              f"{1000 * r['step_s']:.3f} | {100 * comm:.1f}% | {100 * r['efficiency']:.0f}% |")


if __name__ == "__main__":
    main()
