#!/usr/bin/env python3
"""Writes a closed drum about +y as an ASCII STL (inner radius R, length L, centred on the origin),
optionally with rectangular lifters (height H into the drum, width W, full length), all normals
pointing into the drum. The end caps of a drum with lifters triangulate the cross-section by ear
clipping; a plain drum's caps are a fan about the axis. The mantle's
vertices lie on the circle of radius R (as a CAD export's do), so its flat facets come within
R cos(pi / facets) of the axis.

  make_drum_stl.py                       scenes/meshes/drum_lifters.stl (4 lifters, R 75 mm, L 50 mm)
  make_drum_stl.py --lifters 0 --facets 96 --radius 0.05 --length 0.03 scenes/meshes/demo_drum.stl
"""
import argparse
import math

R, L, H, W = 0.075, 0.05, 0.01, 0.008  # m
LIFTERS, ARC_SEGMENTS = 4, 16          # mantle facets between two lifters


def profile():
    """The inner outline in the x-z plane as (x, z) points, going once round the axis."""
    pts = []
    if LIFTERS == 0:
        return [(R * math.cos(2 * math.pi * j / ARC_SEGMENTS), R * math.sin(2 * math.pi * j / ARC_SEGMENTS))
                for j in range(ARC_SEGMENTS)]
    half = math.asin(0.5 * W / R)  # angle of a lifter's foot seen from the axis
    for k in range(LIFTERS):
        c = 2 * math.pi * k / LIFTERS
        nxt = 2 * math.pi * (k + 1) / LIFTERS
        # lifter k centred at angle c: foot, inner corners, foot (sides parallel to its centre line)
        ux, uz = math.cos(c), math.sin(c)    # radial
        tx, tz = -math.sin(c), math.cos(c)   # tangential
        foot = R * math.cos(half)
        for s, r in ((-1, foot), (-1, R - H), (1, R - H), (1, foot)):
            pts.append((r * ux + s * 0.5 * W * tx, r * uz + s * 0.5 * W * tz))
        # the mantle arc to the next lifter
        a0, a1 = c + half, nxt - half
        for j in range(1, ARC_SEGMENTS):
            a = a0 + (a1 - a0) * j / ARC_SEGMENTS
            pts.append((R * math.cos(a), R * math.sin(a)))
    return pts


def ear_clip(pts):
    """Triangles (index triples) of a simple counter-clockwise polygon, by ear clipping (the
    outline is not star-shaped from the axis: a lifter's parallel sides turn back in angle)."""
    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def inside(p, a, b, c):
        return cross(a, b, p) > 0 and cross(b, c, p) > 0 and cross(c, a, p) > 0

    left = list(range(len(pts)))
    out = []
    while len(left) > 3:
        for n in range(len(left)):
            i, j, k = left[n - 1], left[n], left[(n + 1) % len(left)]
            if cross(pts[i], pts[j], pts[k]) <= 0:
                continue  # reflex (or straight) corner
            if any(inside(pts[m], pts[i], pts[j], pts[k]) for m in left if m not in (i, j, k)):
                continue
            out.append((i, j, k))
            del left[n]
            break
        else:
            raise RuntimeError("no ear found: the outline is not simple")
    out.append(tuple(left))
    return out


def triangles():
    pts = profile()
    n = len(pts)
    y0, y1 = -0.5 * L, 0.5 * L
    tris = []
    for i in range(n):
        (xa, za), (xb, zb) = pts[i], pts[(i + 1) % n]
        a0, b0, a1, b1 = (xa, y0, za), (xb, y0, zb), (xa, y1, za), (xb, y1, zb)
        # The outline turns counter-clockwise in (x, z), so the inside lies to the left of each
        # outline edge: (-dz, dx). The caps face the drum's middle.
        inside = (-(zb - za), 0.0, xb - xa)
        tris += [(a0, b0, b1, inside), (a0, b1, a1, inside)]
    if LIFTERS == 0:
        # A plain drum's caps: a fan about the axis, so each triangle stays within one sector
        # (compact bounding boxes: a particle near a cap meets a few of them, not all).
        for i in range(n):
            (xa, za), (xb, zb) = pts[i], pts[(i + 1) % n]
            for y, up in ((y0, 1.0), (y1, -1.0)):
                tris.append(((0.0, y, 0.0), (xa, y, za), (xb, y, zb), (0.0, up, 0.0)))
    else:
        for i, j, k in ear_clip(pts):  # the end caps
            for y, up in ((y0, 1.0), (y1, -1.0)):
                tris.append(tuple((pts[m][0], y, pts[m][1]) for m in (i, j, k)) + ((0.0, up, 0.0),))
    out = []
    for a, b, c, inward in tris:
        e1 = [b[i] - a[i] for i in range(3)]
        e2 = [c[i] - a[i] for i in range(3)]
        nrm = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
        if sum(nrm[i] * inward[i] for i in range(3)) < 0:
            b, c = c, b
        out.append((a, b, c))
    return out


def main():
    global R, L, H, W, LIFTERS, ARC_SEGMENTS
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output", nargs="?", default="scenes/meshes/drum_lifters.stl")
    ap.add_argument("--radius", type=float, default=R, help="inner radius (m)")
    ap.add_argument("--length", type=float, default=L, help="length along the axis (m)")
    ap.add_argument("--lifters", type=int, default=LIFTERS, help="number of lifters (0: a plain drum)")
    ap.add_argument("--lifter-height", type=float, default=H, help="how far a lifter reaches in (m)")
    ap.add_argument("--lifter-width", type=float, default=W, help="a lifter's width (m)")
    ap.add_argument("--facets", type=int, default=None,
                    help="mantle facets: between two lifters (default 16), or round a plain drum (default 96)")
    a = ap.parse_args()
    R, L, H, W, LIFTERS = a.radius, a.length, a.lifter_height, a.lifter_width, a.lifters
    ARC_SEGMENTS = a.facets if a.facets is not None else (96 if LIFTERS == 0 else 16)
    if not (R > 0 and L > 0) or LIFTERS < 0 or ARC_SEGMENTS < (3 if LIFTERS == 0 else 1):
        ap.error("need radius > 0, length > 0, lifters >= 0 and at least 3 facets round a plain drum")
    if LIFTERS > 0 and not (0 < H < R and 0 < W < 2 * R):
        ap.error("need 0 < lifter height < radius and 0 < lifter width < 2 radius")
    path = a.output
    name = path.rsplit("/", 1)[-1].rsplit(".", 1)[0]
    with open(path, "w") as f:
        f.write("solid %s\n" % name)
        for tri in triangles():
            f.write("facet normal 0 0 0\nouter loop\n")
            for v in tri:
                f.write("vertex {:.9g} {:.9g} {:.9g}\n".format(*v))
            f.write("endloop\nendfacet\n")
        f.write("endsolid %s\n" % name)


if __name__ == "__main__":
    main()
