// Narrow-phase contact of superquadric particles, as pure functions of plain values (host and device):
// superquadric-superquadric (midway point, Newton-Raphson with warm start and a counted fallback),
// sphere-superquadric. Two ellipsoids take their own path to the same midway point, Perram and
// Wertheim's one-dimensional maximisation (kernels/geometry/ellipsoid_pair.hpp), which this general
// solver checks. Against walls: kernels/geometry/superquadric_wall.hpp.
//
// Formulation (docs/superquadric_contact.md): with G_A, G_B the gauges of the two bodies
// (shapes/superquadric.hpp; degree-one homogeneous, G = 1 on the surface), the midway point x and
// lambda > 0 solve
//     grad G_A(x) + lambda grad G_B(x) = 0,     G_A(x) = G_B(x) = t,
// i.e. x is where the two bodies, both scaled by t about their centres, touch (Podlozhnyuk, Pirker &
// Kloss 2017 use the same conditions on f; with the gauge, t = min_x max(G_A, G_B) is a convex
// problem with one solution, and for ellipsoids it is Perram & Wertheim's contact function).
// t < 1 means overlap. The normal is the common normal at x; the contact points are where the line
// through x along the normal crosses each surface, and the overlap is their distance.
//
// Conventions: normal points from B to A (the force on A is along +normal); point is the midpoint of
// the two surface points, world frame; radius_a/b are mean curvature radii (1/H) at the surface points,
// capped at kernels/physics/contact_radius.hpp's curvature_radius_cap (flat faces; exact for ellipsoids).
#pragma once

#include "kernels/geometry/contact_result.hpp"
#include "kernels/geometry/ellipsoid_pair.hpp"
#include "kernels/physics/contact_params.hpp"
#include "kernels/physics/contact_radius.hpp"
#include "shapes/superquadric.hpp"

