#!/usr/bin/python3
"""Pareto plots of the speed/accuracy study: reads the JSON lines of bench_tradeoff and draws
(a) spheres: error against cost for dt / T_R in double and float, (b) superquadrics: contact-force
error against the time of a warm-started pair solve for each Newton tolerance, iteration cap and
curvature rule.
usage: perf/plot_tradeoff.py TRADEOFF.jsonl OUT.png [RATE_DOUBLE RATE_FLOAT]
RATE_*: particle-steps/s of the 18k drum (default: the cost lines of the same file)."""
import json
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
    rate = {"double": None, "float": None}
    for r in rows:
        if r.get("study") == "precision" and r.get("scene") == "spheres_18k" and "setting" in r:
            rate[r["setting"]] = r["particle_steps_per_s"]
    if len(sys.argv) > 4:
        rate = {"double": float(sys.argv[3]), "float": float(sys.argv[4])}
    n = 18000
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    for prec, mark in (("double", "o-"), ("float", "s--")):
        pts = sorted(((r["dt_over_rayleigh"], r) for r in rows if r.get("study") == "dt" and r.get("precision") == prec),
                     key=lambda t: t[0])
        if not pts or not rate[prec]:
            continue
        cost = [n / (rate[prec] * r["dt"]) for _, r in pts]  # wall seconds per simulated second
        for key, label in (("restitution_error", "restitution"), ("elastic_energy_error", "energy of an elastic impact"),
                           ("peak_force_error", "peak Hertz force")):
            a.plot(cost, [max(abs(r[key]), 1e-7) for _, r in pts], mark, label=f"{label}, {prec}")
        if prec == "double":
            for (f, _), c, (__, r) in zip(pts, cost, pts):
                a.annotate(f"{f:g} T_R", (c, max(abs(r["restitution_error"]), 1e-7)), textcoords="offset points", xytext=(4, 4), fontsize=7)
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("cost: wall seconds per simulated second (18k-sphere drum, OpenMP 2 threads)")
    a.set_ylabel("relative error")
    a.set_title("Spheres: time step and precision")
    a.legend(fontsize=7)
    a.grid(True, which="both", alpha=0.3)

    groups = (("newton_tolerance", "tolerance", "o-"), ("newton_max_iterations", "iteration cap", "s-"),
              ("curvature", "curvature rule 'bounding'", "^"), ("oriented_box_test_off", "no box test", "v"))
    for study, label, mark in groups:
        pts = [r for r in rows if r.get("study") == study and "ns_per_warm_pair" in r]
        if not pts:
            continue
        b.plot([r["ns_per_warm_pair"] for r in pts], [max(r["force_error_median"], 1e-12) for r in pts], mark, label=f"{label} (median)")
        for r in pts:
            tag = f'{r["newton_tolerance"]:.0e}' if study == "newton_tolerance" else (
                str(r["newton_max_iterations"]) if study == "newton_max_iterations" else "")
            if tag:
                b.annotate(tag, (r["ns_per_warm_pair"], max(r["force_error_median"], 1e-12)), textcoords="offset points",
                           xytext=(4, 4), fontsize=7)
    b.set_yscale("log")
    b.set_xlabel("cost: ns per warm-started ellipsoid pair (Serial, one core)")
    b.set_ylabel("relative error of the Hertz normal force")
    b.set_title("Superquadrics: Newton tolerance, iteration cap, curvature rule")
    b.legend(fontsize=7)
    b.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    print(f"written: {sys.argv[2]}")


if __name__ == "__main__":
    main()
