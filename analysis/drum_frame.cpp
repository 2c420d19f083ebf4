#include "analysis/drum_frame.hpp"

#include <cmath>

#include "core/error.hpp"

namespace tumbler::analysis {

namespace {
double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
}  // namespace

double DrumCoordinates::r() const { return std::hypot(x, y); }

double axial_coordinate(const Vec3d& p, const DrumGeometry& d) {
  return (p[0] - d.center[0]) * d.axis[0] + (p[1] - d.center[1]) * d.axis[1] + (p[2] - d.center[2]) * d.axis[2] +
         0.5 * d.length;
}

int axial_bin(double axial, double length, int bins) {
  const double u = axial / length * bins;
  if (!(u > 0)) return 0;  // also NaN
  return u >= bins ? bins - 1 : static_cast<int>(u);
}

DrumGeometry validated(const DrumGeometry& drum) {
  DrumGeometry d = drum;
  const double n = std::sqrt(dot(d.axis, d.axis));
  if (!(n > 0)) throw Error("drum axis", "is a zero vector", "a nonzero direction");
  for (double& c : d.axis) c /= n;
  if (!(d.radius > 0)) throw Error("drum radius", "is " + std::to_string(d.radius), "> 0");
  if (!(d.length > 0)) throw Error("drum length", "is " + std::to_string(d.length), "> 0");
  return d;
}

DrumFrame::DrumFrame(const DrumGeometry& drum, const Vec3d& gravity) : drum_(validated(drum)) {
  const Vec3d& a = drum_.axis;
  const double ga = dot(gravity, a);
  Vec3d up{-(gravity[0] - ga * a[0]), -(gravity[1] - ga * a[1]), -(gravity[2] - ga * a[2])};
  const double n = std::sqrt(dot(up, up));
  const double g = std::sqrt(dot(gravity, gravity));
  if (!(g > 0) || !(n > 1e-6 * g))
    throw Error("gravity direction", "is zero or parallel to the drum axis", "a direction with a part across the axis");
  for (double& c : up) c /= n;
  eup_ = up;
  ex_ = cross(eup_, a);
}

DrumCoordinates DrumFrame::coordinates(const Vec3d& p) const {
  const Vec3d d{p[0] - drum_.center[0], p[1] - drum_.center[1], p[2] - drum_.center[2]};
  return {dot(d, drum_.axis) + 0.5 * drum_.length, dot(d, ex_), dot(d, eup_)};
}

std::vector<DrumCoordinates> DrumFrame::coordinates(const std::vector<Vec3d>& p) const {
  std::vector<DrumCoordinates> out;
  out.reserve(p.size());
  for (const auto& q : p) out.push_back(coordinates(q));
  return out;
}

}  // namespace tumbler::analysis
