// Ellipsoid-ellipsoid narrow phase (n1 = n2 = 2 on both bodies), the production path for every
// spheroid and ellipsoid scene: Perram & Wertheim's contact function (J. Comput. Phys. 58, 1985)
// maximised over one scalar, warm-started from the previous step. It finds the same midway point as
// the general superquadric solver (kernels/geometry/superquadric_contact.hpp), which checks it.
//
// In A's body frame with A^-1 = diag(a^2, b^2, c^2), B^-1 = M diag(a_B^2, b_B^2, c_B^2) M^T and r the
// centre of B, let C(l) = (1 - l) A^-1 + l B^-1 and u = C^-1 r. Then x = (1 - l) A^-1 u satisfies
// Q_A x = (1 - l) u and Q_B (x - r) = -l u, so the two gradients are antiparallel for every l, and
//     G_A(x)^2 - G_B(x)^2 = (1 - l)^2 u.A^-1 u - l^2 u.B^-1 u = F'(l),
//     F(l) = l (1 - l) r.u,
// with F concave on [0, 1]: the midway point is the root of F' (safeguarded Newton in the bracket
// [0, 1], which cannot fail), t^2 = max F, and F(l) <= t^2 for every l, so one evaluation at the
// previous step's l proves a pair apart with a bound on t that is tight to second order in the
// change of l. Each evaluation is a 3x3 symmetric inverse (one division) and four products.
// The multiplier stored as the warm start is the general solver's: grad G_A + mu grad G_B = 0 with
// mu = (1 - l) / l, so either solver can continue from the other's history.
#pragma once

#include "kernels/geometry/contact_result.hpp"
#include "kernels/physics/contact_radius.hpp"
#include "shapes/superquadric.hpp"

namespace tumbler::detail {

// Root of (y + s d)^T Q (y + s d) = 1 for Q = diag(ia) that 1D Newton from s = 0 reaches (the
// stable form of the quadratic's root; 0 where the line leaves the body's centre side, as the
// general solver's distance_to_surface).
template <class R>
KOKKOS_FORCEINLINE_FUNCTION R diagonal_quadric_distance(const Vec3<R>& ia, const Vec3<R>& y, const Vec3<R>& d) {
  const Vec3<R> qd = hadamard(ia, d);
  const R al = dot(d, qd), be = dot(y, qd), ga = dot(y, hadamard(ia, y)) - R(1);
  if (!(be > R(0))) return R(0);
  return -ga / (be + kmath::sqrt(tmax(be * be - al * ga, R(0))));
}
// Mean curvature radius at a surface point y of an axis-aligned ellipsoid Q = diag(ia):
// H = (tr Q |Q y|^2 - (Q y)^T Q (Q y)) / (2 |Q y|^3).
template <class R>
KOKKOS_INLINE_FUNCTION R diagonal_quadric_mean_radius(const Vec3<R>& ia, const Vec3<R>& y) {
  const Vec3<R> g = hadamard(ia, y);
  const R g2 = norm2(g);
  const R h = ((ia.x + ia.y + ia.z) * g2 - dot(g, hadamard(ia, g))) / (R(2) * g2 * kmath::sqrt(g2));
  return mean_curvature_radius(PrincipalCurvatures<R>{h, h});
}

// F and its first derivative at one l; pw_second adds F'' (only for a Newton step).
template <class R>
struct PwEval {
  Sym3<R> ci;              // C(l)^-1
  Vec3<R> u, au, bu;       // C^-1 r, A^-1 u, B^-1 u
  R a = R(0), b = R(0);    // u.A^-1 u, u.B^-1 u
  R f = R(0);              // F(l)
  R ga = R(0), gb = R(0);  // G_A(x), G_B(x) at x = (1 - l) A^-1 u
  R f1 = R(0);             // F'(l)
  bool ok = false;
};
template <class R>
KOKKOS_FORCEINLINE_FUNCTION PwEval<R> pw_evaluate(const Vec3<R>& ainv, const Sym3<R>& binv, const Vec3<R>& r, R l) {
  PwEval<R> e;
  const R m = R(1) - l;
  const Sym3<R> c(m * ainv.x + l * binv.xx, m * ainv.y + l * binv.yy, m * ainv.z + l * binv.zz, l * binv.xy,
                  l * binv.xz, l * binv.yz);
  if (!inverse_sym3(c, e.ci)) return e;
  e.u = e.ci * r;
  e.au = hadamard(ainv, e.u);
  e.bu = binv * e.u;
  e.a = dot(e.u, e.au);
  e.b = dot(e.u, e.bu);
  e.ga = m * kmath::sqrt(e.a);
  e.gb = l * kmath::sqrt(e.b);
  e.f = l * (m * e.a + l * e.b) * m;  // l (1 - l) r.u with r.u = u.C u
  e.f1 = m * e.a * m - l * l * e.b;
  e.ok = finite(e.f1) && finite(e.ga) && finite(e.gb);
  return e;
}
// F''(l) = -2 r.u + (1 - l)^2 a' - l^2 b', with u' = -C^-1 (B^-1 - A^-1) u, a' = 2 u'.A^-1 u,
// b' = 2 u'.B^-1 u.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION R pw_second(const PwEval<R>& e, R l) {
  const R m = R(1) - l;
  const Vec3<R> du = -(e.ci * (e.bu - e.au));
  const R da = R(2) * dot(e.au, du), db = R(2) * dot(e.bu, du);
  return R(-2) * (m * e.a + l * e.b) + m * m * da - l * l * db;
}
// 1 / (a^2, b^2, c^2) with one division.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Vec3<R> inverse_squares(R a, R b, R c) {
  const R r = R(1) / (a * b * c);
  const R ia = b * c * r, ib = a * c * r, ic = a * b * r;
  return {ia * ia, ib * ib, ic * ic};
}

