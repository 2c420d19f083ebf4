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
// general solver's distance_to_surface). Branch-free (the root computed, then kept or not), so
// the batched solve's lanes vectorise it.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION R diagonal_quadric_distance(const Vec3<R>& ia, const Vec3<R>& y, const Vec3<R>& d) {
  const Vec3<R> qd = hadamard(ia, d);
  const R al = dot(d, qd), be = dot(y, qd), ga = dot(y, hadamard(ia, y)) - R(1);
  const R s = -ga / (be + kmath::sqrt(tmax(be * be - al * ga, R(0))));
  return be > R(0) ? s : R(0);
}
// Mean curvature radius at a surface point y of an axis-aligned ellipsoid Q = diag(ia):
// H = (tr Q |Q y|^2 - (Q y)^T Q (Q y)) / (2 |Q y|^3), then mean_curvature_radius of equal
// principal curvatures, branch-free as above.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION R diagonal_quadric_mean_radius(const Vec3<R>& ia, const Vec3<R>& y) {
  const Vec3<R> g = hadamard(ia, y);
  const R g2 = norm2(g);
  const R h = ((ia.x + ia.y + ia.z) * g2 - dot(g, hadamard(ia, g))) / (R(2) * g2 * kmath::sqrt(g2));
  const R hm = R(0.5) * (h + h);
  const R r = R(1) / hm;
  return hm > R(1) / kFlatRadius<R> ? r : kFlatRadius<R>;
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

// A pair's solve in A's body frame: A^-1 (diagonal), B^-1, B's centre r and the first l (the
// warm start's, or the centre line's when there is none).
template <class Real>
struct EllipsoidFrame {
  Vec3<Real> ainv;
  Sym3<Real> binv;
  Real l0;
};
template <class Real>
KOKKOS_FORCEINLINE_FUNCTION EllipsoidFrame<Real> ellipsoid_frame(const SuperquadricShape<Real>& sa, const SuperquadricShape<Real>& sb,
                                                               const Mat3<Real>& mb, const Vec3<Real>& cb, const SqWarmStart<Real>& warm) {
  EllipsoidFrame<Real> fr;
  fr.ainv = Vec3<Real>{sa.a * sa.a, sa.b * sa.b, sa.c * sa.c};
  fr.binv = congruence(mb, Sym3<Real>(sb.a * sb.a, sb.b * sb.b, sb.c * sb.c, Real(0), Real(0), Real(0)));
  if (warm.lambda > Real(0)) {
    fr.l0 = Real(1) / (Real(1) + warm.lambda);
  } else {
    // Centre line: spheres of A's and B's extents along it would give l = rho_A / (rho_A + rho_B).
    const Vec3<Real> ia = inverse_squares(sa.a, sa.b, sa.c), ib = inverse_squares(sb.a, sb.b, sb.c);
    const Vec3<Real> yb = mul_transpose(mb, cb);
    const Real ga = kmath::sqrt(dot(cb, hadamard(ia, cb))), gb = kmath::sqrt(dot(yb, hadamard(ib, yb)));
    fr.l0 = gb / (ga + gb);
  }
  return fr;
}

// How a lane's iteration ended.
enum EllipsoidEnd : int { kEllipsoidRunning = 0, kEllipsoidConverged, kEllipsoidApart, kEllipsoidBudget, kEllipsoidDegenerate };

