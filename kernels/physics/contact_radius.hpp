// Curvature radius of a superquadric at a contact, as used for Hertz's R* and for the rolling
// lever arm (docs/physics.md, "Contact radius of flat faces"). Stateless, host and device.
//
// The mean curvature radius 1/H of a blocky superquadric grows without bound towards the middle of
// a face (H ~ |x|^(n-2): metres at n = 8, kFlatRadius at the centre). Used raw it makes the normal
// stiffness and the contact time depend on where on the face the deepest point happens to lie, by
// orders of magnitude between one step and the next, and it makes the rolling torque mu_r R* |F_n|
// of a cube resting on a face that of a body metres in size. The radius is therefore capped at
//     R_cap = (largest semi-axis)^2 / (smallest semi-axis),
// the largest curvature radius of the ellipsoid with the same semi-axes (at the pole of its
// shortest axis both principal radii are at most a_max^2 / c_min). So every ellipsoid (n1 = n2 = 2)
// keeps exact Hertz contact, and a face of a box-like shape is as stiff as the flattest point of the
// matching ellipsoid: for a cube of half-width a, R_cap = a, the radius tumbler check uses for the
// Hertz time, so that time bounds every contact's. LIGGGHTS limits R* in the same spirit
// (curvatureLimitFactor times the R* of volume-equivalent spheres; Podlozhnyuk, Pirker & Kloss,
// Comp. Part. Mech. 4, 2017); tying the cap to the semi-axes instead leaves ellipsoids untouched.
#pragma once

#include "shapes/superquadric.hpp"

namespace tumbler {

template <class Real>
KOKKOS_INLINE_FUNCTION Real curvature_radius_cap(const SuperquadricShape<Real>& s) {
  const Real big = tmax(s.a, tmax(s.b, s.c));
  const Real small = tmin(s.a, tmin(s.b, s.c));
  return big * big / small;
}

// The curvature radius reported for Hertz's R* (and so for the rolling lever arm, which is R*):
// the mean curvature radius at the contact point, at most curvature_radius_cap.
template <class Real>
KOKKOS_INLINE_FUNCTION Real contact_curvature_radius(const SuperquadricShape<Real>& s, Real mean_radius) {
  return tmin(mean_radius, curvature_radius_cap(s));
}

}  // namespace tumbler
