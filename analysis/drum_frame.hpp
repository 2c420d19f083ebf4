// The drum's own coordinates for analysis: axial position along the axis and the cross-section
// plane seen from the +axis end, with "up" opposite to gravity.
#pragma once

#include <array>
#include <vector>

namespace tumbler {

using Vec3d = std::array<double, 3>;

namespace analysis {

// Cylinder geometry: centre midway between the end plates, unit axis, inner radius, length.
struct DrumGeometry {
  Vec3d center{0, 0, 0};
  Vec3d axis{0, 1, 0};
  double radius = 0;  // R (m)
  double length = 0;  // l (m)
};

// Coordinates of one point in the drum frame.
struct DrumCoordinates {
  double axial;  // (p - centre) . axis + l/2: 0 at one end plate, l at the other
  double x;      // horizontal in the cross-section, along e_x = e_up x axis
  double y;      // vertical in the cross-section, along e_up (opposite to gravity)
  double r() const;
};

// Orthonormal right-handed frame (e_x, e_up, axis). With the drum turning about +axis at a
// positive angular velocity, the wall at x > 0 moves up, so the bed rises towards +x.
class DrumFrame {
 public:
  // gravity: any nonzero vector not parallel to the axis (its part along the axis is dropped).
  DrumFrame(const DrumGeometry& drum, const Vec3d& gravity);
  const DrumGeometry& drum() const { return drum_; }
  const Vec3d& e_x() const { return ex_; }
  const Vec3d& e_up() const { return eup_; }
  const Vec3d& axis() const { return drum_.axis; }
  DrumCoordinates coordinates(const Vec3d& p) const;
  std::vector<DrumCoordinates> coordinates(const std::vector<Vec3d>& p) const;

 private:
  DrumGeometry drum_;
  Vec3d ex_, eup_;
};

// (p - centre) . axis + l/2 for a unit axis: 0 at one end plate, l at the other.
double axial_coordinate(const Vec3d& p, const DrumGeometry& drum);

// Index of the axial bin of width l/bins holding `axial`; points beyond an end plate (a particle
// overlapping it) go to the end bin.
int axial_bin(double axial, double length, int bins);

// Throws tumbler::Error unless R > 0, l > 0 and the axis is nonzero; returns it with a unit axis.
DrumGeometry validated(const DrumGeometry& drum);

}  // namespace analysis
}  // namespace tumbler