// The solve from the box test on (the caller has A at the origin of its frame, B's centre at cb and
// its orientation mb there). opt.max_iterations Newton steps, then opt.fallback_iterations more
// (counted as the fallback) with the same bracket.
template <class Real>
KOKKOS_INLINE_FUNCTION void solve_ellipsoid_pair(const SuperquadricShape<Real>& sa, const SuperquadricShape<Real>& sb,
                                                 const Vec3<Real>& xa, const Quat<Real>& qa, const Mat3<Real>& mb,
                                                 const Vec3<Real>& cb, const SqContactOptions<Real>& opt,
                                                 const SqWarmStart<Real>& warm, SqContactResult<Real>& out) {
  const Vec3<Real> ainv{sa.a * sa.a, sa.b * sa.b, sa.c * sa.c};
  const Sym3<Real> binv =
      congruence(mb, Sym3<Real>(sb.a * sb.a, sb.b * sb.b, sb.c * sb.c, Real(0), Real(0), Real(0)));
  const bool warm_ok = warm.lambda > Real(0);
  Real l;
  if (warm_ok) {
    l = Real(1) / (Real(1) + warm.lambda);
  } else {
    // Centre line: spheres of A's and B's extents along it would give l = rho_A / (rho_A + rho_B).
    const Vec3<Real> ia = inverse_squares(sa.a, sa.b, sa.c), ib = inverse_squares(sb.a, sb.b, sb.c);
    const Vec3<Real> yb = mul_transpose(mb, cb);
    const Real ga = kmath::sqrt(dot(cb, hadamard(ia, cb))), gb = kmath::sqrt(dot(yb, hadamard(ib, yb)));
    l = gb / (ga + gb);
  }
  const Real tol = opt.tolerance;
  const int budget = opt.max_iterations + opt.fallback_iterations;
  Real lo = Real(0), hi = Real(1);
  PwEval<Real> e = pw_evaluate(ainv, binv, cb, l);
  bool ok = false;
  for (int it = 0;; ++it) {
    if (!e.ok) break;
    if (tabs(e.ga - e.gb) <= tol) {
      ok = true;
      break;
    }
    // Proven apart by the first evaluation: F(l) <= t^2, so t >= sqrt(F(l)) > 1 + margin (the
    // separation cache's bound, reported as the scale; no surface points are needed). From a warm
    // start the bound is tight to second order in the error of l; the pair keeps l after one
    // Newton step as its next start, so a start from the centre line tightens solve by solve.
    if (it == 0 && e.f > (Real(1) + Real(10) * tol) * (Real(1) + Real(10) * tol)) {
      const Real f2 = pw_second(e, l);
      Real next = f2 < Real(0) ? l - e.f1 / f2 : l;
      if (!(next > Real(0) && next < Real(1))) next = l;
      out.converged = true;
      out.scale = kmath::sqrt(e.f);
      out.warm = midway_warm_start((Real(1) - l) * hadamard(ainv, e.u), mb, cb, (Real(1) - next) / next);
      return;
    }
    if (it >= budget) break;
    if (it >= opt.max_iterations) out.fallback = true;
    if (e.f1 > Real(0)) lo = l;
    else hi = l;
    const Real f2 = pw_second(e, l);
    Real next = f2 < Real(0) ? l - e.f1 / f2 : Real(0.5) * (lo + hi);
    if (!(next > lo && next < hi)) next = Real(0.5) * (lo + hi);
    ++out.iterations;
    l = next;
    e = pw_evaluate(ainv, binv, cb, l);
  }
  if (!ok) out.fallback = true;  // the first budget did not end it (counted)
  if (!e.ok) return;             // degenerate (never seen for positive semi-axes): no contact, flagged
  const Vec3<Real> x = (Real(1) - l) * hadamard(ainv, e.u);
  out.converged = ok;
  out.scale = Real(0.5) * (e.ga + e.gb);
  out.warm = midway_warm_start(x, mb, cb, (Real(1) - l) / l);
  if (ok && out.scale > Real(1) + Real(10) * tol) return;  // apart: no surface points needed
  // Common normal from B to A: grad G_A is along u at x.
  const Vec3<Real> n = normalized(-e.u);
  const Vec3<Real> ia = inverse_squares(sa.a, sa.b, sa.c), ib = inverse_squares(sb.a, sb.b, sb.c);
  const Vec3<Real> yb = out.warm.point_b, nb = mul_transpose(mb, n);
  const Real s_a = diagonal_quadric_distance(ia, x, -n);
  const Real s_b = diagonal_quadric_distance(ib, yb, nb);
  Vec3<Real> pa, pb;
  set_surface_contact(out, xa, qa, x, n, s_a, s_b, pa, pb);
  if (out.contact) {
    out.radius_a = contact_curvature_radius(sa, diagonal_quadric_mean_radius(ia, pa));
    out.radius_b = contact_curvature_radius(sb, diagonal_quadric_mean_radius(ib, yb + s_b * nb));
  }
}

}  // namespace tumbler::detail
