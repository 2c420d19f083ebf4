// Sphere–triangle contact for triangle-mesh walls, host and device alike (stateless).
//
// Conventions. A triangle's vertices v0 v1 v2 run counter-clockwise seen from its front; the
// outward normal is n = (v1 − v0) × (v2 − v0) normalised (right-hand rule, the STL order).
// Edge k runs v_k → v_{k+1 mod 3}. Particles belong in front of the surface.
//
// One contact per touched smooth region. Every triangle decides alone, from its MeshTriangle
// record, which part of space it answers for; the parts are the Voronoi regions of the surface's
// features (faces, convex edges, convex vertices), so regions of neighbours meet but never
// overlap, and a sphere gets one contact where the surface is smooth or convex:
//  * face: the centre projects into the triangle (it lies inside the three edge planes, each
//    through an edge and containing n). Always accepted. Across a flat edge both triangles use
//    one shared plane (bisecting the two normals), stored once and negated bit for bit in the
//    neighbour, so the sign test of one is exactly the complement of the other's. Across a
//    concave edge the face region reaches on over the neighbour (up to `reach`), so two faces
//    meeting concavely both push where the sphere overlaps both planes, and each face's push
//    fades out continuously instead of stopping at the edge.
//  * edge: the centre lies beyond both adjacent faces' edge planes (the edge's normal cone,
//    between the two face normals) and projects inside the segment. Only convex and open edges
//    have one; the edge's owner (the smaller triangle index) reports it. Concave edges never:
//    their faces carry the contact. Flat edges never: a face covers them.
//  * vertex: the centre lies before every edge at the vertex, dot(c − v, w − v) ≤ 0 for all
//    incident edges (v, w), so v is the closest point of every incident triangle and no incident
//    face or edge claims it (Voronoi region of the vertex). Only vertices with a convex or open
//    incident edge have one (a flat or concave fan has no point whose nearest feature is the
//    vertex alone); the vertex's owner (its smallest incident triangle index) reports it. The
//    same expressions evaluate the edge-extent and vertex tests, so they are exact complements.
// Ties (a centre exactly on a shared plane, or exactly level with an edge's end) are decided as
// for the centre moved by ε along a fixed generic direction (symbolic perturbation), then by the
// owner. Known limits: a centre within round-off of a vertex's normal line on a tilted flat fan
// may still get 0 or 2 contacts; near a concave edge the two faces' pushes are continuous while
// the overlap stays below reach · sin(bend); non-manifold edges count once per triangle.
// References: C. Ericson, Real-Time Collision Detection (2005), §5.1.5 (closest point); the
// Voronoi regions of a polyhedron's features as in B. Mirtich's V-Clip (ACM TOG 17, 1998).
#pragma once

#include "core/vec3.hpp"

namespace tumbler {

// What the closest point lies on.
enum class TriangleFeature : int { none = -1, face = 0, edge0, edge1, edge2, vertex0, vertex1, vertex2 };
KOKKOS_INLINE_FUNCTION constexpr TriangleFeature triangle_edge(int k) { return TriangleFeature(1 + k); }
KOKKOS_INLINE_FUNCTION constexpr TriangleFeature triangle_vertex(int k) { return TriangleFeature(4 + k); }

// How the surface bends at an edge, seen from the front. Open: one triangle (or non-manifold).
enum class EdgeKind : int { open = 0, convex = 1, flat = 2, concave = 3 };

template <class Real>
struct ClosestOnTriangle {
  Vec3<Real> point;
  TriangleFeature feature = TriangleFeature::none;
};

// Closest point of triangle (a, b, c) to p, with its feature: Ericson's region tests in order
// (vertex a, b, edge ab, vertex c, edge ca, edge bc, face); every branch divides by a squared edge
// length or a positive sum, so a non-degenerate triangle never divides by zero.
template <class Real>
KOKKOS_INLINE_FUNCTION ClosestOnTriangle<Real> closest_point_on_triangle(const Vec3<Real>& p, const Vec3<Real>& a,
                                                                         const Vec3<Real>& b, const Vec3<Real>& c) {
  const Vec3<Real> ab = b - a, ac = c - a, ap = p - a;
  const Real d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= Real(0) && d2 <= Real(0)) return {a, TriangleFeature::vertex0};
  const Vec3<Real> bp = p - b;
  const Real d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= Real(0) && d4 <= d3) return {b, TriangleFeature::vertex1};
  const Real vc = d1 * d4 - d3 * d2;
  if (vc <= Real(0) && d1 >= Real(0) && d3 <= Real(0)) return {a + (d1 / (d1 - d3)) * ab, TriangleFeature::edge0};
  const Vec3<Real> cp = p - c;
  const Real d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= Real(0) && d5 <= d6) return {c, TriangleFeature::vertex2};
  const Real vb = d5 * d2 - d1 * d6;
  if (vb <= Real(0) && d2 >= Real(0) && d6 <= Real(0)) return {a + (d2 / (d2 - d6)) * ac, TriangleFeature::edge2};
  const Real va = d3 * d6 - d5 * d4;
  if (va <= Real(0) && d4 - d3 >= Real(0) && d5 - d6 >= Real(0))
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), TriangleFeature::edge1};
  const Real inv = Real(1) / (va + vb + vc);
  return {a + (vb * inv) * ab + (vc * inv) * ac, TriangleFeature::face};
}