// W pairs' ellipsoid solves side by side, in structure-of-arrays form so that a host compiler
// vectorises each stage's lane loop: every lane computes every stage (branch-free: both sides of
// a choice, then a select), and a lane that has ended keeps its values. Every lane does the
// arithmetic of one pair's scalar solve (superquadric_contact_with on two ellipsoids, then
// solve_ellipsoid_pair) in the same order whatever W, so a batch gives the same bits as W solves
// one at a time; the iteration runs as many steps as its slowest lane. Stages (ellipsoid_lanes):
//   frame    from the world data (set_world: A's and B's semi-axes and orientations, B's centre
//            relative to A's, the warm start's multiplier) to A's body frame: A^-1, B^-1, B's
//            centre and orientation there, the first l;
//   iterate  the safeguarded Newton on F'(l): the final l with the last evaluation there (u, G_A,
//            G_B, F), the next l of a pair proven apart at the first evaluation, the Newton steps,
//            the fallback flag and how the lane ended (EllipsoidEnd; these three as small whole
//            numbers in Real, so that every lane array has the lanes' width);
//   surface  the midway point and warm start, the normal, both surface distances, the overlap,
//            the world contact point and both curvature radii, for every lane;
// then finish_ellipsoid_lane reads one lane's answer as the scalar solve would give it.
template <class Real, int W>
struct EllipsoidLanes {
  // World data (set_world).
  Real saa[W], sab[W], sac[W], sba[W], sbb[W], sbc[W];  // semi-axes of A and B
  Real qaw[W], qax[W], qay[W], qaz[W], qbw[W], qbx[W], qby[W], qbz[W];
  Real dx[W], dy[W], dz[W];  // x_B - x_A
  Real lam[W];               // the warm start's multiplier (0: none)
  // A's body frame (frame).
  Real ax[W], ay[W], az[W];
  Real bxx[W], byy[W], bzz[W], bxy[W], bxz[W], byz[W];
  Real rx[W], ry[W], rz[W];
  Real m00[W], m01[W], m02[W], m10[W], m11[W], m12[W], m20[W], m21[W], m22[W];  // B body -> A frame
  // The iteration.
  Real l[W];
  Real ux[W], uy[W], uz[W], ga[W], gb[W], f[W], next[W];
  Real iterations[W], end[W], fallback[W];
  // The answer (surface).
  Real xx[W], xy[W], xz[W], pbx[W], pby[W], pbz[W];  // the midway point in A's frame and in B's
  Real mu[W], mu_apart[W], scale[W], scale_apart[W];
  Real overlap[W], nx[W], ny[W], nz[W], px[W], py[W], pz[W], rad_a[W], rad_b[W];

  KOKKOS_FORCEINLINE_FUNCTION void set_world(int q, const SuperquadricShape<Real>& sa, const SuperquadricShape<Real>& sb,
                                             const Quat<Real>& qa, const Quat<Real>& qb, const Vec3<Real>& d, Real lambda) {
    saa[q] = sa.a; sab[q] = sa.b; sac[q] = sa.c; sba[q] = sb.a; sbb[q] = sb.b; sbc[q] = sb.c;
    qaw[q] = qa.w; qax[q] = qa.x; qay[q] = qa.y; qaz[q] = qa.z;
    qbw[q] = qb.w; qbx[q] = qb.x; qby[q] = qb.y; qbz[q] = qb.z;
    dx[q] = d.x; dy[q] = d.y; dz[q] = d.z;
    lam[q] = lambda;
  }
  // Lanes n..W-1 repeat lane 0 (a partial batch computes whole vectors; their results are unused).
  KOKKOS_FORCEINLINE_FUNCTION void pad(int n) {
    for (int q = n; q < W; ++q) {
      saa[q] = saa[0]; sab[q] = sab[0]; sac[q] = sac[0]; sba[q] = sba[0]; sbb[q] = sbb[0]; sbc[q] = sbc[0];
      qaw[q] = qaw[0]; qax[q] = qax[0]; qay[q] = qay[0]; qaz[q] = qaz[0];
      qbw[q] = qbw[0]; qbx[q] = qbx[0]; qby[q] = qby[0]; qbz[q] = qbz[0];
      dx[q] = dx[0]; dy[q] = dy[0]; dz[q] = dz[0];
      lam[q] = lam[0];
    }
  }
  KOKKOS_FORCEINLINE_FUNCTION SuperquadricShape<Real> shape_a(int q) const { return {saa[q], sab[q], sac[q], Real(2), Real(2)}; }
  KOKKOS_FORCEINLINE_FUNCTION SuperquadricShape<Real> shape_b(int q) const { return {sba[q], sbb[q], sbc[q], Real(2), Real(2)}; }
  KOKKOS_FORCEINLINE_FUNCTION Quat<Real> quat_a(int q) const { return {qaw[q], qax[q], qay[q], qaz[q]}; }
  KOKKOS_FORCEINLINE_FUNCTION Vec3<Real> centre_b(int q) const { return {rx[q], ry[q], rz[q]}; }
  KOKKOS_FORCEINLINE_FUNCTION Mat3<Real> orientation_b(int q) const {
    return {{m00[q], m01[q], m02[q]}, {m10[q], m11[q], m12[q]}, {m20[q], m21[q], m22[q]}};
  }
};

