// Tests analysis/cross_section_snapshot.hpp: shadows of ellipsoids on the cross-section.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/cross_section_snapshot.hpp"

using namespace tumbler;
using namespace tumbler::analysis;

namespace {
// Axis +z, gravity -y: e_up = +y, e_x = e_up x axis = +x, so the plane is world (x, y).
const DrumGeometry kDrum{{0, 0, 0}, {0, 0, 1}, 0.05, 0.1};
const DrumFrame kFrame(kDrum, {0, -9.81, 0});
std::array<double, 4> about(const Vec3d& u, double deg) {
  const double h = 0.5 * deg * M_PI / 180;
  return {std::cos(h), std::sin(h) * u[0], std::sin(h) * u[1], std::sin(h) * u[2]};
}
}  // namespace

// Closed forms, exact up to rounding (1e-12 relative to the mm sizes):
// sphere -> circle; (3, 1, 1) mm unrotated -> 3 x 1 along e_x; turned 30 deg about the axis ->
// major axis at 30 deg; long axis along the drum axis -> circle of 1; long axis tilted 60 deg
// out of the plane -> semi-major sqrt(a^2 cos^2 60 + c^2 sin^2 60) = sqrt(3) mm.
TEST(CrossSectionSnapshot, ShadowsOfEllipsoids) {
  const double mm = 1e-3, tol = 1e-12;
  ProjectedEllipse e = project_ellipsoid({0.01, 0.02, 0.03}, {1, 0, 0, 0}, {2 * mm, 2 * mm, 2 * mm}, kFrame);
  EXPECT_NEAR(e.semi_major, 2 * mm, tol);
  EXPECT_NEAR(e.semi_minor, 2 * mm, tol);
  EXPECT_NEAR(e.x, 0.01, tol);
  EXPECT_NEAR(e.y, 0.02, tol);
  EXPECT_NEAR(e.axial, 0.03 + 0.05, tol);

  e = project_ellipsoid({0, 0, 0}, {1, 0, 0, 0}, {3 * mm, mm, mm}, kFrame);
  EXPECT_NEAR(e.semi_major, 3 * mm, tol);
  EXPECT_NEAR(e.semi_minor, mm, tol);
  EXPECT_NEAR(e.angle_deg, 0, 1e-9);

  e = project_ellipsoid({0, 0, 0}, about({0, 0, 1}, 30), {3 * mm, mm, mm}, kFrame);
  EXPECT_NEAR(e.semi_major, 3 * mm, tol);
  EXPECT_NEAR(e.angle_deg, 30, 1e-9);

  e = project_ellipsoid({0, 0, 0}, about({0, 1, 0}, 90), {3 * mm, mm, mm}, kFrame);
  EXPECT_NEAR(e.semi_major, mm, tol);
  EXPECT_NEAR(e.semi_minor, mm, tol);

  e = project_ellipsoid({0, 0, 0}, about({0, 1, 0}, 60), {3 * mm, mm, mm}, kFrame);
  EXPECT_NEAR(e.semi_major, std::sqrt(3.0) * mm, tol);
  EXPECT_NEAR(e.semi_minor, mm, tol);
}

// Drawing order is by axial position (nearest the viewer at +axis last); a slab keeps only
// particles within half its width of the slab centre.
TEST(CrossSectionSnapshot, SortedByDepthAndSlab) {
  const std::vector<Vec3d> p{{0, 0, 0.04}, {0, 0, -0.04}, {0, 0, 0.0}};
  const std::vector<std::array<double, 4>> q(3, {1, 0, 0, 0});
  const std::vector<Vec3d> a(3, {0.001, 0.001, 0.001});
  const std::vector<std::int32_t> s{0, 1, 2};
  const auto all = cross_section_snapshot(p, q, a, s, kDrum, {0, -9.81, 0});
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].species, 1);
  EXPECT_EQ(all[1].species, 2);
  EXPECT_EQ(all[2].species, 0);
  const auto slab = cross_section_snapshot(p, q, a, s, kDrum, {0, -9.81, 0}, 0.02, 0.05);
  ASSERT_EQ(slab.size(), 1u);
  EXPECT_EQ(slab[0].species, 2);
}
