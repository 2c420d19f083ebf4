// Superquadric against a triangle's convex edges and vertices (mesh walls), host and device alike.
//
// Faces are handled as planes (superquadric_plane_touch, accepted by mesh_face_holds). Where a
// convex edge or a vertex pokes into a superquadric, the contact is that of a point or a line
// with a convex body: the depth of the feature is its distance to the surface along the surface
// normal, found as the closest-point problem on the gauge's level set G(x) = 1
// (shapes/superquadric.hpp; G is homogeneous of degree one, so its gradient stays bounded for
// box-like shapes):
//
//   point p:        x − p = μ ∇G(x),            G(x) = 1                     (4 unknowns x, μ)
//   line p + t e:   x − p − t e = μ ∇G(x),      G(x) = 1,   ∇G(x)·e = 0      (5 unknowns x, μ, t)
//
// solved by Newton's method from the radial projection of the feature point nearest to the centre,
// steps capped at half the bounding radius. μ > 0: the feature is inside, at depth |x − p − t e|;
// μ < 0: it is outside (the same equations hold at the closest outside point). The reported depth
// is the support-function bound h(n) − n·p at the final normal n = ∇G/|∇G| (made perpendicular to
// e for a line): equal to the depth at convergence, and never below it otherwise (for any unit n,
// h(n) − n·p is an upper bound of a point's depth), so an unconverged solve overstates a contact
// rather than losing one.
//
// The contact: overlap δ, normal −d (from the wall into the particle), point on the feature (the
// line point level with s), R* from the particle's curvature at s (the feature is sharp; its own
// curvature is not modelled, as for spheres on edges). Which triangle reports it follows
// mesh_contact.hpp's Voronoi rule, stated for the contact normal instead of a sphere's centre
// (for a sphere the two are the same): a convex (or open) edge's owner when the normal lies in the
// edge's normal cone (beyond both faces' edge planes) and the point within the segment; a vertex's
// owner when the normal points against every incident edge. Ties on a cone's boundary are not
// decided symbolically here (a measure-zero set for a body that is not a sphere).
#pragma once

#include "kernels/geometry/mesh_wall.hpp"
#include "kernels/geometry/superquadric_wall.hpp"
#include "shapes/superquadric.hpp"

