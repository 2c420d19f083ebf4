// Tests analysis/drum_frame.hpp and analysis/species_roles.hpp.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/drum_frame.hpp"
#include "analysis/species_roles.hpp"
#include "core/error.hpp"

using namespace tumbler;
using namespace tumbler::analysis;

// (e_x, e_up, axis) is right-handed and orthonormal, e_up opposes gravity's part across the axis,
// and the axial coordinate runs 0..l between the end plates (exact up to rounding).
TEST(DrumFrame, RightHandedFrameAndCoordinates) {
  const DrumGeometry d{{1, 2, 3}, {0, 2, 0}, 0.1, 0.4};  // axis is normalised
  const DrumFrame f(d, {0, -1, -9.81});                  // the part along the axis is dropped
  EXPECT_NEAR(f.axis()[1], 1.0, 1e-15);
  EXPECT_NEAR(f.e_up()[2], 1.0, 1e-12);
  EXPECT_NEAR(f.e_x()[0], -1.0, 1e-12);  // e_up x axis = z x y = -x
  const DrumCoordinates c = f.coordinates({1 - 0.02, 2 + 0.2, 3 + 0.05});
  EXPECT_NEAR(c.axial, 0.4, 1e-12);
  EXPECT_NEAR(c.x, 0.02, 1e-12);
  EXPECT_NEAR(c.y, 0.05, 1e-12);
  EXPECT_NEAR(c.r(), std::hypot(0.02, 0.05), 1e-12);
  EXPECT_NEAR(axial_coordinate({1, 2 - 0.2, 3}, f.drum()), 0.0, 1e-12);
  EXPECT_EQ(axial_bin(-0.1, 0.4, 10), 0);
  EXPECT_EQ(axial_bin(0.5, 0.4, 10), 9);
  EXPECT_EQ(axial_bin(0.05, 0.4, 10), 1);
}

TEST(DrumFrame, InvalidInputThrows) {
  EXPECT_THROW(DrumFrame(DrumGeometry{{0, 0, 0}, {0, 1, 0}, 0.1, 0.4}, {0, -9.81, 0}), Error);  // along the axis
  EXPECT_THROW(DrumFrame(DrumGeometry{{0, 0, 0}, {0, 1, 0}, 0.1, 0.4}, {0, 0, 0}), Error);
  EXPECT_THROW(DrumFrame(DrumGeometry{{0, 0, 0}, {0, 0, 0}, 0.1, 0.4}, {0, 0, -1}), Error);
  EXPECT_THROW(DrumFrame(DrumGeometry{{0, 0, 0}, {0, 1, 0}, -0.1, 0.4}, {0, 0, -1}), Error);
}

TEST(SpeciesRoles, ByVolumeOrGiven) {
  SpeciesRoles r = species_roles({8.0, 1.0, 27.0});
  EXPECT_EQ(r.small, 1);
  EXPECT_EQ(r.large, 2);
  EXPECT_TRUE(r.binary());
  r = species_roles({1.0, 1.0});  // equal volumes (a shape mixture): lower index is small
  EXPECT_EQ(r.small, 0);
  EXPECT_EQ(r.large, 1);
  r = species_roles({8.0, 1.0, 27.0}, 0);
  EXPECT_EQ(r.small, 0);
  EXPECT_EQ(r.large, 2);
  r = species_roles({8.0, 1.0, 27.0}, -1, 1);
  EXPECT_EQ(r.small, 0);
  EXPECT_EQ(r.large, 1);
  EXPECT_FALSE(species_roles({1.0}).binary());
  EXPECT_THROW(species_roles({1.0, 2.0}, 2), Error);
  EXPECT_THROW(species_roles({1.0, 2.0}, 1, 1), Error);
}