namespace tumbler {

namespace detail {

// Separating-axis test of the two bounding boxes (Gottschalk et al. 1996; Ericson, RTCD 4.4.1):
// box A axis-aligned at the origin, box B with axes = columns of mb and centre cb. True: separated.
template <class R>
KOKKOS_INLINE_FUNCTION bool obb_separated(const Vec3<R>& ea, const Vec3<R>& eb, const Mat3<R>& mb,
                                          const Vec3<R>& cb) {
  R m[3][3], am[3][3];
  const R eps = R(1e-6);  // keeps near-parallel edge axes from giving false separation
  for (int j = 0; j < 3; ++j) {
    m[0][j] = mb.r0[j];
    m[1][j] = mb.r1[j];
    m[2][j] = mb.r2[j];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) am[i][j] = tabs(m[i][j]) + eps;
  for (int i = 0; i < 3; ++i) {
    const R rb = eb[0] * am[i][0] + eb[1] * am[i][1] + eb[2] * am[i][2];
    if (tabs(cb[i]) > ea[i] + rb) return true;
  }
  for (int j = 0; j < 3; ++j) {
    const R ra = ea[0] * am[0][j] + ea[1] * am[1][j] + ea[2] * am[2][j];
    const R t = cb[0] * m[0][j] + cb[1] * m[1][j] + cb[2] * m[2][j];
    if (tabs(t) > ra + eb[j]) return true;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const R ra = ea[i1] * am[i2][j] + ea[i2] * am[i1][j];
      const R rb = eb[j1] * am[i][j2] + eb[j2] * am[i][j1];
      const R t = cb[i2] * m[i1][j] - cb[i1] * m[i2][j];
      if (tabs(t) > ra + rb) return true;
    }
  }
  return false;
}

// Which shortcuts of the superquadric-superquadric solve are taken. superquadric_contact takes them
// all; perf/bench_tradeoff turns each off to measure its saving and its accuracy cost
// (docs/performance.md, "Speed against accuracy").
struct SqShortcuts {
  // Hessians only where Newton will use them: a line-search trial point gets one only when the
  // step is not predicted to converge (residual above sqrt(tolerance)/4; Newton then squares it),
  // rejected trials never; an accepted point without one gets it if it needs another step.
  bool lazy_hessian = true;
  // Two ellipsoids (n1 = n2 = 2): Perram and Wertheim's one-dimensional solve
  // (kernels/geometry/ellipsoid_pair.hpp) instead of the general 4x4 Newton; off, the general
  // solver runs on them (the independent check of the tests).
  bool ellipsoid_closed_form = true;
  // Other shapes: a surface-point solve stops without its confirming evaluation once the
  // predicted residual of the last Newton step, curvature/2 step^2 (curvature along the line from
  // the last two slopes), is below tolerance/10.
  bool predicted_surface_stop = true;
  // Other shapes: a surface-point solve starts from the gauge and gradient the midway solve left
  // at its point (its first evaluation, skipped).
  bool reuse_midway_gauge = true;
};

// Both gauges at a point given in A's body frame; B's derivatives rotated into A's frame.
template <class R>
struct PairGauges {
  GaugeEval<R> a, b;
};
template <class R>
KOKKOS_FORCEINLINE_FUNCTION PairGauges<R> eval_pair(const SuperquadricShape<R>& sa, const SuperquadricShape<R>& sb,
                                                    const Mat3<R>& mb, const Vec3<R>& cb, const Vec3<R>& x,
                                                    bool want_hessian) {
  PairGauges<R> e;
  e.a = evaluate_gauge(sa, x, want_hessian);
  const GaugeEval<R> gb = evaluate_gauge(sb, mul_transpose(mb, x - cb), want_hessian);
  e.b.G = gb.G;
  e.b.grad = mb * gb.grad;
  if (want_hessian) e.b.hess = congruence(mb, gb.hess);
  return e;
}

// Signed distance s along the line x + s dir to the surface G = 1 (1D Newton; G is convex
// along lines, so after the first step the iterates approach the root monotonically). g0, slope0:
// G and its slope along dir at x when the caller has them (the midway solve does), else g0 < 0.
template <class R>
KOKKOS_INLINE_FUNCTION R distance_to_surface(const SuperquadricShape<R>& sh, const Mat3<R>& m, const Vec3<R>& c,
                                             const Vec3<R>& x, const Vec3<R>& dir, R tol,
                                             bool predicted_stop = false, R g0 = R(-1), R slope0 = R(0)) {
  // Work in the body frame of the shape: p(s) = y + s d.
  const Vec3<R> y = mul_transpose(m, x - c), d = mul_transpose(m, dir);
  R s = R(0), s_prev = R(0), slope_prev = R(0);
  for (int k = 0; k < 12; ++k) {
    R phi, slope;
    if (k == 0 && g0 >= R(0)) {
      phi = g0 - R(1), slope = slope0;
    } else {
      const GaugeEval<R> g = evaluate_gauge(sh, y + s * d, false);
      phi = g.G - R(1), slope = dot(g.grad, d);
    }
    if (tabs(phi) <= tol || !(slope > R(0))) break;
    const R step = -phi / slope;
    if (predicted_stop && k > 0 && s != s_prev) {
      const R curvature = (slope - slope_prev) / (s - s_prev);
      if (tabs(R(0.5) * curvature * step * step) <= R(0.1) * tol) return s + step;
    }
    s_prev = s;
    slope_prev = slope;
    s += step;
  }
  return s;
}

// The pair's geometry for the solver, in A's body frame: gauges with derivatives, the two gauges
// alone, the surface points along a line and the (capped) curvature radii. General shapes:
template <class R>
struct GeneralPairGeometry {
  SuperquadricShape<R> sa, sb;
  Mat3<R> mb;  // B body -> A frame
  Vec3<R> cb;  // B's centre
  bool predicted_stop, reuse_midway;
  KOKKOS_INLINE_FUNCTION PairGauges<R> operator()(const Vec3<R>& x, bool want_hessian) const {
    return eval_pair(sa, sb, mb, cb, x, want_hessian);
  }
  KOKKOS_INLINE_FUNCTION R gauge_a(const Vec3<R>& x) const { return gauge(sa, x); }
  KOKKOS_INLINE_FUNCTION R gauge_b(const Vec3<R>& x) const { return gauge(sb, mul_transpose(mb, x - cb)); }
  // g: the gauge at x (A's frame), reused as the first Newton point when reuse_midway is set.
  KOKKOS_INLINE_FUNCTION R distance_a(const Vec3<R>& x, const Vec3<R>& dir, R tol, const GaugeEval<R>& g) const {
    const Mat3<R> id{{R(1), R(0), R(0)}, {R(0), R(1), R(0)}, {R(0), R(0), R(1)}};
    return distance_to_surface(sa, id, Vec3<R>{}, x, dir, tol, predicted_stop, reuse_midway ? g.G : R(-1),
                               dot(g.grad, dir));
  }
  KOKKOS_INLINE_FUNCTION R distance_b(const Vec3<R>& x, const Vec3<R>& dir, R tol, const GaugeEval<R>& g) const {
    return distance_to_surface(sb, mb, cb, x, dir, tol, predicted_stop, reuse_midway ? g.G : R(-1), dot(g.grad, dir));
  }
  KOKKOS_INLINE_FUNCTION R radius_a(const Vec3<R>& p) const {
    return contact_curvature_radius(sa, mean_curvature_radius(sa, p));
  }
  KOKKOS_INLINE_FUNCTION R radius_b(const Vec3<R>& p) const {
    return contact_curvature_radius(sb, mean_curvature_radius(sb, mul_transpose(mb, p - cb)));
  }
};

// Centre-line initial guess: the point of the segment between the centres where G_A = G_B
// (closed form by homogeneity), and the least-squares multiplier there.
template <class R, class Geo>
KOKKOS_INLINE_FUNCTION void midway_cold_start(const Geo& geo, const Vec3<R>& cb, Vec3<R>& x, R& lam) {
  const R ga = geo.gauge_a(cb), gb = geo.gauge_b(Vec3<R>{});
  x = (gb / (ga + gb)) * cb;
  const PairGauges<R> e = geo(x, false);
  const R bb = norm2(e.b.grad);
  lam = bb > R(0) ? -dot(e.a.grad, e.b.grad) / bb : R(1);
  if (!(lam > R(0))) lam = bb > R(0) ? kmath::sqrt(norm2(e.a.grad) / bb) : R(1);
}

// Newton-Raphson on the 4x4 midway system, with the step length capped at step_cap, lambda kept
// positive and a backtracking line search (at most line_steps halvings) on the merit
// len^2 |grad G_A + lambda grad G_B|^2 + (G_A - G_B)^2. Returns true on convergence; x, lam, e hold
// the last iterate; iterations is incremented per Newton step.
template <class R, class Geo>
KOKKOS_INLINE_FUNCTION bool midway_newton(const Geo& geo, R tol, int max_it, R step_cap, int line_steps, R len,
                                          Vec3<R>& x, R& lam, PairGauges<R>& e, int& iterations,
                                          bool keep_best, bool lazy_hessian) {
  e = geo(x, true);
  bool have_hessian = true;
  const R predict = R(0.25) * kmath::sqrt(tol);
  // keep_best: on failure, return the iterate of least merit instead of the last one.
  Vec3<R> x_best = x;
  R lam_best = lam, m_best = R(-1);
  for (int it = 0;; ++it) {
    const Vec3<R> r = e.a.grad + lam * e.b.grad;
    const R r4 = e.a.G - e.b.G;
    const R rn = norm(r), gan = norm(e.a.grad);
    const bool bad = !finite(rn) || !finite(r4) || !finite(lam);
    if (!bad && rn <= tol * gan && tabs(r4) <= tol) return true;
    if (keep_best && !bad) {
      const R m = len * len * rn * rn + r4 * r4;
      if (m_best < R(0) || m < m_best) m_best = m, x_best = x, lam_best = lam;
    }
    if (bad || it >= max_it) {
      if (keep_best && m_best >= R(0)) {
        x = x_best;
        lam = lam_best;
        e = geo(x, false);
      }
      return false;
    }
    if (!have_hessian) e = geo(x, true);
    const Sym3<R> h = e.a.hess + lam * e.b.hess;
    const Vec3<R> gb = e.b.grad, dg = e.a.grad - e.b.grad;
    R jac[4][4] = {{h.xx, h.xy, h.xz, gb.x}, {h.xy, h.yy, h.yz, gb.y}, {h.xz, h.yz, h.zz, gb.z}, {dg.x, dg.y, dg.z, R(0)}};
    R rhs[4] = {-r.x, -r.y, -r.z, -r4};
    if (!solve4(jac, rhs)) {
      it = max_it;  // singular: leave through the failure path above on the next pass
      continue;
    }
    const Vec3<R> dx{rhs[0], rhs[1], rhs[2]};
    const R dl = rhs[3];
    R alpha = R(1);
    const R ndx = norm(dx);
    if (ndx > step_cap) alpha = step_cap / ndx;
    if (dl < R(0) && lam + alpha * dl < R(0.1) * lam) alpha = R(0.9) * lam / (-dl);
    const R m0 = len * len * rn * rn + r4 * r4;
    // Will the full step converge? Then its point needs no Hessian.
    const bool last = lazy_hessian && alpha == R(1) && rn <= predict * gan && tabs(r4) <= predict;
    Vec3<R> xt;
    R lt;
    PairGauges<R> et;
    for (int ls = 0;; ++ls) {
      xt = x + alpha * dx;
      lt = lam + alpha * dl;
      have_hessian = !lazy_hessian || (ls == 0 && !last);
      et = geo(xt, have_hessian);
      const Vec3<R> rt = et.a.grad + lt * et.b.grad;
      const R r4t = et.a.G - et.b.G;
      const R m1 = len * len * norm2(rt) + r4t * r4t;
      if (m1 < m0 || ls >= line_steps) break;
      alpha *= R(0.5);
    }
    x = xt;
    lam = lt;
    e = et;
    ++iterations;
  }
}

// The solve from the box test on, for either geometry.
template <class Real, class Geo>
KOKKOS_INLINE_FUNCTION void solve_superquadric_pair(const Geo& geo, const SuperquadricShape<Real>& sa,
                                                    const SuperquadricShape<Real>& sb, const Vec3<Real>& xa,
                                                    const Quat<Real>& qa, const Mat3<Real>& mb,
                                                    const Vec3<Real>& cb, const SqContactOptions<Real>& opt,
                                                    const SqWarmStart<Real>& warm, Real ra, bool lazy_hessian,
                                                    SqContactResult<Real>& out) {
  // ra: A's bounding radius (the length scale of the merit).
  const Real small = tmin(min_semi_axis(sa), min_semi_axis(sb));
  Vec3<Real> x;
  Real lam;
  PairGauges<Real> e;
  bool ok = false;
  if (warm.lambda > Real(0)) {
    x = Real(0.5) * (warm.point_a + cb + mb * warm.point_b);
    lam = warm.lambda;
  } else {
    midway_cold_start(geo, cb, x, lam);
  }
  ok = midway_newton(geo, opt.tolerance, opt.max_iterations, Real(0.5) * small, 4, ra, x, lam, e, out.iterations,
                     false, lazy_hessian);
  if (!ok) {
    // Fallback: restart from the centre line, shorter steps, longer line search, own budget.
    out.fallback = true;
    midway_cold_start(geo, cb, x, lam);
    ok = midway_newton(geo, opt.tolerance, opt.fallback_iterations, Real(0.25) * small, 10, ra, x, lam, e,
                       out.iterations, true, lazy_hessian);
    if (!finite(e.a.G) || !finite(e.b.G) || !finite(lam)) {  // last resort: the centre-line point
      midway_cold_start(geo, cb, x, lam);
      e = geo(x, false);
    }
  }
  out.converged = ok;
  out.warm = midway_warm_start(x, mb, cb, lam);
  out.scale = Real(0.5) * (e.a.G + e.b.G);
  // Separated (the surfaces scaled by t meet: t > 1 means a gap): no surface points needed. The
  // margin keeps pairs within the solver tolerance of touching on the full path.
  if (ok && out.scale > Real(1) + Real(10) * opt.tolerance) return;
  // Common normal (B to A), symmetric in the two gradients.
  const Vec3<Real> n = normalized(normalized(e.b.grad) - normalized(e.a.grad));
  const Real s_a = geo.distance_a(x, -n, opt.tolerance, e.a);
  const Real s_b = geo.distance_b(x, n, opt.tolerance, e.b);
  Vec3<Real> pa, pb;
  set_surface_contact(out, xa, qa, x, n, s_a, s_b, pa, pb);
  if (out.contact) {
    out.radius_a = geo.radius_a(pa);
    out.radius_b = geo.radius_b(pb);
  }
}

// superquadric_contact with a choice of shortcuts (for measuring them).
template <class Real>
KOKKOS_INLINE_FUNCTION SqContactResult<Real> superquadric_contact_with(
    const SqShortcuts& shortcuts, const SuperquadricShape<Real>& sa, const Vec3<Real>& xa, const Quat<Real>& qa,
    const SuperquadricShape<Real>& sb, const Vec3<Real>& xb, const Quat<Real>& qb, const SqContactOptions<Real>& opt,
    const SqWarmStart<Real>& warm) {
  SqContactResult<Real> out;
  const Vec3<Real> d = xb - xa;
  const Real ra = bounding_radius(sa), rb = bounding_radius(sb);
  if (norm2(d) >= (ra + rb) * (ra + rb)) return out;
  // Everything in A's body frame: B's centre cb and orientation mb (B body -> A frame).
  const Vec3<Real> cb = rotate_inv(qa, d);
  const Mat3<Real> mb = rotation_matrix(conj(qa) * qb);
  // A pair with a warm start was solved last step (in contact, or apart by less than its
  // separation bound): the box test would rarely reject it and costs ~7% of a warm solve. Two
  // ellipsoids skip it: the first evaluation of their solve proves a pair apart for less, and
  // with a bound on its gap that the separation cache keeps (a box rejection leaves none).
  const bool warm_ok = warm.lambda > Real(0);
  const bool ellipsoids = sa.n1 == Real(2) && sa.n2 == Real(2) && sb.n1 == Real(2) && sb.n2 == Real(2);
  const bool ellipsoid_path = shortcuts.ellipsoid_closed_form && ellipsoids;
  if (opt.use_obb && !warm_ok && !ellipsoid_path &&
      obb_separated(Vec3<Real>{sa.a, sa.b, sa.c}, Vec3<Real>{sb.a, sb.b, sb.c}, mb, cb))
    return out;
  if (!(norm2(cb) > Real(0))) {  // coincident centres: no midway point; report a deep contact
    out.contact = true;
    out.overlap = ra + rb;
    out.normal = rotate(qa, Vec3<Real>{1, 0, 0});
    out.point = xa;
    out.radius_a = ra;
    out.radius_b = rb;
    out.fallback = true;
    return out;
  }
  if (ellipsoid_path) {
    solve_ellipsoid_pair(sa, sb, xa, qa, mb, cb, opt, warm, out);
  } else {
    solve_superquadric_pair(GeneralPairGeometry<Real>{sa, sb, mb, cb, shortcuts.predicted_surface_stop,
                                                       shortcuts.reuse_midway_gauge}, sa, sb, xa,
                            qa, mb, cb, opt, warm, ra, shortcuts.lazy_hessian, out);
  }
  return out;
}

}  // namespace detail

