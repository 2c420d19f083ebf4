// Small 3-vector usable on host and device.
#pragma once

#include "core/kokkos_compat.hpp"

namespace tumbler {

template <class Real>
struct Vec3 {
  Real x, y, z;

  KOKKOS_INLINE_FUNCTION constexpr Vec3() : x(0), y(0), z(0) {}
  KOKKOS_INLINE_FUNCTION constexpr Vec3(Real x_, Real y_, Real z_) : x(x_), y(y_), z(z_) {}
  template <class Other>
  KOKKOS_INLINE_FUNCTION explicit constexpr Vec3(const Vec3<Other>& o) : x(Real(o.x)), y(Real(o.y)), z(Real(o.z)) {}

  KOKKOS_INLINE_FUNCTION Real& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  KOKKOS_INLINE_FUNCTION Real operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }

  KOKKOS_INLINE_FUNCTION Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  KOKKOS_INLINE_FUNCTION Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  KOKKOS_INLINE_FUNCTION Vec3& operator*=(Real s) { x *= s; y *= s; z *= s; return *this; }
};

template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator+(const Vec3<R>& a, const Vec3<R>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator-(const Vec3<R>& a, const Vec3<R>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator-(const Vec3<R>& a) { return {-a.x, -a.y, -a.z}; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator*(R s, const Vec3<R>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator*(const Vec3<R>& a, R s) { return {s * a.x, s * a.y, s * a.z}; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator/(const Vec3<R>& a, R s) { const R inv = R(1) / s; return {inv * a.x, inv * a.y, inv * a.z}; }

template <class R> KOKKOS_FORCEINLINE_FUNCTION R dot(const Vec3<R>& a, const Vec3<R>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> cross(const Vec3<R>& a, const Vec3<R>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class R> KOKKOS_FORCEINLINE_FUNCTION R norm2(const Vec3<R>& a) { return dot(a, a); }
template <class R> KOKKOS_FORCEINLINE_FUNCTION R norm(const Vec3<R>& a) { return kmath::sqrt(dot(a, a)); }
// Componentwise product.
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> hadamard(const Vec3<R>& a, const Vec3<R>& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
// Unit vector; returns zero for a zero vector (callers that can meet one check the norm first).
template <class R> KOKKOS_FORCEINLINE_FUNCTION Vec3<R> normalized(const Vec3<R>& a) {
  const R n = norm(a);
  return n > R(0) ? a / n : Vec3<R>{};
}

// Load/store helpers for rank-2 Views shaped (N,3).
template <class R, class View>
KOKKOS_FORCEINLINE_FUNCTION Vec3<R> load3(const View& v, int i) { return {R(v(i, 0)), R(v(i, 1)), R(v(i, 2))}; }
template <class R, class View>
KOKKOS_FORCEINLINE_FUNCTION void store3(const View& v, int i, const Vec3<R>& a) { v(i, 0) = a.x; v(i, 1) = a.y; v(i, 2) = a.z; }

}  // namespace tumbler
