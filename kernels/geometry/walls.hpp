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
  Real off_u = 0, off_v = 0;  // in-plane coordinates of `point` from the rectangle's centre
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
  if (w.finite && (tabs(dot(d, w.u) + w.off_u) > w.half_u || tabs(dot(d, w.v) + w.off_v) > w.half_v)) return t;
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

// Walls seen from a particle at x: the geometry relative to x, computed in the position precision
// P (double) and then rounded to the kernel's Real, so that a float run measures gaps to the
// rounding of the gap itself, not of the absolute coordinates (a 1.6 m drum's end plate would
// otherwise be placed to 1e-7 m). The particle then sits at the origin of the contact functions.
// A plane: its point moved to the foot of the perpendicular from x (the in-plane offset kept for
// the rectangle test).
template <class Real, class P>
KOKKOS_INLINE_FUNCTION PlaneWall<Real> plane_seen_from(const PlaneWall<P>& w, const Vec3<P>& x) {
  PlaneWall<Real> out;
  const P dist = dot(x - w.point, w.normal);
  const Vec3<P> foot = x - dist * w.normal;
  out.point = Vec3<Real>(foot - x);
  out.normal = Vec3<Real>(w.normal);
  out.u = Vec3<Real>(w.u);
  out.v = Vec3<Real>(w.v);
  out.half_u = Real(w.half_u);
  out.half_v = Real(w.half_v);
  out.off_u = Real(dot(foot - w.point, w.u) + P(w.off_u));
  out.off_v = Real(dot(foot - w.point, w.v) + P(w.off_v));
  out.finite = w.finite;
  out.material = w.material;
  return out;
}
// The drum: its centre moved along the axis to the point nearest x. The mantle functions and
// drum_velocity use only the axis line; the end plates come from end_plate_seen_from.
template <class Real, class P>
KOKKOS_INLINE_FUNCTION DrumWall<Real> drum_seen_from(const DrumWall<P>& d, const Vec3<P>& x) {
  DrumWall<Real> out;
  const Vec3<P> near = d.center + dot(x - d.center, d.axis) * d.axis;
  out.center = Vec3<Real>(near - x);
  out.axis = Vec3<Real>(d.axis);
  out.radius = Real(d.radius);
  out.half_length = Real(d.half_length);
  out.end_plates = d.end_plates;
  out.mantle_material = d.mantle_material;
  out.end_material = d.end_material;
  return out;
}
template <class Real, class P>
KOKKOS_INLINE_FUNCTION PlaneWall<Real> end_plate_seen_from(const DrumWall<P>& d, int k, const Vec3<P>& x) {
  return plane_seen_from<Real>(drum_end_plate(d, k), x);
}

// A touch computed in the position precision, seen from the particle at x (its point relative to x).
// The sphere on the mantle is computed this way: the mantle's gap is a difference of two lengths of
// the drum's radius, which float would round to ulp(R) / 2 (4e-9 m for R = 0.1 m).
template <class Real, class P>
KOKKOS_INLINE_FUNCTION WallTouch<Real> touch_seen_from(const WallTouch<P>& t, const Vec3<P>& x) {
  WallTouch<Real> out;
  out.overlap = Real(t.overlap);
  out.normal = Vec3<Real>(t.normal);
  out.point = Vec3<Real>(t.point - x);
  return out;
}

// Velocity of a point of the drum turning at angular velocity omega about its axis.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> drum_velocity(const DrumWall<Real>& d, Real omega, const Vec3<Real>& point) {
  return cross(omega * d.axis, point - d.center);
}

}  // namespace tumbler
