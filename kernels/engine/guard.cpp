// The stability guard's speed scale (kernels/engine/reports.hpp, guard_reference_speed).
#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels/engine/reports.hpp"

namespace tumbler {
namespace {

double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }

// Heights (along -g) spanned by a body: [lo, hi] widened to cover it.
struct Span {
  double lo = 1e300, hi = -1e300;
  void point(double h) { lo = std::min(lo, h); hi = std::max(hi, h); }
  // A cylinder (or disc, length 0) with its axis along `axis` (unit), centred at c.
  void cylinder(const Vec3d& c, const Vec3d& axis, double radius, double length, const Vec3d& up) {
    const double a = std::fabs(dot(axis, up));
    const double half = 0.5 * length * a + radius * std::sqrt(std::max(0.0, 1 - a * a));
    point(dot(c, up) - half);
    point(dot(c, up) + half);
  }
  bool empty() const { return hi < lo; }
};

}  // namespace

double guard_reference_speed(const Scene& s, double time) {
  const double g = norm(s.simulation.gravity);
  double v = norm(s.insertion.velocity);
  for (const ParticleSpec& p : s.particles) v = std::max(v, norm(p.velocity));  // given particles
  if (s.drum.enabled) v += std::fabs(s.drum.angular_velocity) * s.drum.radius;
  // A moving mesh: its fastest point (rotation: the vertex furthest from the axis).
  std::vector<double> mesh_reach(s.meshes.size(), 0.0);
  for (std::size_t m = 0; m < s.meshes.size(); ++m) {
    const MeshSpec& ms = s.meshes[m];
    for (const Vec3d& x : ms.vertices) {
      const Vec3d rel{x[0] - ms.point[0], x[1] - ms.point[1], x[2] - ms.point[2]};
      const double along = dot(rel, ms.axis);
      mesh_reach[m] = std::max(mesh_reach[m], std::sqrt(std::max(0.0, dot(rel, rel) - along * along)));
    }
    if (ms.motion == MeshSpec::Motion::Rotation) v += std::fabs(ms.angular_velocity) * mesh_reach[m];
    if (ms.motion == MeshSpec::Motion::Translation) v += norm(ms.velocity);
  }
  if (g <= 0) return v;
  const Vec3d up{-s.simulation.gravity[0] / g, -s.simulation.gravity[1] / g, -s.simulation.gravity[2] / g};
  Span h;
  if (s.drum.enabled) {
    const double na = norm(s.drum.axis);
    const Vec3d axis = na > 0 ? Vec3d{s.drum.axis[0] / na, s.drum.axis[1] / na, s.drum.axis[2] / na} : Vec3d{0, 1, 0};
    h.cylinder(s.drum.center, axis, s.drum.radius, s.drum.length, up);
  }
  const RegionSpec& r = s.insertion.region;
  if (r.kind == RegionSpec::Kind::Box) {
    for (int k = 0; k < 8; ++k)
      h.point(dot(Vec3d{(k & 1) ? r.hi[0] : r.lo[0], (k & 2) ? r.hi[1] : r.lo[1], (k & 4) ? r.hi[2] : r.lo[2]}, up));
  } else {
    const double na = norm(r.axis);
    const Vec3d axis = na > 0 ? Vec3d{r.axis[0] / na, r.axis[1] / na, r.axis[2] / na} : Vec3d{0, 1, 0};
    h.cylinder(r.center, axis, r.radius, r.length, up);
  }
  for (const PlaneSpec& p : s.planes) {
    const double nn = norm(p.normal);
    if (p.finite) {
      // Corners of the rectangle: point ± half_u u ± half_v v (u, v as the engine builds them).
      const Vec3d n{p.normal[0] / nn, p.normal[1] / nn, p.normal[2] / nn};
      Vec3d u = p.u_axis;
      const double un = dot(u, n);
      for (int d = 0; d < 3; ++d) u[d] -= un * n[d];
      const double ul = norm(u);
      if (ul <= 0) continue;
      for (int d = 0; d < 3; ++d) u[d] /= ul;
      const Vec3d w{n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
      for (int k = 0; k < 4; ++k) {
        const double su = (k & 1) ? p.half_length_u : -p.half_length_u, sv = (k & 2) ? p.half_length_v : -p.half_length_v;
        h.point(dot(p.point, up) + su * dot(u, up) + sv * dot(w, up));
      }
    } else if (nn > 0 && std::fabs(dot(p.normal, up)) > 0.999 * nn) {
      h.point(dot(p.point, up));  // a level floor or ceiling
    }
  }
  for (std::size_t m = 0; m < s.meshes.size(); ++m) {
    const MeshSpec& ms = s.meshes[m];
    for (const Vec3d& x : ms.vertices) h.point(dot(x, up));
    if (ms.motion == MeshSpec::Motion::Rotation) h.cylinder(ms.point, ms.axis, mesh_reach[m], 0.0, up);  // as it turns
  }
  for (const ParticleSpec& p : s.particles) h.point(dot(p.position, up));
  const double height = h.empty() ? 0.0 : h.hi - h.lo;
  double fall = std::sqrt(2 * g * height);
  if (!s.drum.enabled) fall = std::max(fall, g * time);
  return v + fall;
}

}  // namespace tumbler
