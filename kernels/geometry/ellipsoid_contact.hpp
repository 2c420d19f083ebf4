// Ellipsoid–ellipsoid contact by an independent method, Perram & Wertheim's contact function,
// to check the general superquadric solver (kernels/geometry/superquadric_contact.hpp) against.
#pragma once

#include "kernels/geometry/superquadric_contact.hpp"

namespace tumbler {

// Ellipsoid-ellipsoid contact by Perram & Wertheim (J. Comput. Phys. 58, 1985), for checking the
// general solver (uses a, b, c only). F(lambda) = lambda (1-lambda) d^T C^-1 d with
// C = (1-lambda) A^-1 + lambda B^-1 is concave on [0, 1]; its maximum is t^2, and the touching point
// is x = (1-lambda) A^-1 w, w = C^-1 d. Safeguarded Newton on F'(lambda) = 0 in the bracket [0, 1];
// the surface points along the normal are roots of quadratics.
template <class Real>
KOKKOS_INLINE_FUNCTION SqContactResult<Real> ellipsoid_contact_perram_wertheim(
    const SuperquadricShape<Real>& sa, const Vec3<Real>& xa, const Quat<Real>& qa, const SuperquadricShape<Real>& sb,
    const Vec3<Real>& xb, const Quat<Real>& qb, Real tol = sizeof(Real) == 8 ? Real(1e-13) : Real(1e-6),
    int max_iterations = 60) {
  using namespace detail;
  SqContactResult<Real> out;
  const Vec3<Real> d = rotate_inv(qa, xb - xa);  // A's frame
  const Mat3<Real> mb = rotation_matrix(conj(qa) * qb);
  const Sym3<Real> ainv{sa.a * sa.a, sa.b * sa.b, sa.c * sa.c, Real(0), Real(0), Real(0)};
  const Sym3<Real> binv = congruence(mb, Sym3<Real>{sb.a * sb.a, sb.b * sb.b, sb.c * sb.c, Real(0), Real(0), Real(0)});
  const Sym3<Real> dm = binv + Real(-1) * ainv;
  Real lo = Real(0), hi = Real(1), lam = Real(0.5);
  Vec3<Real> w;
  for (int it = 0; it < max_iterations; ++it) {
    const Sym3<Real> cm = (Real(1) - lam) * ainv + lam * binv;
    solve_spd3(cm, d, w);
    const Vec3<Real> dw = dm * w;
    const Real dtw = dot(d, w), wdw = dot(w, dw);
    const Real f1 = (Real(1) - Real(2) * lam) * dtw - lam * (Real(1) - lam) * wdw;
    Vec3<Real> z;
    solve_spd3(cm, dw, z);
    const Real f2 = -Real(2) * dtw - Real(2) * (Real(1) - Real(2) * lam) * wdw + Real(2) * lam * (Real(1) - lam) * dot(z, dw);
    ++out.iterations;
    if (f1 > Real(0)) lo = lam; else hi = lam;
    Real next = f2 < Real(0) ? lam - f1 / f2 : Real(0.5) * (lo + hi);
    if (!(next > lo && next < hi)) next = Real(0.5) * (lo + hi);
    const bool done = tabs(next - lam) <= tol || hi - lo <= tol;
    lam = next;
    if (done) {
      out.converged = true;
      break;
    }
  }
  const Sym3<Real> cm = (Real(1) - lam) * ainv + lam * binv;
  solve_spd3(cm, d, w);
  out.scale = kmath::sqrt(lam * (Real(1) - lam) * dot(d, w));
  const Vec3<Real> x = (Real(1) - lam) * (ainv * w);
  const Vec3<Real> n = normalized(-w);  // grad of B's quadratic form at x is -lambda w
  // A: q_A(x - s n) = 1 with A = ainv^-1 (diagonal).
  const Vec3<Real> ia{Real(1) / ainv.xx, Real(1) / ainv.yy, Real(1) / ainv.zz};
  const Real al = dot(n, hadamard(ia, n)), be = dot(x, hadamard(ia, n)), ga = dot(x, hadamard(ia, x)) - Real(1);
  const Real s_a = ga / (be - kmath::sqrt(tmax(be * be - al * ga, Real(0))));
  // B: in B's body frame y = mb^T (x - d), m = mb^T n; q_B(y + s m) = 1.
  const Vec3<Real> yb = mul_transpose(mb, x - d), nb = mul_transpose(mb, n);
  const Vec3<Real> ib{Real(1) / (sb.a * sb.a), Real(1) / (sb.b * sb.b), Real(1) / (sb.c * sb.c)};
  const Real al2 = dot(nb, hadamard(ib, nb)), be2 = dot(yb, hadamard(ib, nb)), ga2 = dot(yb, hadamard(ib, yb)) - Real(1);
  const Real s_b = -ga2 / (be2 + kmath::sqrt(tmax(be2 * be2 - al2 * ga2, Real(0))));
  out.overlap = s_a + s_b;
  out.contact = out.overlap > Real(0);
  out.normal = rotate(qa, n);
  const Vec3<Real> pa = x - s_a * n, pb = x + s_b * n;
  out.point = xa + rotate(qa, Real(0.5) * (pa + pb));
  // As a warm start for superquadric_contact: grad G_A + mu grad G_B = 0 with mu = (1-lambda)/lambda.
  out.warm.point_a = x;
  out.warm.point_b = mul_transpose(mb, x - d);
  out.warm.lambda = (Real(1) - lam) / lam;
  if (out.contact) {
    out.radius_a = contact_curvature_radius(sa, mean_curvature_radius(sa, pa));
    out.radius_b = contact_curvature_radius(sb, mean_curvature_radius(sb, mul_transpose(mb, pb - d)));
  }
  return out;
}

}  // namespace tumbler