// Per-triangle record, built on the host (kernels/geometry/mesh_topology.hpp: pack_mesh_triangles).
template <class Real>
struct MeshTriangle {
  Vec3<Real> v[3];
  Vec3<Real> normal;
  // Edge k's plane (through the edge, containing n for convex/concave/open edges, the shared
  // bisecting plane for flat ones), unit normal pointing out of this triangle's face region.
  Vec3<Real> side[3];
  Vec3<Real> neighbour_side[3];  // the neighbour's `side` of the same edge, copied bit for bit
  Real reach[3] = {0, 0, 0};     // concave edge: how far beyond the edge the face region extends
  EdgeKind kind[3] = {EdgeKind::open, EdgeKind::open, EdgeKind::open};
  int vertex_id[3] = {0, 0, 0};  // into MeshVertexEdges
  int flags = 0;                 // MeshFlag bits
};

// MeshTriangle::flags.
struct MeshFlag {
  static constexpr int edge_owner = 1;        // << k: this triangle reports edge k, wins its ties
  static constexpr int vertex_owner = 8;      // << j: this triangle reports vertex j
  static constexpr int vertex_claims = 64;    // << j: vertex j has a convex or open incident edge
  static constexpr int edge_first_low = 512;  // << k: v_k has the lower mesh index of edge k's ends
};

// Each vertex's incident edges (v, w) as w − v, rounded in Real exactly as the kernel rounds
// b − a, so the vertex test and the edge-extent test agree bit for bit.
template <class Real, class MemorySpace>
struct MeshVertexEdges {
  Kokkos::View<const int*, MemorySpace> offsets;  // vertex v: [offsets(v), offsets(v + 1))
  Kokkos::View<const Real* [3], MemorySpace> vectors;
  KOKKOS_INLINE_FUNCTION int begin(int v) const { return offsets(v); }
  KOKKOS_INLINE_FUNCTION int end(int v) const { return offsets(v + 1); }
  KOKKOS_INLINE_FUNCTION Vec3<Real> vector(int i) const { return load3<Real>(vectors, i); }
};

template <class Real>
struct MeshContact {
  Real overlap = -1;  // > 0 when accepted
  Vec3<Real> normal;  // unit, from the wall towards the sphere centre
  Vec3<Real> point;   // contact point on the triangle (on its plane for an extended face region)
  TriangleFeature feature = TriangleFeature::none;
};

namespace detail {

// A fixed direction with no simple relation to mesh axes: decides exact ties.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> tie_direction() {
  return {Real(0.6180339887498949), Real(0.4142135623730950), Real(0.7320508075688772)};
}

// Signed distance of c beyond the plane through edge (a, b) with unit normal m. It is measured
// from the end nearer to c, chosen in the edge's canonical order (lower mesh index first) so both
// triangles at the edge pick the same end and compute the same number (negated with m).
template <class Real>
KOKKOS_INLINE_FUNCTION Real edge_plane_distance(const Vec3<Real>& c, const Vec3<Real>& a, const Vec3<Real>& b,
                                                bool a_first, const Vec3<Real>& m) {
  const Vec3<Real>& f = a_first ? a : b;
  const Vec3<Real>& g = a_first ? b : a;
  const Vec3<Real> fg = g - f;
  const Vec3<Real>& anchor = dot(c - f, fg) < Real(0.5) * dot(fg, fg) ? f : g;
  return dot(c - anchor, m);
}

// Whether c is beyond the plane; a centre exactly on it is moved by the tie direction, then
// given to the owner (owner: the plane's triangle keeps the point).
template <class Real>
KOKKOS_INLINE_FUNCTION bool beyond(Real s, const Vec3<Real>& m, bool owner) {
  if (s != Real(0)) return s > Real(0);
  const Real w = dot(tie_direction<Real>(), m);
  if (w != Real(0)) return w > Real(0);
  return !owner;
}

// Whether c lies ahead of an edge's end a along the edge e = b − a (along = dot(c − a, e));
// the vertex test at a is its negation. A tie moves c by the tie direction, as `beyond` does,
// so every exact zero is decided as for the one point c + ε·tie.
template <class Real>
KOKKOS_INLINE_FUNCTION bool ahead(Real along, const Vec3<Real>& e) {
  if (along != Real(0)) return along > Real(0);
  return dot(tie_direction<Real>(), e) > Real(0);
}

