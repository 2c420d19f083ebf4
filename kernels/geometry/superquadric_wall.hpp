// Wall contact of a superquadric: the deepest point against a plane (a drum's end plate, a mesh
// triangle's face) and inside a drum's mantle, as SqContactResult (conventions of
// kernels/geometry/superquadric_contact.hpp), and as the WallTouch every wall force takes
// (kernels/forces/wall_forces.hpp).
#pragma once

#include "core/quat.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "kernels/geometry/walls.hpp"
#include "kernels/physics/contact_params.hpp"

namespace tumbler {

// Superquadric A against a plane through plane_point with unit normal plane_normal pointing into the
// half-space where the particle lives. Deepest point: the support point in -normal (closed form).
// normal: the plane's (from the wall to the particle); radius_b = kFlatRadius.
template <class Real>
KOKKOS_INLINE_FUNCTION SqContactResult<Real> superquadric_plane_contact(const SuperquadricShape<Real>& sa,
                                                                        const Vec3<Real>& xa, const Quat<Real>& qa,
                                                                        const Vec3<Real>& plane_point,
                                                                        const Vec3<Real>& plane_normal) {
  SqContactResult<Real> out;
  const Real height = dot(xa - plane_point, plane_normal);
  if (height >= bounding_radius(sa)) return out;
  const SupportEval<Real> sp = support(sa, rotate_inv(qa, -plane_normal));
  out.overlap = sp.h - height;
  out.contact = out.overlap > Real(0);
  out.normal = plane_normal;
  const Vec3<Real> deep = xa + rotate(qa, sp.point);
  out.point = deep + (Real(0.5) * out.overlap) * plane_normal;
  out.converged = true;
  if (out.contact) {
    out.radius_a = contact_curvature_radius(sa, mean_curvature_radius(sa, sp.point));
    out.radius_b = kFlatRadius<Real>;
  }
  return out;
}

// Superquadric A inside a drum (cylinder of radius drum_radius, axis through axis_point along unit
// axis). The deepest point maximises the distance from the axis: the support point in the radial
// direction, which itself depends on the point, so iterate e <- radial direction of support(e)
// (fixed point: the normal at the deepest point is radial; the error shrinks by about
// particle size / drum radius per iteration, and the overlap error is second order in it).
// normal: inward radial (from the wall to the particle); radius_b = -drum_radius (concave, the
// circumferential curvature: 1/R* = 1/R_a + 1/R_b).
template <class Real>
KOKKOS_INLINE_FUNCTION SqContactResult<Real> superquadric_drum_contact(const SuperquadricShape<Real>& sa,
                                                                       const Vec3<Real>& xa, const Quat<Real>& qa,
                                                                       const Vec3<Real>& axis_point,
                                                                       const Vec3<Real>& axis, Real drum_radius,
                                                                       int iterations = 3, const Real* centre_excess = nullptr) {
  SqContactResult<Real> out;
  const Vec3<Real> rel = xa - axis_point;
  Vec3<Real> rad = rel - dot(rel, axis) * axis;
  const Vec3<Real> rad_c = rad;
  const Real rho_c = norm(rad);
  if (rho_c + bounding_radius(sa) <= drum_radius) return out;
  Vec3<Real> e;
  if (rho_c > Real(0)) {
    e = rad / rho_c;
  } else {  // centre on the axis: any radial direction
    const Vec3<Real> t = tabs(axis.x) < Real(0.9) ? Vec3<Real>{1, 0, 0} : Vec3<Real>{0, 1, 0};
    e = normalized(cross(axis, t));
  }
  SupportEval<Real> sp;
  Vec3<Real> deep;
  Real rho = Real(0);
  for (int k = 0; k <= iterations; ++k) {
    sp = support(sa, rotate_inv(qa, e));
    deep = xa + rotate(qa, sp.point);
    const Vec3<Real> rd = deep - axis_point;
    rad = rd - dot(rd, axis) * axis;
    rho = norm(rad);
    if (!(rho > Real(0))) break;
    e = rad / rho;
  }
  out.iterations = iterations;
  out.converged = true;
  // rho - R = (rho_c - R) + (rho^2 - rho_c^2) / (rho + rho_c): the second term is formed from the
  // deepest point's offset from the centre (small numbers, precise in float); the first, a
  // difference of two lengths near R, comes from the caller where it has it in double
  // (centre_excess), which keeps a float run's mantle gap exact to the rounding of the gap.
  const Vec3<Real> dp = deep - xa;
  const Vec3<Real> dp_r = dp - dot(dp, axis) * axis;
  const Real excess = centre_excess ? *centre_excess : rho_c - drum_radius;
  const Real sum = rho + rho_c;
  out.overlap = sum > Real(0) ? excess + (Real(2) * dot(rad_c, dp_r) + norm2(dp_r)) / sum : rho - drum_radius;
  out.contact = out.overlap > Real(0);
  out.normal = -e;
  out.point = deep - (Real(0.5) * out.overlap) * e;
  if (out.contact) {
    out.radius_a = contact_curvature_radius(sa, mean_curvature_radius(sa, sp.point));
    out.radius_b = -drum_radius;
  }
  return out;
}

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
