#include "analysis/cross_section_snapshot.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace tumbler::analysis {

namespace {
// Rotation matrix of a unit quaternion (w, x, y, z).
std::array<std::array<double, 3>, 3> rotation(std::array<double, 4> q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n > 0)
    for (double& c : q) c /= n;
  else
    q = {1, 0, 0, 0};
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
           {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
           {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}
}  // namespace

ProjectedEllipse project_ellipsoid(const Vec3d& position, const std::array<double, 4>& q, const Vec3d& semi_axes,
                                   const DrumFrame& frame) {
  const auto Q = rotation(q);
  // u = Q^T e for e in (e_x, e_up): the plane's axes in the body frame; then
  // e_i . S e_j = sum_k (Q^T e_i)_k (Q^T e_j)_k s_k^2.
  auto body = [&](const Vec3d& e) {
    Vec3d u{};
    for (int k = 0; k < 3; ++k) u[k] = Q[0][k] * e[0] + Q[1][k] * e[1] + Q[2][k] * e[2];
    return u;
  };
  const Vec3d ux = body(frame.e_x()), uy = body(frame.e_up());
  double sxx = 0, syy = 0, sxy = 0;
  for (int k = 0; k < 3; ++k) {
    const double s2 = semi_axes[k] * semi_axes[k];
    sxx += ux[k] * ux[k] * s2;
    syy += uy[k] * uy[k] * s2;
    sxy += ux[k] * uy[k] * s2;
  }
  const double mean = 0.5 * (sxx + syy), dev = std::hypot(0.5 * (sxx - syy), sxy);
  ProjectedEllipse e;
  const DrumCoordinates c = frame.coordinates(position);
  e.x = c.x;
  e.y = c.y;
  e.axial = c.axial;
  e.semi_major = std::sqrt(std::max(0.0, mean + dev));
  e.semi_minor = std::sqrt(std::max(0.0, mean - dev));
  e.angle_deg = 0.5 * std::atan2(2 * sxy, sxx - syy) * 180.0 / M_PI;
  return e;
}

std::vector<ProjectedEllipse> cross_section_snapshot(const std::vector<Vec3d>& positions,
                                                     const std::vector<std::array<double, 4>>& orientations,
                                                     const std::vector<Vec3d>& semi_axes,
                                                     const std::vector<std::int32_t>& species, const DrumGeometry& drum,
                                                     const Vec3d& gravity, double slab_width, double slab_center) {
  const std::size_t n = positions.size();
  if (orientations.size() != n || semi_axes.size() != n || species.size() != n)
    throw Error("cross_section_snapshot", "positions, orientations, semi_axes and species differ in length");
  const DrumFrame frame(drum, gravity);
  std::vector<ProjectedEllipse> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    ProjectedEllipse e = project_ellipsoid(positions[i], orientations[i], semi_axes[i], frame);
    if (slab_width > 0 && std::abs(e.axial - slab_center) > 0.5 * slab_width) continue;
    e.species = species[i];
    out.push_back(e);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const ProjectedEllipse& a, const ProjectedEllipse& b) { return a.axial < b.axial; });
  return out;
}

}  // namespace tumbler::analysis
