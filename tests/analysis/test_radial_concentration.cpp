// Tests analysis/radial_concentration.hpp: annuli, counts per area, origins, distributions.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "analysis/radial_concentration.hpp"
#include "core/error.hpp"
#include "synthetic_beds.hpp"

using namespace tumbler;
using namespace tumbler::analysis;

namespace {
const DrumGeometry kDrum{{0, 0, 0}, {0, 1, 0}, 0.05, 0.1};
const Vec3d kG{0, 0, -9.81};
const DrumFrame kFrame(kDrum, kG);
Vec3d polar(double r, double theta) {
  return synth::world_point(kFrame, 0.05, r * std::cos(theta), r * std::sin(theta));
}
}  // namespace

// Annulus edges are [r - w/2, r + w/2] clipped to [0, R]: exact arithmetic (1e-15).
TEST(RadialConcentration, AnnulusEdgesAreClipped) {
  const double R = kDrum.radius;
  const auto a = concentration_at_radii({}, {}, 0, 1, kDrum, kG, {0.0, 0.64, 1.0});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_NEAR(a[0].r_inner, 0, 1e-15);
  EXPECT_NEAR(a[0].r_outer, 0.05 * R, 1e-15);
  EXPECT_NEAR(a[1].r_inner, 0.59 * R, 1e-15);
  EXPECT_NEAR(a[1].r_outer, 0.69 * R, 1e-15);
  EXPECT_NEAR(a[2].r_inner, 0.95 * R, 1e-15);
  EXPECT_NEAR(a[2].r_outer, R, 1e-15);
  EXPECT_NEAR(a[2].area, M_PI * (R * R - 0.95 * 0.95 * R * R), 1e-15);
  EXPECT_TRUE(std::isnan(a[1].small_fraction));
  EXPECT_THROW(concentration_at_radii({}, {}, 0, 1, kDrum, kG, {1.2}), Error);
}

// Particles placed at known radii: exact counts. A particle beyond the wall (1.02 R) counts at R.
TEST(RadialConcentration, KnownCountsAtRadii) {
  const double R = kDrum.radius;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  for (int i = 0; i < 10; ++i) {
    p.push_back(polar(0.64 * R, 0.3 * i));
    s.push_back(0);
  }
  for (int i = 0; i < 5; ++i) {
    p.push_back(polar(0.98 * R, 0.5 * i));
    s.push_back(1);
  }
  p.push_back(polar(1.02 * R, 1.0));
  s.push_back(1);
  p.push_back(polar(0.3 * R, 1.0));  // in neither annulus
  s.push_back(0);
  const auto a = concentration_at_radii(p, s, 0, 1, kDrum, kG, {0.64, 1.0});
  EXPECT_EQ(a[0].small_count, 10);
  EXPECT_EQ(a[0].large_count, 0);
  EXPECT_EQ(a[1].small_count, 0);
  EXPECT_EQ(a[1].large_count, 6);
  EXPECT_NEAR(a[0].small_fraction, 1.0, 1e-15);
  EXPECT_NEAR(a[1].small_fraction, 0.0, 1e-15);
  EXPECT_NEAR(a[0].small_per_area, 10 / a[0].area, 1e-9);
}

// Uniform density n/(pi R^2) over the disc: each annulus's count is Poisson with mean
// n area/(pi R^2); 4 standard deviations is the tolerance (a fixed seed, so never flaky).
TEST(RadialConcentration, UniformDiscHasUniformConcentration) {
  std::mt19937_64 rng(9);
  const int n = 40000;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  for (int i = 0; i < n; ++i) {
    const auto xy = synth::uniform_in_disc(rng, kDrum.radius);
    p.push_back(synth::world_point(kFrame, 0.05, xy[0], xy[1]));
    s.push_back(i % 2);
  }
  const double density = n / (M_PI * kDrum.radius * kDrum.radius);
  for (const auto& a : concentration_at_radii(p, s, 0, 1, kDrum, kG, {0.0, 0.3, 0.64, 1.0})) {
    const double expected = density * a.area;
    EXPECT_NEAR(a.small_count + a.large_count, expected, 4 * std::sqrt(expected)) << "r " << a.radius;
  }
  const RadialDistribution d = radial_distribution(p, s, 0, 1, kDrum, kG, 20);
  EXPECT_EQ(std::accumulate(d.small_count.begin(), d.small_count.end(), 0) +
                std::accumulate(d.large_count.begin(), d.large_count.end(), 0),
            n);
  for (int k = 0; k < 20; ++k) {
    const double area = M_PI * (d.edges[k + 1] * d.edges[k + 1] - d.edges[k] * d.edges[k]);
    const double expected = density * area / 2;  // each species is half
    EXPECT_NEAR(d.small_count[k], expected, 4 * std::sqrt(expected)) << "bin " << k;
    EXPECT_NEAR(d.small_per_area[k], d.small_count[k] / area, 1e-9);
  }
}

// From the bed's centroid: a ring of 12 particles at 0.3 R around (0.2 R, -0.5 R) has its
// centroid at that centre exactly (symmetric), so all 12 are in the annulus at 0.3 R; from the
// drum axis their radii run from 0.24 R to 0.84 R and most are not.
TEST(RadialConcentration, BedCentreOrigin) {
  const double R = kDrum.radius;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  for (int i = 0; i < 12; ++i) {
    const double th = 2 * M_PI * i / 12;
    p.push_back(synth::world_point(kFrame, 0.05, 0.2 * R + 0.3 * R * std::cos(th), -0.5 * R + 0.3 * R * std::sin(th)));
    s.push_back(i % 2);
  }
  RadialConcentrationOptions o;
  o.origin = RadialOrigin::BedCentre;
  const auto bed = concentration_at_radii(p, s, 0, 1, kDrum, kG, {0.3}, o);
  EXPECT_EQ(bed[0].small_count + bed[0].large_count, 12);
  const auto axis = concentration_at_radii(p, s, 0, 1, kDrum, kG, {0.3});
  EXPECT_LT(axis[0].small_count + axis[0].large_count, 12);
}
