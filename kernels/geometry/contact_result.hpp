// Options, warm start and result of the superquadric narrow phase: the general solver
// (kernels/geometry/superquadric_contact.hpp) and its ellipsoid path (kernels/geometry/ellipsoid_pair.hpp).
#pragma once

#include "shapes/superquadric.hpp"

namespace tumbler {

template <class Real>
struct SqContactOptions {
  // Newton stops when |grad G_A + lambda grad G_B| <= tolerance |grad G_A| (the normals of the
  // two scaled surfaces agree to ~tolerance radians) and |G_A - G_B| <= tolerance (the scaled
  // surfaces meet to ~tolerance x size); the surface points are found to the same tolerance.
  Real tolerance = sizeof(Real) == 8 ? Real(1e-8) : Real(2e-5);
  // Newton iterations of the first attempt (warm or cold start).
  int max_iterations = 16;
  // Iterations of the fallback (damped restart from the centre line), a separate fixed budget so
  // that a small max_iterations still ends in a usable answer.
  int fallback_iterations = 40;
  // Oriented-bounding-box separating-axis test before Newton (15 axes; cheap, rejects most
  // non-touching pairs whose bounding spheres overlap).
  bool use_obb = true;
  // Contact reuse (kernels/forces/superquadric_pair.hpp): a touching pair whose pose relative to
  // its owner has moved by at most reuse_bound x its smaller semi-axis since its last solve, and
  // within reuse_max_steps steps of it, carries that solve forward to first order instead of
  // solving again. 0: solve every step.
  Real reuse_bound = 0;
  int reuse_max_steps = 16;
};

// Previous step's solution, stored per pair by the caller: the midway point in A's body frame and
// the same point in B's body frame (each moves with its body; the next start is the average of the
// two transported points, which follows the relative motion to first order), and the multiplier.
// lambda <= 0 means "none" (cold start). 7 reals per pair.
template <class Real>
struct SqWarmStart {
  Vec3<Real> point_a{};
  Vec3<Real> point_b{};
  Real lambda = Real(0);
};

template <class Real>
struct SqContactResult {
  bool contact = false;
  Real overlap = Real(0);   // [m]; negative: gap along the normal (when the solver ran)
  Vec3<Real> normal{};      // unit, from B to A
  Vec3<Real> point{};       // contact point, world frame
  Real radius_a = Real(0);  // curvature radius of A at its contact point (for Hertz R*)
  Real radius_b = Real(0);  // same for B; kFlatRadius for a plane, -R for the inside of a drum
  Real scale = Real(0);     // common scaling factor t at the midway point (t < 1: overlap)
  int iterations = 0;       // Newton iterations, all attempts together
  bool converged = false;   // met the tolerance
  bool fallback = false;    // the first attempt failed and the fallback path ran (count it)
  SqWarmStart<Real> warm{};  // store for the next step
};

namespace detail {

template <class R>
KOKKOS_INLINE_FUNCTION bool finite(R v) {
  return (v - v) == R(0);  // false for NaN and +-inf
}

template <class R>
KOKKOS_INLINE_FUNCTION R min_semi_axis(const SuperquadricShape<R>& s) {
  return tmin(s.a, tmin(s.b, s.c));
}

// The warm start of a midway point x (A's frame; B's centre cb and orientation mb there) with
// multiplier mu.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION SqWarmStart<R> midway_warm_start(const Vec3<R>& x, const Mat3<R>& mb, const Vec3<R>& cb, R mu) {
  return {x, mul_transpose(mb, x - cb), mu};
}

// The contact of a solved pair from its midway point x and common normal n (B to A), both in A's
// frame, and the distances s_a, s_b from x to each surface along -n and n: overlap, contact flag,
// world normal and world contact point (the midpoint of the surface points). Returns the surface
// points pa, pb in A's frame, for the curvature radii.
template <class R>
KOKKOS_FORCEINLINE_FUNCTION void set_surface_contact(SqContactResult<R>& out, const Vec3<R>& xa, const Quat<R>& qa,
                                                     const Vec3<R>& x, const Vec3<R>& n, R s_a, R s_b, Vec3<R>& pa,
                                                     Vec3<R>& pb) {
  out.overlap = s_a + s_b;
  out.contact = out.overlap > R(0);
  out.normal = rotate(qa, n);
  pa = x - s_a * n;
  pb = x + s_b * n;
  out.point = xa + rotate(qa, R(0.5) * (pa + pb));
}

}  // namespace detail
}  // namespace tumbler
