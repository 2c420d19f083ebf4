// Fixed-size 3x3 and 4x4 helpers for the superquadric geometry and contact solver: no allocation,
// unrolled loops of constant trip count, usable inside kernels.
#pragma once

#include "core/quat.hpp"

namespace tumbler::detail {

// Symmetric 3x3 matrix (Hessians).
template <class Real>
struct Sym3 {
  Real xx, yy, zz, xy, xz, yz;
  KOKKOS_FORCEINLINE_FUNCTION constexpr Sym3() : xx(0), yy(0), zz(0), xy(0), xz(0), yz(0) {}
  KOKKOS_FORCEINLINE_FUNCTION constexpr Sym3(Real xx_, Real yy_, Real zz_, Real xy_, Real xz_, Real yz_)
      : xx(xx_), yy(yy_), zz(zz_), xy(xy_), xz(xz_), yz(yz_) {}
  KOKKOS_FORCEINLINE_FUNCTION Real operator()(int i, int j) const {
    if (i == j) return i == 0 ? xx : (i == 1 ? yy : zz);
    const int k = i + j;  // 1: xy, 2: xz, 3: yz
    return k == 1 ? xy : (k == 2 ? xz : yz);
  }
};

template <class R>
KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator*(const Sym3<R>& m, const Vec3<R>& v) {
  return {m.xx * v.x + m.xy * v.y + m.xz * v.z, m.xy * v.x + m.yy * v.y + m.yz * v.z,
          m.xz * v.x + m.yz * v.y + m.zz * v.z};
}
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Sym3<R> operator+(const Sym3<R>& a, const Sym3<R>& b) {
  return {a.xx + b.xx, a.yy + b.yy, a.zz + b.zz, a.xy + b.xy, a.xz + b.xz, a.yz + b.yz};
}
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Sym3<R> operator*(R s, const Sym3<R>& a) {
  return {s * a.xx, s * a.yy, s * a.zz, s * a.xy, s * a.xz, s * a.yz};
}
// a + s * g g^T
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Sym3<R> add_outer(const Sym3<R>& a, R s, const Vec3<R>& g) {
  return {a.xx + s * g.x * g.x, a.yy + s * g.y * g.y, a.zz + s * g.z * g.z,
          a.xy + s * g.x * g.y, a.xz + s * g.x * g.z, a.yz + s * g.y * g.z};
}

// Rotation matrix, stored by rows.
template <class Real>
struct Mat3 {
  Vec3<Real> r0, r1, r2;
};

// Matrix of v_world = rotate(q, v_body) for a unit quaternion.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Mat3<R> rotation_matrix(const Quat<R>& q) {
  const R w = q.w, x = q.x, y = q.y, z = q.z;
  return {{R(1) - R(2) * (y * y + z * z), R(2) * (x * y - w * z), R(2) * (x * z + w * y)},
          {R(2) * (x * y + w * z), R(1) - R(2) * (x * x + z * z), R(2) * (y * z - w * x)},
          {R(2) * (x * z - w * y), R(2) * (y * z + w * x), R(1) - R(2) * (x * x + y * y)}};
}
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Vec3<R> operator*(const Mat3<R>& m, const Vec3<R>& v) {
  return {dot(m.r0, v), dot(m.r1, v), dot(m.r2, v)};
}
// m^T v
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Vec3<R> mul_transpose(const Mat3<R>& m, const Vec3<R>& v) {
  return m.r0 * v.x + m.r1 * v.y + m.r2 * v.z;
}
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Vec3<R> column(const Mat3<R>& m, int j) {
  return {m.r0[j], m.r1[j], m.r2[j]};
}
// m h m^T (a Hessian taken from body to world coordinates).
template <class R>
KOKKOS_FORCEINLINE_FUNCTION Sym3<R> congruence(const Mat3<R>& m, const Sym3<R>& h) {
  const Vec3<R> a = h * m.r0, b = h * m.r1, c = h * m.r2;
  return {dot(m.r0, a), dot(m.r1, b), dot(m.r2, c), dot(m.r0, b), dot(m.r0, c), dot(m.r1, c)};
}

// Solves the 4x4 system a x = b in place by Gaussian elimination with partial pivoting.
// Returns false for a (numerically) singular matrix.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION bool solve4(R a[4][4], R b[4]) {
  for (int k = 0; k < 4; ++k) {
    int p = k;
    R best = tabs(a[k][k]);
    for (int i = k + 1; i < 4; ++i) {
      if (tabs(a[i][k]) > best) {
        best = tabs(a[i][k]);
        p = i;
      }
    }
    if (!(best > R(0))) return false;
    if (p != k) {
      for (int j = 0; j < 4; ++j) {
        const R t = a[k][j];
        a[k][j] = a[p][j];
        a[p][j] = t;
      }
      const R t = b[k];
      b[k] = b[p];
      b[p] = t;
    }
    const R inv = R(1) / a[k][k];
    for (int i = k + 1; i < 4; ++i) {
      const R m = a[i][k] * inv;
      for (int j = k + 1; j < 4; ++j) a[i][j] -= m * a[k][j];
      b[i] -= m * b[k];
    }
  }
  for (int k = 3; k >= 0; --k) {
    R s = b[k];
    for (int j = k + 1; j < 4; ++j) s -= a[k][j] * b[j];
    b[k] = s / a[k][k];
  }
  return true;
}

// Inverse of a symmetric 3x3 matrix by its adjugate (one division); false if it is singular.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION bool inverse_sym3(const Sym3<R>& m, Sym3<R>& inv) {
  const R c00 = m.yy * m.zz - m.yz * m.yz, c11 = m.xx * m.zz - m.xz * m.xz, c22 = m.xx * m.yy - m.xy * m.xy;
  const R c01 = m.xz * m.yz - m.xy * m.zz, c02 = m.xy * m.yz - m.xz * m.yy, c12 = m.xy * m.xz - m.xx * m.yz;
  const R det = m.xx * c00 + m.xy * c01 + m.xz * c02;
  if (!(det != R(0))) return false;
  const R s = R(1) / det;
  inv = Sym3<R>(s * c00, s * c11, s * c22, s * c01, s * c02, s * c12);
  return true;
}

}  // namespace tumbler::detail
