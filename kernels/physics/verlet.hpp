// Velocity Verlet for translation and the half-kicks of rotation, as stateless functions of one
// particle's values. The step is
//   open:  v += dt/2 f/m,  x += dt v,  L += dt/2 torque, then the free-rotor (NO_SQUISH) turn
//          of an aspherical body over dt (kernels/physics/rigid_rotation.hpp);
//   close: v += dt/2 f/m,  L += dt/2 torque   (with this step's forces).
// A sphere's inertia is isotropic: omega += dt/2 torque / I. An aspherical body kicks its
// angular momentum L = R I R^T omega and turns it back to omega with its current orientation.
#pragma once

#include "core/particles.hpp"
#include "core/quat.hpp"
#include "core/vec3.hpp"
#include "kernels/physics/contact_params.hpp"
#include "kernels/physics/rigid_rotation.hpp"

namespace tumbler {

// The translational half-kick, shared by both halves and by the rebuild test that predicts the
// next drift, so all three give the same numbers.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> half_kicked(const Vec3<Real>& v, const Vec3<Real>& f, Real inv_mass, Real half) {
  return v + (half * inv_mass) * f;
}

// The drift in double (Position) at either precision: x + dt v with a float x would move a particle
// by whole float ulps (not at all while |v| dt < ulp(|x|) / 2).
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Position> drift_position(const Vec3<Position>& x, const Vec3<Real>& v, const Vec3<Real>& f, Real inv_mass,
                                                     Real dt, Real half) {
  return x + Vec3<Position>(dt * half_kicked(v, f, inv_mass, half));
}

// An aspherical body's angular momentum in its body frame after a half-kick by torque t
// (world frame): L = R I R^T omega + dt/2 t, then R^T L.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> kicked_body_momentum(const Real inertia[3], const Quat<Real>& q, const Vec3<Real>& w, const Vec3<Real>& t,
                                                       Real half) {
  const Vec3<Real> wb = rotate_inv(q, w);
  const Vec3<Real> L = rotate(q, Vec3<Real>{inertia[0] * wb.x, inertia[1] * wb.y, inertia[2] * wb.z}) + half * t;
  return rotate_inv(q, L);
}
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> kicked_body_momentum(const SpeciesParams<Real>& s, const Quat<Real>& q, const Vec3<Real>& w,
                                                       const Vec3<Real>& t, Real half) {
  return kicked_body_momentum(s.inertia, q, w, t, half);
}

// World-frame angular velocity of body-frame angular momentum lb at orientation q.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> world_omega(const Real inv_inertia[3], const Quat<Real>& q, const Vec3<Real>& lb) {
  return rotate(q, Vec3<Real>{inv_inertia[0] * lb.x, inv_inertia[1] * lb.y, inv_inertia[2] * lb.z});
}
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> world_omega(const SpeciesParams<Real>& s, const Quat<Real>& q, const Vec3<Real>& lb) {
  return world_omega(s.inv_inertia, q, lb);
}

// A sphere's rotational half-kick (isotropic inertia).
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> sphere_spin_kicked(const SpeciesParams<Real>& s, const Vec3<Real>& w, const Vec3<Real>& t, Real half) {
  return w + (half * s.inv_inertia[0]) * t;
}

// Opening half of the rotation of an aspherical body: the half-kick of L, then the free-rotor
// turn over dt; updates q and returns the new world-frame omega.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> open_rotation(const SpeciesParams<Real>& s, Quat<Real>& q, const Vec3<Real>& w, const Vec3<Real>& t,
                                                Real dt, Real half) {
  Vec3<Real> lb = kicked_body_momentum(s, q, w, t, half);
  free_rotor_step(q, lb, s.inv_inertia, dt);
  return world_omega(s, q, lb);
}

// Closing half of the rotation of an aspherical body (orientation unchanged).
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> close_rotation(const SpeciesParams<Real>& s, const Quat<Real>& q, const Vec3<Real>& w, const Vec3<Real>& t,
                                                 Real half) {
  return world_omega(s, q, kicked_body_momentum(s, q, w, t, half));
}

}  // namespace tumbler