// Superquadric A at xa (orientation qa, body->world) against superquadric B. warm: the previous
// step's result.warm for this pair, or {} for a new pair.
template <class Real>
KOKKOS_INLINE_FUNCTION SqContactResult<Real> superquadric_contact(
    const SuperquadricShape<Real>& sa, const Vec3<Real>& xa, const Quat<Real>& qa, const SuperquadricShape<Real>& sb,
    const Vec3<Real>& xb, const Quat<Real>& qb, const SqContactOptions<Real>& opt = {},
    const SqWarmStart<Real>& warm = {}) {
  return detail::superquadric_contact_with(detail::SqShortcuts{}, sa, xa, qa, sb, xb, qb, opt, warm);
}

// Sphere A (centre p, radius r) against superquadric B: closest point of B's surface to p by Newton
// on x - p + nu grad G(x) = 0, G(x) = 1 (B's body frame), from the radial projection of p. The
// overlap is exact for a sphere: r minus the signed distance of p to the surface. normal: from B to
// the sphere. Fallback (counted): the radial projection.
template <class Real>
KOKKOS_INLINE_FUNCTION SqContactResult<Real> sphere_superquadric_contact(const Vec3<Real>& p, Real r,
                                                                         const SuperquadricShape<Real>& sb,
                                                                         const Vec3<Real>& xb, const Quat<Real>& qb,
                                                                         const SqContactOptions<Real>& opt = {}) {
  using namespace detail;
  SqContactResult<Real> out;
  const Real rb = bounding_radius(sb);
  const Vec3<Real> dw = p - xb;
  if (norm2(dw) >= (r + rb) * (r + rb)) return out;
  const Vec3<Real> y = rotate_inv(qb, dw);
  if (!(norm2(y) > Real(0))) {
    out.contact = true;
    out.overlap = r + min_semi_axis(sb);
    out.normal = rotate(qb, Vec3<Real>{1, 0, 0});
    out.point = p;
    out.radius_a = r;
    out.radius_b = rb;
    out.fallback = true;
    return out;
  }
  const Vec3<Real> x0 = surface_point_along(sb, y);
  Vec3<Real> x = x0;
  GaugeEval<Real> g = evaluate_gauge(sb, x, true);
  Real nu = dot(y - x, g.grad) / norm2(g.grad);
  const Real len = rb;
  bool ok = false;
  for (int it = 0;; ++it) {
    const Vec3<Real> res = x - y + nu * g.grad;
    const Real r4 = g.G - Real(1);
    if (!finite(norm2(res)) || !finite(r4)) break;
    if (norm(res) <= opt.tolerance * len && tabs(r4) <= opt.tolerance) {
      ok = true;
      break;
    }
    if (it >= opt.max_iterations) break;
    const Sym3<Real> h = nu * g.hess;
    Real jac[4][4] = {{Real(1) + h.xx, h.xy, h.xz, g.grad.x},
                      {h.xy, Real(1) + h.yy, h.yz, g.grad.y},
                      {h.xz, h.yz, Real(1) + h.zz, g.grad.z},
                      {g.grad.x, g.grad.y, g.grad.z, Real(0)}};
    Real rhs[4] = {-res.x, -res.y, -res.z, -r4};
    if (!solve4(jac, rhs)) break;
    Vec3<Real> dx{rhs[0], rhs[1], rhs[2]};
    const Real ndx = norm(dx), cap = Real(0.5) * min_semi_axis(sb);
    const Real alpha = ndx > cap ? cap / ndx : Real(1);
    x += alpha * dx;
    nu += alpha * rhs[3];
    g = evaluate_gauge(sb, x, true);
    ++out.iterations;
  }
  if (!ok) {
    out.fallback = true;
    x = x0;
    g = evaluate_gauge(sb, x, false);
  }
  out.converged = ok;
  const Vec3<Real> n = normalized(g.grad);
  const Real dist = dot(y - x, n);
  out.overlap = r - dist;
  out.contact = out.overlap > Real(0);
  out.normal = rotate(qb, n);
  out.point = xb + rotate(qb, Real(0.5) * (x + y - r * n));
  out.scale = g.G;
  if (out.contact) {
    out.radius_a = r;
    out.radius_b = contact_curvature_radius(sb, mean_curvature_radius(sb, x));
  }
  return out;
}

// The shape of a species, for the contact solver.
template <class Real>
KOKKOS_INLINE_FUNCTION SuperquadricShape<Real> shape_of(const SpeciesParams<Real>& s) {
  return {s.a, s.b, s.c, s.n1, s.n2};
}

}  // namespace tumbler
