#!/usr/bin/env python3
"""Writes scenes/meshes/drum_lifters.stl: a closed drum about +y (inner radius R, length L) with
four rectangular lifters (height H into the drum, width W, full length), all normals pointing
into the drum. The end caps triangulate the cross-section by ear clipping. Usage: make_drum_lifters_stl.py [output path]."""
import math
import sys

R, L, H, W = 0.075, 0.05, 0.01, 0.008  # m
LIFTERS, ARC_SEGMENTS = 4, 16          # mantle facets between two lifters


def profile():
    """The inner outline in the x-z plane as (x, z) points, going once round the axis."""
    pts = []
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
    path = sys.argv[1] if len(sys.argv) > 1 else "scenes/meshes/drum_lifters.stl"
    with open(path, "w") as f:
        f.write("solid drum_lifters\n")
        for tri in triangles():
            f.write("facet normal 0 0 0\nouter loop\n")
            for v in tri:
                f.write("vertex {:.9g} {:.9g} {:.9g}\n".format(*v))
            f.write("endloop\nendfacet\n")
        f.write("endsolid drum_lifters\n")


if __name__ == "__main__":
    main()