// The frame stage: superquadric_contact_with's B in A's frame, then ellipsoid_frame. Straight-line
// code that the compiler vectorises on its own (an omp simd pragma would keep the small matrices
// as per-lane arrays in memory, which GCC 12 does not vectorise).
template <class Real, int W>
KOKKOS_INLINE_FUNCTION void frame_ellipsoid_lanes(EllipsoidLanes<Real, W>& z) {
  for (int q = 0; q < W; ++q) {
    const Quat<Real> qa{z.qaw[q], z.qax[q], z.qay[q], z.qaz[q]}, qb{z.qbw[q], z.qbx[q], z.qby[q], z.qbz[q]};
    const Vec3<Real> cb = rotate_inv(qa, Vec3<Real>{z.dx[q], z.dy[q], z.dz[q]});
    const Mat3<Real> mb = rotation_matrix(conj(qa) * qb);
    const Real sa_a = z.saa[q], sa_b = z.sab[q], sa_c = z.sac[q], sb_a = z.sba[q], sb_b = z.sbb[q], sb_c = z.sbc[q];
    const Sym3<Real> binv = congruence(mb, Sym3<Real>(sb_a * sb_a, sb_b * sb_b, sb_c * sb_c, Real(0), Real(0), Real(0)));
    // The first l: the warm start's, else the centre line's (both computed, one kept).
    const Real l_warm = Real(1) / (Real(1) + z.lam[q]);
    const Vec3<Real> ia = inverse_squares(sa_a, sa_b, sa_c), ib = inverse_squares(sb_a, sb_b, sb_c);
    const Vec3<Real> yb = mul_transpose(mb, cb);
    const Real g_a = kmath::sqrt(dot(cb, hadamard(ia, cb))), g_b = kmath::sqrt(dot(yb, hadamard(ib, yb)));
    const Real l_line = g_b / (g_a + g_b);
    z.l[q] = z.lam[q] > Real(0) ? l_warm : l_line;
    z.ax[q] = sa_a * sa_a; z.ay[q] = sa_b * sa_b; z.az[q] = sa_c * sa_c;
    z.bxx[q] = binv.xx; z.byy[q] = binv.yy; z.bzz[q] = binv.zz; z.bxy[q] = binv.xy; z.bxz[q] = binv.xz; z.byz[q] = binv.yz;
    z.rx[q] = cb.x; z.ry[q] = cb.y; z.rz[q] = cb.z;
    z.m00[q] = mb.r0.x; z.m01[q] = mb.r0.y; z.m02[q] = mb.r0.z;
    z.m10[q] = mb.r1.x; z.m11[q] = mb.r1.y; z.m12[q] = mb.r1.z;
    z.m20[q] = mb.r2.x; z.m21[q] = mb.r2.y; z.m22[q] = mb.r2.z;
  }
}

