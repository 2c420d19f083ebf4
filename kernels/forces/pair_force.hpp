// What a pair (or wall) evaluation returns, and the contact statistics reduced over a step.
#pragma once

#include <Kokkos_Core.hpp>

#include "core/vec3.hpp"

namespace tumbler {

template <class Real>
struct PairForce {
  Vec3<Real> force_i;   // force on i (the partner gets −force_i)
  Vec3<Real> torque_i;  // torque on i
  Vec3<Real> torque_j;  // torque on j
  Real overlap_ratio;   // overlap / smaller bounding radius (for the guard), 0 if apart
  bool touching;
  int newton_iterations = 0;  // superquadric narrow phase (0 for spheres)
  int newton_flags = 0;       // bit 0: the narrow-phase solve ran (iterated or converged; not a bounding-volume reject), bit 1: fallback ran, bit 2: unconverged (no force), bit 3: carried (no solve)
};

// Statistics of one force evaluation, reduced over pairs and walls.
template <class Real>
struct ContactStats {
  int contacts = 0;
  Real max_overlap_ratio = 0;
  int worst_pair_first = -1;  // index of the particle with the largest overlap ratio
  // Superquadric narrow phase: solves, Newton iterations, fallbacks, unconverged (no force), and
  // touching pairs whose last solve was carried forward instead (contact reuse).
  long long newton[5] = {0, 0, 0, 0, 0};
  // Pairs that needed a slot of a full contact pool (contact_history.hpp): the run rebuilds with
  // a larger pool at the next step.
  int pool_overflow = 0;
  KOKKOS_INLINE_FUNCTION void count(const PairForce<Real>& r) {
    if (r.newton_flags & 1) { newton[0] += 1; newton[1] += r.newton_iterations; }
    if (r.newton_flags & 2) newton[2] += 1;
    if (r.newton_flags & 4) newton[3] += 1;
    if (r.newton_flags & 8) newton[4] += 1;
  }
  // One touching pair seen from particle i.
  KOKKOS_INLINE_FUNCTION void add_contact(const PairForce<Real>& r, int i) {
    contacts += 1;
    if (r.overlap_ratio > max_overlap_ratio) { max_overlap_ratio = r.overlap_ratio; worst_pair_first = i; }
  }
  // One combine for both forms Kokkos reduces with (plain, and volatile in Kokkos 3.4).
  template <class A, class B>
  KOKKOS_INLINE_FUNCTION static void merge(A& a, const B& o) {
    for (int k = 0; k < 5; ++k) a.newton[k] += o.newton[k];
    a.contacts += o.contacts;
    a.pool_overflow += o.pool_overflow;
    if (o.max_overlap_ratio > a.max_overlap_ratio) { a.max_overlap_ratio = o.max_overlap_ratio; a.worst_pair_first = o.worst_pair_first; }
  }
  KOKKOS_INLINE_FUNCTION ContactStats& operator+=(const ContactStats& o) { merge(*this, o); return *this; }
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile ContactStats& o) volatile { merge(*this, o); }
};

}  // namespace tumbler

namespace Kokkos {
template <class Real>
struct reduction_identity<tumbler::ContactStats<Real>> {
  KOKKOS_FORCEINLINE_FUNCTION static tumbler::ContactStats<Real> sum() { return {}; }
};
}  // namespace Kokkos
