// Statistics of one step's particle pass (walls and the closing half-kick), reduced on the
// device and read by the host once per step with the pair statistics.
#pragma once

#include <Kokkos_Core.hpp>

namespace tumbler {
namespace detail {

// Per-particle results of the walls-and-kick pass: wall contacts and what the stability guard
// reads (non-finite velocities, the fastest particle, the deepest wall overlap).
template <class Real>
struct KickStats {
  int wall_contacts = 0, nonfinite = 0;
  int first_nonfinite = -1, fastest = -1, worst_wall = -1;  // particle indices
  Real speed2 = 0, wall_ratio = 0;
  // Largest squared displacement from the build positions that the next step's drift will reach
  // (the rebuild test, made one step ahead so that no step waits for it).
  Real disp2 = 0;
  KOKKOS_INLINE_FUNCTION void wall(Real ratio, int i) {
    wall_contacts += 1;
    if (ratio > wall_ratio) { wall_ratio = ratio; worst_wall = i; }
  }
  // One combine for both forms Kokkos reduces with (plain, and volatile in Kokkos 3.4).
  template <class A, class B>
  KOKKOS_INLINE_FUNCTION static void merge(A& a, const B& o) {
    a.wall_contacts += o.wall_contacts;
    a.nonfinite += o.nonfinite;
    if (o.first_nonfinite >= 0 && (a.first_nonfinite < 0 || o.first_nonfinite < a.first_nonfinite)) a.first_nonfinite = o.first_nonfinite;
    if (o.speed2 > a.speed2) { a.speed2 = o.speed2; a.fastest = o.fastest; }
    if (o.wall_ratio > a.wall_ratio) { a.wall_ratio = o.wall_ratio; a.worst_wall = o.worst_wall; }
    if (o.disp2 > a.disp2) a.disp2 = o.disp2;
  }
  KOKKOS_INLINE_FUNCTION KickStats& operator+=(const KickStats& o) { merge(*this, o); return *this; }
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile KickStats& o) volatile { merge(*this, o); }
};
}  // namespace detail
}  // namespace tumbler

namespace Kokkos {
template <class Real>
struct reduction_identity<tumbler::detail::KickStats<Real>> {
  KOKKOS_FORCEINLINE_FUNCTION static tumbler::detail::KickStats<Real> sum() { return {}; }
};
}  // namespace Kokkos