template <class Real>
KOKKOS_INLINE_FUNCTION MeshContact<Real> touch(const Vec3<Real>& c, Real r, const Vec3<Real>& p,
                                               const Vec3<Real>& fallback_normal, TriangleFeature f) {
  MeshContact<Real> t;
  const Vec3<Real> d = c - p;
  const Real dist = norm(d);
  if (dist >= r) return t;
  t.overlap = r - dist;
  t.normal = dist > Real(0) ? d / dist : fallback_normal;
  t.point = p;
  t.feature = f;
  return t;
}

}  // namespace detail

// The contact this triangle reports for a sphere (centre c, radius r), or overlap ≤ 0 if none
// (the rule in the file comment). vertex_edges: MeshVertexEdges or anything with its interface.
template <class Real, class VertexEdges>
KOKKOS_INLINE_FUNCTION MeshContact<Real> mesh_triangle_contact(const MeshTriangle<Real>& t,
                                                               const VertexEdges& vertex_edges, const Vec3<Real>& c,
                                                               Real r) {
  MeshContact<Real> none;
  const Real height = dot(c - t.v[0], t.normal);
  // Further than r from the plane means further than r from the triangle. A centre behind the
  // plane but within r is pushed back out, as a plane wall does.
  if (height >= r || height <= -r) return none;

  bool out[3];
  Real s[3];
  bool inside_face = true;
  for (int k = 0; k < 3; ++k) {
    const Vec3<Real>& a = t.v[k];
    const Vec3<Real>& b = t.v[(k + 1) % 3];
    const bool own = (t.flags & (MeshFlag::edge_owner << k)) != 0;
    s[k] = detail::edge_plane_distance(c, a, b, (t.flags & (MeshFlag::edge_first_low << k)) != 0, t.side[k]);
    out[k] = detail::beyond(s[k], t.side[k], own);
    if (!out[k]) continue;
    if (t.kind[k] != EdgeKind::concave || s[k] > t.reach[k]) {
      inside_face = false;
      continue;
    }
    // Concave extension, within the edge's extent where an end vertex has a region of its own
    // (the same test as the vertex's, so the two never overlap).
    const Vec3<Real> ab = b - a;
    const bool a_claims = (t.flags & (MeshFlag::vertex_claims << k)) != 0;
    const bool b_claims = (t.flags & (MeshFlag::vertex_claims << ((k + 1) % 3))) != 0;
    if ((a_claims && !detail::ahead(dot(c - a, ab), ab)) || (b_claims && !detail::ahead(dot(c - b, a - b), a - b)))
      inside_face = false;
  }
  if (inside_face) {
    MeshContact<Real> f;
    f.overlap = r - height;
    f.normal = t.normal;
    f.point = c - height * t.normal;
    f.feature = TriangleFeature::face;
    return f;
  }

  for (int k = 0; k < 3; ++k) {
    if (!out[k] || !(t.flags & (MeshFlag::edge_owner << k))) continue;
    if (t.kind[k] != EdgeKind::convex && t.kind[k] != EdgeKind::open) continue;
    const Vec3<Real>& a = t.v[k];
    const Vec3<Real>& b = t.v[(k + 1) % 3];
    if (t.kind[k] == EdgeKind::convex) {
      // The neighbour's face region ends at its own plane: the edge starts beyond both. The
      // neighbour does not own the edge, so it would keep a tie.
      const Real sn =
          detail::edge_plane_distance(c, a, b, (t.flags & (MeshFlag::edge_first_low << k)) != 0, t.neighbour_side[k]);
      if (!detail::beyond(sn, t.neighbour_side[k], false)) continue;
    }
    const Vec3<Real> ab = b - a;
    const Real ta = dot(c - a, ab);
    if (!detail::ahead(ta, ab) || !detail::ahead(dot(c - b, a - b), a - b)) continue;
    return detail::touch(c, r, a + (ta / dot(ab, ab)) * ab, t.normal, triangle_edge(k));
  }

  for (int j = 0; j < 3; ++j) {
    const int need = (MeshFlag::vertex_owner | MeshFlag::vertex_claims) << j;
    if ((t.flags & need) != need) continue;
    const Vec3<Real>& v = t.v[j];
    const Vec3<Real> cv = c - v;
    if (norm2(cv) >= r * r) continue;
    bool before_all = true;
    const int id = t.vertex_id[j];
    for (int i = vertex_edges.begin(id); i < vertex_edges.end(id) && before_all; ++i) {
      const Vec3<Real> e = vertex_edges.vector(i);
      before_all = !detail::ahead(dot(cv, e), e);
    }
    if (before_all) return detail::touch(c, r, v, t.normal, triangle_vertex(j));
  }
  return none;
}

// Velocity of a point of a moving mesh: translation plus rotation about an axis through
// `pivot` at angular velocity `omega` (rad/s, along the axis by the right-hand rule).
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> mesh_point_velocity(const Vec3<Real>& translation, const Vec3<Real>& omega,
                                                      const Vec3<Real>& pivot, const Vec3<Real>& point) {
  return translation + cross(omega, point - pivot);
}

}  // namespace tumbler