namespace tumbler {

template <class Real>
struct SqFeatureDepth {
  Real depth = -1;  // > 0: the feature is inside the body by this much
  Vec3<Real> d;     // unit, body frame: the body's outward normal at s (the wall's normal is −d)
  Vec3<Real> s;     // the surface point nearest to the feature (body frame)
  Real t = 0;       // line: the parameter of the contact point p + t e (e as given, not unit)
  int iterations = 0;
  bool converged = false;
};

namespace detail {

// Solves the N × N system A x = b in place (b becomes x) by Gaussian elimination with partial
// pivoting; false if a pivot vanishes.
template <class Real, int N>
KOKKOS_INLINE_FUNCTION bool solve_small(Real (&A)[N][N], Real (&b)[N]) {
  for (int c = 0; c < N; ++c) {
    int piv = c;
    for (int r = c + 1; r < N; ++r)
      if (tabs(A[r][c]) > tabs(A[piv][c])) piv = r;
    if (!(tabs(A[piv][c]) > Real(0))) return false;
    if (piv != c) {
      for (int k = 0; k < N; ++k) { const Real tmp = A[c][k]; A[c][k] = A[piv][k]; A[piv][k] = tmp; }
      const Real tmp = b[c]; b[c] = b[piv]; b[piv] = tmp;
    }
    for (int r = c + 1; r < N; ++r) {
      const Real m = A[r][c] / A[c][c];
      for (int k = c; k < N; ++k) A[r][k] -= m * A[c][k];
      b[r] -= m * b[c];
    }
  }
  for (int r = N - 1; r >= 0; --r) {
    Real v = b[r];
    for (int k = r + 1; k < N; ++k) v -= A[r][k] * b[k];
    b[r] = v / A[r][r];
  }
  return true;
}

}  // namespace detail

// Depth of the point p (line = false) or of the line p + t e (line = true, e ≠ 0) in a
// superquadric at the origin of its body frame (p, e in that frame): the rule in the file comment.
template <class Real>
KOKKOS_INLINE_FUNCTION SqFeatureDepth<Real> superquadric_feature_depth(const SuperquadricShape<Real>& sh,
                                                                       const Vec3<Real>& p, const Vec3<Real>& e,
                                                                       bool line, int max_iter = 20) {
  SqFeatureDepth<Real> out;
  const Real size = bounding_radius(sh);
  const Real tol = Real(sizeof(Real) == 8 ? 1e-12 : 1e-5) * size;  // ~1e4 ulps of the size
  const Real el = line ? norm(e) : Real(1);
  if (!(el > Real(0))) return out;
  const Vec3<Real> u = line ? e / el : Vec3<Real>{};
  // Start: the radial projection of the feature's most interior point (the least gauge; G is
  // convex along a line, so a golden-section search over the body's extent finds it).
  Real t = Real(0);
  if (line) {
    const Real t0 = -dot(p, u);
    Real lo = t0 - size, hi = t0 + size;
    const Real r = Real(0.6180339887498949);
    Real m1 = hi - r * (hi - lo), m2 = lo + r * (hi - lo);
    Real g1 = gauge(sh, p + m1 * u), g2 = gauge(sh, p + m2 * u);
    for (int k = 0; k < 40; ++k) {
      if (g1 < g2) { hi = m2; m2 = m1; g2 = g1; m1 = hi - r * (hi - lo); g1 = gauge(sh, p + m1 * u); }
      else { lo = m1; m1 = m2; g1 = g2; m2 = lo + r * (hi - lo); g2 = gauge(sh, p + m2 * u); }
    }
    t = g1 < g2 ? m1 : m2;
    if (!(tmin(g1, g2) < Real(1))) return out;  // the line misses the body
  } else if (!(gauge(sh, p) < Real(1))) {
    return out;  // the point is outside
  }
  const Vec3<Real> q0 = p + t * u;
  if (!(norm(q0) > tol)) return out;  // through the centre: far inside, left to the faces
  Vec3<Real> x = surface_point_along(sh, q0);
  GaugeEval<Real> ge = evaluate_gauge(sh, x, true);
  Real mu = dot(x - q0, ge.grad) / norm2(ge.grad);
  for (int k = 0; k < max_iter; ++k) {
    out.iterations = k + 1;
    const Vec3<Real>& g = ge.grad;
    const auto& H = ge.hess;
    const Vec3<Real> r1 = x - p - t * u - mu * g;
    // Solved to the precision's noise (float can cycle there above the step tolerance).
    if (norm(r1) < tol && tabs(Real(1) - ge.G) < tol / size && (!line || tabs(dot(g, u)) < tol / size)) {
      out.converged = true;
      break;
    }
    // One 5 × 5 system for both: a point pins t (its last row, t's step = 0; u = 0).
    const Vec3<Real> He = H * u;
    Real A[5][5] = {{Real(1) - mu * H.xx, -mu * H.xy, -mu * H.xz, -g.x, -u.x},
                    {-mu * H.xy, Real(1) - mu * H.yy, -mu * H.yz, -g.y, -u.y},
                    {-mu * H.xz, -mu * H.yz, Real(1) - mu * H.zz, -g.z, -u.z},
                    {g.x, g.y, g.z, Real(0), Real(0)},
                    {line ? He.x : Real(0), line ? He.y : Real(0), line ? He.z : Real(0), Real(0),
                     line ? Real(0) : Real(1)}};
    Real b[5] = {-r1.x, -r1.y, -r1.z, Real(1) - ge.G, line ? -dot(g, u) : Real(0)};
    if (!detail::solve_small<Real, 5>(A, b)) break;
    const Vec3<Real> dx{b[0], b[1], b[2]};
    const Real step = norm(dx);
    const Real scale = step > Real(0.5) * size ? Real(0.5) * size / step : Real(1);
    x += scale * dx;
    mu += scale * b[3];
    t += scale * b[4];
    if (!(norm2(x) > Real(0))) break;
    ge = evaluate_gauge(sh, x, true);
    if (norm(dx) < tol) {
      out.converged = true;
      break;
    }
  }
  if (!(mu > Real(0))) return SqFeatureDepth<Real>{};  // outside: apart
  Vec3<Real> n = ge.grad;
  if (line) n = n - dot(n, u) * u;
  const Real nn = norm(n);
  if (!(nn > Real(0))) return SqFeatureDepth<Real>{};
  n = n / nn;
  const SupportEval<Real> sp = support(sh, n);
  const Real depth = sp.h - dot(n, p);
  if (!(depth > Real(0))) return SqFeatureDepth<Real>{};
  out.depth = depth;
  out.d = n;
  out.s = sp.point;
  out.t = line ? dot(sp.point - p, u) / el : Real(0);
  return out;
}

// The convex-edge or vertex contact that triangle tri reports for superquadric species s
// (orientation qi) at body-frame centre xbody of mesh wall mw at pose, as a WallTouch relative to
// the particle (world frame), with r_eff its R*; overlap ≤ 0 if none. Called when the triangle's
// face did not hold the contact.
template <class Real, class VertexEdges>
KOKKOS_INLINE_FUNCTION WallTouch<Real> superquadric_mesh_feature_touch(const SpeciesParams<Real>& s, const Quat<Real>& qi,
                                                                       const MeshTriangle<double>& tri,
                                                                       const VertexEdges& vertex_edges,
                                                                       const MeshWall& mw, const MeshPose& pose,
                                                                       const Vec3<double>& xbody, Real& r_eff,
                                                                       bool bounding_rule) {
  WallTouch<Real> best;
  const SuperquadricShape<Real> sh = shape_of(s);
  const double reach = double(s.radius);
  // Mesh body frame -> particle body frame, for a direction or a point relative to the centre.
  auto to_particle = [&](const Vec3<double>& v) {
    return rotate_inv(qi, Vec3<Real>(mesh_direction_to_world(mw, pose, v)));
  };
  auto accept = [&](const SqFeatureDepth<Real>& fd, const Vec3<Real>& point_body) {
    if (!(fd.depth > best.overlap)) return;
    best.overlap = fd.depth;
    best.normal = rotate(qi, -fd.d);
    best.point = rotate(qi, point_body);
    r_eff = bounding_rule ? s.radius : contact_curvature_radius(sh, mean_curvature_radius(sh, fd.s));
  };
  // The wall-to-particle normal in the mesh's body frame.
  auto normal_in_mesh = [&](const SqFeatureDepth<Real>& fd) {
    return mesh_direction_to_body(mw, pose, Vec3<double>(rotate(qi, -fd.d)));
  };
  for (int k = 0; k < 3; ++k) {
    if (!(tri.flags & (MeshFlag::edge_owner << k))) continue;
    if (tri.kind[k] != EdgeKind::convex && tri.kind[k] != EdgeKind::open) continue;
    const Vec3<double>& a = tri.v[k];
    const Vec3<double>& b = tri.v[(k + 1) % 3];
    const Vec3<double> ab = b - a, ca = a - xbody;
    // Quick reject: the line further from the centre than the bounding radius.
    const Vec3<double> perp = ca - (dot(ca, ab) / dot(ab, ab)) * ab;
    if (!(dot(perp, perp) < reach * reach)) continue;
    const SqFeatureDepth<Real> fd = superquadric_feature_depth(sh, to_particle(ca), to_particle(ab), true);
    if (!(fd.depth > Real(0)) || !(fd.t >= Real(0)) || !(fd.t <= Real(1))) continue;
    const Vec3<double> nm = normal_in_mesh(fd);
    if (!(dot(nm, tri.side[k]) > 0.0)) continue;
    if (tri.kind[k] == EdgeKind::convex && !(dot(nm, tri.neighbour_side[k]) > 0.0)) continue;
    accept(fd, to_particle(ca) + fd.t * to_particle(ab));
  }
  for (int j = 0; j < 3; ++j) {
    const int need = (MeshFlag::vertex_owner | MeshFlag::vertex_claims) << j;
    if ((tri.flags & need) != need) continue;
    const Vec3<double> cv = tri.v[j] - xbody;
    if (!(dot(cv, cv) < reach * reach)) continue;
    const Vec3<Real> p = to_particle(cv);
    const SqFeatureDepth<Real> fd = superquadric_feature_depth(sh, p, Vec3<Real>{}, false);
    if (!(fd.depth > Real(0))) continue;
    const Vec3<double> nm = normal_in_mesh(fd);
    bool against_all = true;
    const int id = tri.vertex_id[j];
    for (int i = vertex_edges.begin(id); i < vertex_edges.end(id) && against_all; ++i)
      against_all = dot(nm, Vec3<double>(vertex_edges.vector(i))) < 0.0;
    if (against_all) accept(fd, p);
  }
  return best;
}

}  // namespace tumbler