// The surface stage: solve_ellipsoid_pair's tail for every lane, whichever way it ended.
template <class Real, int W>
KOKKOS_INLINE_FUNCTION void surface_ellipsoid_lanes(EllipsoidLanes<Real, W>& z) {
  for (int q = 0; q < W; ++q) {
    const Real l = z.l[q];
    const Vec3<Real> ainv{z.ax[q], z.ay[q], z.az[q]}, u{z.ux[q], z.uy[q], z.uz[q]}, cb{z.rx[q], z.ry[q], z.rz[q]};
    const Mat3<Real> mb{{z.m00[q], z.m01[q], z.m02[q]}, {z.m10[q], z.m11[q], z.m12[q]}, {z.m20[q], z.m21[q], z.m22[q]}};
    const Quat<Real> qa{z.qaw[q], z.qax[q], z.qay[q], z.qaz[q]};
    const Real sa_a = z.saa[q], sa_b = z.sab[q], sa_c = z.sac[q], sb_a = z.sba[q], sb_b = z.sbb[q], sb_c = z.sbc[q];
    const Vec3<Real> x = (Real(1) - l) * hadamard(ainv, u);
    const Vec3<Real> yb = mul_transpose(mb, x - cb);  // midway_warm_start's point_b
    const Real next = z.next[q];
    z.mu[q] = (Real(1) - l) / l;
    z.mu_apart[q] = (Real(1) - next) / next;
    z.scale[q] = Real(0.5) * (z.ga[q] + z.gb[q]);
    z.scale_apart[q] = kmath::sqrt(z.f[q]);
    // normalized(-u), the common normal from B to A.
    const Vec3<Real> mu_vec = -u;
    const Real nn = norm(mu_vec);
    const Real inv = Real(1) / nn;
    const Vec3<Real> n = nn > Real(0) ? Vec3<Real>{inv * mu_vec.x, inv * mu_vec.y, inv * mu_vec.z} : Vec3<Real>{};
    const Vec3<Real> ia = inverse_squares(sa_a, sa_b, sa_c), ib = inverse_squares(sb_a, sb_b, sb_c);
    const Vec3<Real> nb = mul_transpose(mb, n);
    const Real s_a = diagonal_quadric_distance(ia, x, -n);
    const Real s_b = diagonal_quadric_distance(ib, yb, nb);
    // set_surface_contact with A at the origin.
    const Vec3<Real> nw = rotate(qa, n);
    const Vec3<Real> pa = x - s_a * n, pb = x + s_b * n;
    const Vec3<Real> point = Vec3<Real>{} + rotate(qa, Real(0.5) * (pa + pb));
    const SuperquadricShape<Real> sa{sa_a, sa_b, sa_c, Real(2), Real(2)}, sb{sb_a, sb_b, sb_c, Real(2), Real(2)};
    z.rad_a[q] = contact_curvature_radius(sa, diagonal_quadric_mean_radius(ia, pa));
    z.rad_b[q] = contact_curvature_radius(sb, diagonal_quadric_mean_radius(ib, yb + s_b * nb));
    z.xx[q] = x.x; z.xy[q] = x.y; z.xz[q] = x.z;
    z.pbx[q] = yb.x; z.pby[q] = yb.y; z.pbz[q] = yb.z;
    z.overlap[q] = s_a + s_b;
    z.nx[q] = nw.x; z.ny[q] = nw.y; z.nz[q] = nw.z;
    z.px[q] = point.x; z.py[q] = point.y; z.pz[q] = point.z;
  }
}

