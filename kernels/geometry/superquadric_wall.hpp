// Wall contact of a superquadric (kernels/geometry/superquadric_contact.hpp) as a WallTouch, the
// form every wall force takes (kernels/forces/wall_forces.hpp): planes (and a drum's end plates,
// and a mesh triangle's face) and the drum's mantle.
#pragma once

#include "core/quat.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "kernels/geometry/walls.hpp"
#include "kernels/physics/contact_params.hpp"

namespace tumbler {

// Wall contact of a superquadric as a WallTouch (point on the wall surface) and its R* (the capped
// curvature radius at the contact, or with the "bounding" rule that of the bounding sphere, as for pairs).
template <class Real>
KOKKOS_INLINE_FUNCTION WallTouch<Real> superquadric_plane_touch(const SpeciesParams<Real>& s, const Vec3<Real>& x,
                                                                const Quat<Real>& q, const PlaneWall<Real>& w, Real& r_eff,
                                                                bool bounding_rule = false) {
  WallTouch<Real> t;
  const SqContactResult<Real> c = superquadric_plane_contact(shape_of(s), x, q, w.point, w.normal);
  if (!c.contact) return t;
  // c.point is midway between the particle's deepest point and the wall: the wall's surface lies
  // half an overlap further along the normal (as sphere_plane's point does).
  const Vec3<Real> on_wall = c.point + (Real(0.5) * c.overlap) * c.normal;
  if (w.finite) {
    const Vec3<Real> d = on_wall - w.point;
    if (tabs(dot(d, w.u) + w.off_u) > w.half_u || tabs(dot(d, w.v) + w.off_v) > w.half_v) return t;
  }
  t.overlap = c.overlap;
  t.normal = c.normal;
  t.point = on_wall;
  r_eff = bounding_rule ? s.radius : c.radius_a;
  return t;
}

template <class Real>
KOKKOS_INLINE_FUNCTION WallTouch<Real> superquadric_mantle_touch(const SpeciesParams<Real>& s, const Vec3<Real>& x,
                                                                 const Quat<Real>& q, const DrumWall<Real>& d, Real& r_eff,
                                                                 bool bounding_rule = false, const Real* centre_excess = nullptr) {
  WallTouch<Real> t;
  const SqContactResult<Real> c = superquadric_drum_contact(shape_of(s), x, q, d.center, d.axis, d.radius, 3, centre_excess);
  if (!c.contact) return t;
  t.overlap = c.overlap;
  t.normal = c.normal;
  t.point = c.point + (Real(0.5) * c.overlap) * c.normal;  // on the mantle (c.point is midway)
  // The bounding rule against the concave mantle: the bounding sphere inside the cylinder.
  r_eff = bounding_rule ? s.radius * d.radius / (d.radius - s.radius) : c.radius_a;
  return t;
}

}  // namespace tumbler
