// The simulation box: periodic in some directions (minimum image), open in the others.
#pragma once

#include "core/vec3.hpp"

namespace tumbler {

template <class Real>
struct Domain {
  Real lo[3] = {0, 0, 0};
  Real hi[3] = {0, 0, 0};
  bool periodic[3] = {false, false, false};

  KOKKOS_INLINE_FUNCTION Real length(int d) const { return hi[d] - lo[d]; }
  KOKKOS_INLINE_FUNCTION bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }

  // xi − xj under the minimum-image convention.
  KOKKOS_INLINE_FUNCTION Vec3<Real> separation(const Vec3<Real>& xi, const Vec3<Real>& xj) const {
    Vec3<Real> d = xi - xj;
    for (int k = 0; k < 3; ++k) {
      if (periodic[k]) {
        const Real L = hi[k] - lo[k];
        d[k] -= L * kmath::floor(d[k] / L + Real(0.5));
      }
    }
    return d;
  }
  // Maps a position into the box along periodic directions.
  KOKKOS_INLINE_FUNCTION Vec3<Real> wrap(Vec3<Real> x) const {
    for (int k = 0; k < 3; ++k) {
      if (periodic[k]) {
        const Real L = hi[k] - lo[k];
        x[k] -= L * kmath::floor((x[k] - lo[k]) / L);
      }
    }
    return x;
  }
};

// The same domain in another precision (positions are double at either precision).
template <class To, class From>
KOKKOS_INLINE_FUNCTION Domain<To> domain_cast(const Domain<From>& d) {
  Domain<To> out;
  for (int k = 0; k < 3; ++k) out.lo[k] = To(d.lo[k]), out.hi[k] = To(d.hi[k]), out.periodic[k] = d.periodic[k];
  return out;
}

}  // namespace tumbler