template <class Real, int W>
KOKKOS_INLINE_FUNCTION void solve_ellipsoid_lanes(EllipsoidLanes<Real, W>& z, const SqContactOptions<Real>& opt) {
  const Real tol = opt.tolerance;
  const int max_it = opt.max_iterations, budget = opt.max_iterations + opt.fallback_iterations;
  const Real apart = (Real(1) + Real(10) * tol) * (Real(1) + Real(10) * tol);
  Real lo[W], hi[W];
  for (int q = 0; q < W; ++q) {
    lo[q] = Real(0); hi[q] = Real(1);
    z.ux[q] = z.uy[q] = z.uz[q] = z.ga[q] = z.gb[q] = z.f[q] = z.next[q] = Real(0);  // every lane writes them at the first evaluation
    z.iterations[q] = Real(0); z.end[q] = Real(kEllipsoidRunning); z.fallback[q] = Real(0);
  }
  for (int it = 0;; ++it) {
    int running = 0;
    // This iteration's loop-invariant tests as values (a vectoriser cannot mix a scalar boolean
    // into lane masks): the apart test runs at the first evaluation only.
    const Real apart_now = it == 0 ? apart : Real(INFINITY);
    const Real budget_end = it >= budget ? Real(kEllipsoidBudget) : Real(0);
    const Real fallback_now = it >= max_it ? Real(1) : Real(0);
#if defined(_OPENMP) && !defined(__CUDA_ARCH__) && !defined(__HIP_DEVICE_COMPILE__)
#pragma omp simd simdlen(W) reduction(+ : running)
#endif
    for (int q = 0; q < W; ++q) {
      const Real l = z.l[q], m = Real(1) - l;
      // C = (1 - l) A^-1 + l B^-1, its inverse by the adjugate (as inverse_sym3), u = C^-1 r, then
      // a = u.A^-1 u, b = u.B^-1 u, G_A = (1 - l) sqrt(a), G_B = l sqrt(b), F and F'.
      const Real cxx = m * z.ax[q] + l * z.bxx[q], cyy = m * z.ay[q] + l * z.byy[q], czz = m * z.az[q] + l * z.bzz[q];
      const Real cxy = l * z.bxy[q], cxz = l * z.bxz[q], cyz = l * z.byz[q];
      const Real c00 = cyy * czz - cyz * cyz, c11 = cxx * czz - cxz * cxz, c22 = cxx * cyy - cxy * cxy;
      const Real c01 = cxz * cyz - cxy * czz, c02 = cxy * cyz - cxz * cyy, c12 = cxy * cxz - cxx * cyz;
      const Real det = cxx * c00 + cxy * c01 + cxz * c02;
      const Real s = Real(1) / det;
      const Real ixx = s * c00, iyy = s * c11, izz = s * c22, ixy = s * c01, ixz = s * c02, iyz = s * c12;
      const Real rx = z.rx[q], ry = z.ry[q], rz = z.rz[q];
      const Real ux = ixx * rx + ixy * ry + ixz * rz, uy = ixy * rx + iyy * ry + iyz * rz, uz = ixz * rx + iyz * ry + izz * rz;
      const Real aux = z.ax[q] * ux, auy = z.ay[q] * uy, auz = z.az[q] * uz;
      const Real bux = z.bxx[q] * ux + z.bxy[q] * uy + z.bxz[q] * uz;
      const Real buy = z.bxy[q] * ux + z.byy[q] * uy + z.byz[q] * uz;
      const Real buz = z.bxz[q] * ux + z.byz[q] * uy + z.bzz[q] * uz;
      const Real a = ux * aux + uy * auy + uz * auz, b = ux * bux + uy * buy + uz * buz;
      const Real ga = m * kmath::sqrt(a), gb = l * kmath::sqrt(b);
      const Real f = l * (m * a + l * b) * m;
      const Real f1 = m * a * m - l * l * b;
      // Tests as 0/1 values: GCC 12 vectorises selects on one comparison each, not chains of
      // boolean logic.
      const Real ok = (det != Real(0) ? Real(1) : Real(0)) * ((f1 - f1) == Real(0) ? Real(1) : Real(0)) *
                      ((ga - ga) == Real(0) ? Real(1) : Real(0)) * ((gb - gb) == Real(0) ? Real(1) : Real(0));
      // F''(l) = -2 r.u + (1 - l)^2 a' - l^2 b', with u' = -C^-1 (B^-1 - A^-1) u, a' = 2 u'.A^-1 u,
      // b' = 2 u'.B^-1 u.
      const Real wx = bux - aux, wy = buy - auy, wz = buz - auz;
      const Real dux = -(ixx * wx + ixy * wy + ixz * wz), duy = -(ixy * wx + iyy * wy + iyz * wz), duz = -(ixz * wx + iyz * wy + izz * wz);
      const Real da = Real(2) * (aux * dux + auy * duy + auz * duz), db = Real(2) * (bux * dux + buy * duy + buz * duz);
      const Real f2 = Real(-2) * (m * a + l * b) + m * m * da - l * l * db;
      // How the lane ends here, in the scalar loop's order of tests (0: it goes on).
      const Real conv = tabs(ga - gb) <= tol ? Real(1) : Real(0);
      const Real apt = f > apart_now ? Real(1) : Real(0);
      const Real end = (Real(1) - ok) * Real(kEllipsoidDegenerate) +
                       ok * (conv * Real(kEllipsoidConverged) + (Real(1) - conv) * (apt * Real(kEllipsoidApart) + (Real(1) - apt) * budget_end));
      const Real active = z.end[q] == Real(0) ? Real(1) : Real(0);
      const Real move = active * (end == Real(0) ? Real(1) : Real(0));
      // A pair proven apart keeps l after one Newton step as its next start.
      Real after = f2 < Real(0) ? l - f1 / f2 : l;
      after = (after > Real(0) && after < Real(1)) ? after : l;
      // The bracketed Newton step.
      const Real nlo = f1 > Real(0) ? l : lo[q], nhi = f1 > Real(0) ? hi[q] : l;
      Real step = f2 < Real(0) ? l - f1 / f2 : Real(0.5) * (nlo + nhi);
      step = (step > nlo && step < nhi) ? step : Real(0.5) * (nlo + nhi);
      z.ux[q] = active != Real(0) ? ux : z.ux[q];
      z.uy[q] = active != Real(0) ? uy : z.uy[q];
      z.uz[q] = active != Real(0) ? uz : z.uz[q];
      z.ga[q] = active != Real(0) ? ga : z.ga[q];
      z.gb[q] = active != Real(0) ? gb : z.gb[q];
      z.f[q] = active != Real(0) ? f : z.f[q];
      z.next[q] = active != Real(0) ? after : z.next[q];
      z.end[q] = active != Real(0) ? end : z.end[q];
      z.fallback[q] = tmax(z.fallback[q], move * fallback_now);
      z.iterations[q] += move;
      lo[q] = move != Real(0) ? nlo : lo[q];
      hi[q] = move != Real(0) ? nhi : hi[q];
      z.l[q] = move != Real(0) ? step : l;
      running += move != Real(0) ? 1 : 0;
    }
    if (running == 0) break;
  }
}

