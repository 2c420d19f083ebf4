// Unit quaternion (w, x, y, z) for body->world rotation, usable on host and device.
#pragma once

#include "core/vec3.hpp"

namespace tumbler {

template <class Real>
struct Quat {
  Real w, x, y, z;
  KOKKOS_INLINE_FUNCTION constexpr Quat() : w(1), x(0), y(0), z(0) {}
  KOKKOS_INLINE_FUNCTION constexpr Quat(Real w_, Real x_, Real y_, Real z_) : w(w_), x(x_), y(y_), z(z_) {}
  KOKKOS_INLINE_FUNCTION Vec3<Real> vec() const { return {x, y, z}; }
};

template <class R> KOKKOS_FORCEINLINE_FUNCTION Quat<R> operator*(const Quat<R>& a, const Quat<R>& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
template <class R> KOKKOS_FORCEINLINE_FUNCTION Quat<R> conj(const Quat<R>& q) { return {q.w, -q.x, -q.y, -q.z}; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION R norm(const Quat<R>& q) { return kmath::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z); }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Quat<R> normalized(const Quat<R>& q) {
  const R s = R(1) / norm(q);
  return {q.w * s, q.x * s, q.y * s, q.z * s};
}

// v_world = q v_body q*
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> rotate(const Quat<R>& q, const Vec3<R>& v) {
  const Vec3<R> u = q.vec();
  const Vec3<R> t = R(2) * cross(u, v);
  return v + q.w * t + cross(u, t);
}
// v_body = q* v_world q
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> rotate_inv(const Quat<R>& q, const Vec3<R>& v) { return rotate(conj(q), v); }

// Rotation of angle |phi| about phi/|phi| (exact exponential map).
template <class R> KOKKOS_FORCEINLINE_FUNCTION Quat<R> quat_from_rotvec(const Vec3<R>& phi) {
  const R a = norm(phi);
  if (a < R(1e-12)) return normalized(Quat<R>{R(1), R(0.5) * phi.x, R(0.5) * phi.y, R(0.5) * phi.z});
  const R s = kmath::sin(R(0.5) * a) / a;
  return {kmath::cos(R(0.5) * a), s * phi.x, s * phi.y, s * phi.z};
}
template <class R> KOKKOS_FORCEINLINE_FUNCTION Quat<R> quat_axis_angle(const Vec3<R>& axis, R angle) {
  return quat_from_rotvec(normalized(axis) * angle);
}

template <class R, class View>
KOKKOS_FORCEINLINE_FUNCTION Quat<R> load4(const View& v, int i) { return {R(v(i, 0)), R(v(i, 1)), R(v(i, 2)), R(v(i, 3))}; }
template <class R, class View>
KOKKOS_FORCEINLINE_FUNCTION void store4(const View& v, int i, const Quat<R>& q) { v(i, 0) = q.w; v(i, 1) = q.x; v(i, 2) = q.y; v(i, 3) = q.z; }

}  // namespace tumbler
