// Wall geometry for particle–wall contact: planes (infinite or finite rectangles) and the
// rotating drum (an inner cylinder closed by two end plates). Each function returns the
// overlap, the unit normal pointing from the wall into the particle, and the contact point.
#pragma once

#include "core/vec3.hpp"

namespace tumbler {

template <class Real>
struct PlaneWall {
  Vec3<Real> point, normal;  // normal points into the particles' side
  Vec3<Real> u, v;           // in-plane axes of a finite plane
  Real half_u = 0, half_v = 0;
  bool finite = false;
  int material = 0;
};

template <class Real>
struct DrumWall {
  Vec3<Real> center, axis;  // centre between the end plates, unit axis
  Real radius = 0, half_length = 0;
  bool end_plates = true;
  int mantle_material = 0, end_material = 0;
};

template <class Real>
struct WallTouch {
  Real overlap = -1;     // > 0 when touching
  Vec3<Real> normal;     // from the wall into the particle
  Vec3<Real> point;      // contact point (on the wall surface)
};

// Sphere of radius r at x against a plane.
template <class Real>
KOKKOS_INLINE_FUNCTION WallTouch<Real> sphere_plane(const Vec3<Real>& x, Real r, const PlaneWall<Real>& w) {
  WallTouch<Real> t;
  const Vec3<Real> d = x - w.point;
  const Real dist = dot(d, w.normal);
  if (w.finite && (tabs(dot(d, w.u)) > w.half_u || tabs(dot(d, w.v)) > w.half_v)) return t;
  // Only the front side pushes: a particle behind the plane (dist < -r) is not in contact.
  if (dist < -r) return t;
  t.overlap = r - dist;
  t.normal = w.normal;
  t.point = x - dist * w.normal;
  return t;
}

// Sphere inside the drum's cylindrical mantle.
template <class Real>
KOKKOS_INLINE_FUNCTION WallTouch<Real> sphere_mantle(const Vec3<Real>& x, Real r, const DrumWall<Real>& d) {
  WallTouch<Real> t;
  const Vec3<Real> rel = x - d.center;
  const Real along = dot(rel, d.axis);
  const Vec3<Real> radial = rel - along * d.axis;
  const Real rho = norm(radial);
  const Real ov = rho + r - d.radius;
  if (ov <= Real(0) || rho <= Real(0)) return t;
  const Vec3<Real> out = radial / rho;
  t.overlap = ov;
  t.normal = -out;
  t.point = d.center + along * d.axis + d.radius * out;
  return t;
}

// End plate k (0: at −L/2, 1: at +L/2), as a plane whose normal points into the drum.
template <class Real>
KOKKOS_INLINE_FUNCTION PlaneWall<Real> drum_end_plate(const DrumWall<Real>& d, int k) {
  PlaneWall<Real> p;
  const Real s = k == 0 ? Real(-1) : Real(1);
  p.point = d.center + (s * d.half_length) * d.axis;
  p.normal = (-s) * d.axis;
  p.material = d.end_material;
  return p;
}

// Velocity of a point of the drum turning at angular velocity omega about its axis.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> drum_velocity(const DrumWall<Real>& d, Real omega, const Vec3<Real>& point) {
  return cross(omega * d.axis, point - d.center);
}

}  // namespace tumbler