// The three stages; the host's copy compiled on its own (inlined into a large pass, GCC 12 keeps
// the lane loops scalar; it vectorises them standalone).
template <class Real, int W>
KOKKOS_INLINE_FUNCTION void ellipsoid_lanes(EllipsoidLanes<Real, W>& z, const SqContactOptions<Real>& opt) {
  frame_ellipsoid_lanes(z);
  solve_ellipsoid_lanes(z, opt);
  surface_ellipsoid_lanes(z);
}
template <class Real, int W>
#if defined(__GNUC__)
__attribute__((noinline))
#endif
void ellipsoid_lanes_host(EllipsoidLanes<Real, W>& z, const SqContactOptions<Real>& opt) {
  ellipsoid_lanes(z, opt);
}

// Lane q's answer as superquadric_contact gives it for the same two ellipsoids (A at the origin).
template <class Real, int W>
KOKKOS_INLINE_FUNCTION void finish_ellipsoid_lane(const EllipsoidLanes<Real, W>& z, int q, const SqContactOptions<Real>& opt,
                                                  SqContactResult<Real>& out) {
  const Vec3<Real> x{z.xx[q], z.xy[q], z.xz[q]}, yb{z.pbx[q], z.pby[q], z.pbz[q]};
  out.iterations += int(z.iterations[q]);
  if (z.fallback[q] != Real(0)) out.fallback = true;
  const int end = int(z.end[q]);
  if (end == kEllipsoidApart) {
    // Proven apart by the first evaluation (solve_ellipsoid_pair): the bound sqrt(F(l)) as the
    // scale, and l after one Newton step as the next start.
    out.converged = true;
    out.scale = z.scale_apart[q];
    out.warm = SqWarmStart<Real>{x, yb, z.mu_apart[q]};
    return;
  }
  const bool ok = end == kEllipsoidConverged;
  if (!ok) out.fallback = true;             // the first budget did not end it (counted)
  if (end == kEllipsoidDegenerate) return;  // degenerate (never seen for positive semi-axes): no contact, flagged
  out.converged = ok;
  out.scale = z.scale[q];
  out.warm = SqWarmStart<Real>{x, yb, z.mu[q]};
  if (ok && out.scale > Real(1) + Real(10) * opt.tolerance) return;  // apart: no surface points needed
  out.overlap = z.overlap[q];
  out.contact = out.overlap > Real(0);
  out.normal = Vec3<Real>{z.nx[q], z.ny[q], z.nz[q]};
  out.point = Vec3<Real>{z.px[q], z.py[q], z.pz[q]};
  if (out.contact) {
    out.radius_a = z.rad_a[q];
    out.radius_b = z.rad_b[q];
  }
}

// The solve from the box test on (the caller has A at the origin of its frame, B's centre at cb and
// its orientation mb there). opt.max_iterations Newton steps, then opt.fallback_iterations more
// (counted as the fallback) with the same bracket. The same arithmetic as one lane of
// solve_ellipsoid_lanes and finish_ellipsoid_lane (the same bits), with early exits.
template <class Real>
KOKKOS_INLINE_FUNCTION void solve_ellipsoid_pair(const SuperquadricShape<Real>& sa, const SuperquadricShape<Real>& sb,
                                                 const Vec3<Real>& xa, const Quat<Real>& qa, const Mat3<Real>& mb,
                                                 const Vec3<Real>& cb, const SqContactOptions<Real>& opt,
                                                 const SqWarmStart<Real>& warm, SqContactResult<Real>& out) {
  const EllipsoidFrame<Real> fr = ellipsoid_frame(sa, sb, mb, cb, warm);
  const Vec3<Real>& ainv = fr.ainv;
  const Sym3<Real>& binv = fr.binv;
  Real l = fr.l0;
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
