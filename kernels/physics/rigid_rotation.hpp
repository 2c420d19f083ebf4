// Rotation of a rigid body with principal moments I (body frame), orientation q (body → world).
// The free-rotor step is the symmetric NO_SQUISH splitting of Miller et al. (J. Chem. Phys. 116,
// 8649, 2002): H = Σ L_k²/2I_k is split into exactly solvable rotations about the body axes,
// composed x(h/2) y(h/2) z(h) y(h/2) x(h/2). It is symplectic and time-reversible, keeps |L|
// exactly (every sub-step is a rotation) and the energy to O(h²) with no drift.
#pragma once

#include "core/quat.hpp"

namespace tumbler {

template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> world_to_body_inertia_apply(const Quat<Real>& q, const Real inertia[3], const Vec3<Real>& w_world) {
  const Vec3<Real> wb = rotate_inv(q, w_world);
  return rotate(q, Vec3<Real>{inertia[0] * wb.x, inertia[1] * wb.y, inertia[2] * wb.z});
}

namespace detail {
// sin and cos of a half angle x. A step's rotation is small (omega dt ~ 1e-3 rad), where the Taylor
// polynomials to x^7 and x^8 are exact to rounding: for |x| < 0.03 the first neglected terms are
// x^9/9! < 6e-20 and x^10/10! < 2e-22, far below half an ulp of sin x and cos x. Horner's form
// with the reciprocal factorials as constants: multiplications only (a division by 6 is not a
// multiplication by 1/6 to the compiler, and the seven divisions of the nested form were most of
// the free-rotor step). Larger angles take the library functions.
template <class Real>
KOKKOS_FORCEINLINE_FUNCTION void half_angle_taylor(Real x, Real& s, Real& c) {
  const Real x2 = x * x;
  constexpr Real s3 = Real(-1.0 / 6), s5 = Real(1.0 / 120), s7 = Real(-1.0 / 5040);
  constexpr Real c2 = Real(-0.5), c4 = Real(1.0 / 24), c6 = Real(-1.0 / 720), c8 = Real(1.0 / 40320);
  s = x + x * (x2 * (s3 + x2 * (s5 + x2 * s7)));
  c = Real(1) + x2 * (c2 + x2 * (c4 + x2 * (c6 + x2 * c8)));
}
inline constexpr double kTaylorHalfAngle = 0.03;  // |x| below this takes the polynomials
template <class Real>
KOKKOS_FORCEINLINE_FUNCTION void half_angle_sincos(Real x, Real& s, Real& c) {
  if (tabs(x) < Real(kTaylorHalfAngle)) {
    half_angle_taylor(x, s, c);
  } else {
    s = kmath::sin(x);
    c = kmath::cos(x);
  }
}
// Free rotation about body axis k by angle phi: q ← q ⊗ exp(phi e_k / 2), L_b ← R_k(phi)ᵀ L_b.
// One half-angle sine and cosine; the full angle's by the double-angle formulas. TaylorOnly: the
// polynomials whatever the angle, the largest |half angle| kept in widest (a caller that finds it
// at or beyond kTaylorHalfAngle takes the general step instead, which then gives the same bits).
template <bool TaylorOnly = false, class Real>
KOKKOS_FORCEINLINE_FUNCTION void rotate_about_body_axis(int k, Real phi, Quat<Real>& q, Vec3<Real>& lb, Real& widest) {
  Real sh, ch;
  const Real x = Real(0.5) * phi;
  if constexpr (TaylorOnly) {
    widest = tmax(widest, tabs(x));
    half_angle_taylor(x, sh, ch);
  } else {
    half_angle_sincos(x, sh, ch);
  }
  const Real c = Real(1) - Real(2) * sh * sh, s = Real(2) * sh * ch;
  Quat<Real> r{ch, 0, 0, 0};
  Vec3<Real> l = lb;
  if (k == 0) { r.x = sh; lb.y = c * l.y + s * l.z; lb.z = -s * l.y + c * l.z; }
  else if (k == 1) { r.y = sh; lb.z = c * l.z + s * l.x; lb.x = -s * l.z + c * l.x; }
  else { r.z = sh; lb.x = c * l.x + s * l.y; lb.y = -s * l.x + c * l.y; }
  q = q * r;
}
// Symmetric splitting of the free rotor (NO_SQUISH): turns about body x, y, z, y, x.
template <bool TaylorOnly, class Real>
KOKKOS_FORCEINLINE_FUNCTION void free_rotor_splitting(Quat<Real>& q, Vec3<Real>& lb, const Real inv_inertia[3], Real h, Real& widest) {
  const Real hh = Real(0.5) * h;
  rotate_about_body_axis<TaylorOnly>(0, hh * lb.x * inv_inertia[0], q, lb, widest);
  rotate_about_body_axis<TaylorOnly>(1, hh * lb.y * inv_inertia[1], q, lb, widest);
  rotate_about_body_axis<TaylorOnly>(2, h * lb.z * inv_inertia[2], q, lb, widest);
  rotate_about_body_axis<TaylorOnly>(1, hh * lb.y * inv_inertia[1], q, lb, widest);
  rotate_about_body_axis<TaylorOnly>(0, hh * lb.x * inv_inertia[0], q, lb, widest);
  q = normalized(q);
}
}  // namespace detail

// Advances orientation q and body-frame angular momentum lb over a torque-free step h.
template <class Real>
KOKKOS_INLINE_FUNCTION void free_rotor_step(Quat<Real>& q, Vec3<Real>& lb, const Real inv_inertia[3], Real h) {
  Real unused = Real(0);
  detail::free_rotor_splitting<false>(q, lb, inv_inertia, h, unused);
}
// The same with the polynomials at any angle (for W particles side by side, branch-free); returns
// the largest |half angle|: below kTaylorHalfAngle, the result is free_rotor_step's to the bit.
template <class Real>
KOKKOS_FORCEINLINE_FUNCTION Real free_rotor_step_taylor(Quat<Real>& q, Vec3<Real>& lb, const Real inv_inertia[3], Real h) {
  Real widest = Real(0);
  detail::free_rotor_splitting<true>(q, lb, inv_inertia, h, widest);
  return widest;
}

}  // namespace tumbler
