// Tests analysis/space_time_map.hpp: mass conservation and the large-mass fraction per bin.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "analysis/space_time_map.hpp"
#include "synthetic_beds.hpp"

using namespace tumbler;
using namespace tumbler::analysis;

namespace {
DrumGeometry drum() { return DrumGeometry{{0, 0, 0}, {0, 0, 1}, 0.05, 0.3}; }
const DrumFrame kFrame(drum(), {0, -9.81, 0});
}  // namespace

// Every particle lands in exactly one bin (those beyond an end plate in the end bin), so the
// bins' total mass equals the frame's total mass; only summation rounding differs (1e-12 relative).
TEST(SpaceTimeMap, TotalMassIsConserved) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> z(-0.002, drum().length + 0.002), m(1e-6, 1e-4);
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  std::vector<double> mass;
  for (int i = 0; i < 5000; ++i) {
    const auto xy = synth::uniform_in_disc(rng, drum().radius);
    p.push_back(synth::world_point(kFrame, z(rng), xy[0], xy[1]));
    s.push_back(i % 3 == 0 ? 1 : 0);
    mass.push_back(m(rng));
  }
  const AxialMassProfile mp = axial_mass_profile(p, s, mass, 1, drum(), 100);
  const double total = std::accumulate(mass.begin(), mass.end(), 0.0);
  EXPECT_NEAR(std::accumulate(mp.total_mass.begin(), mp.total_mass.end(), 0.0), total, 1e-12 * total);
  double large = 0;
  for (std::size_t i = 0; i < mass.size(); ++i) large += s[i] == 1 ? mass[i] : 0;
  EXPECT_NEAR(std::accumulate(mp.large_mass.begin(), mp.large_mass.end(), 0.0), large, 1e-12 * large);
  for (double f : mp.large_mass_fraction) {
    EXPECT_GE(f, 0);
    EXPECT_LE(f, 1);
  }
}

// Hand-computed bins: bin 0 holds 1 kg small + 3 kg large (fraction 0.75), bin 1 only small
// (0), bin 2 is empty (NaN), bin 3 only large (1). Exact up to rounding.
TEST(SpaceTimeMap, LargeMassFractionPerBin) {
  const double l = drum().length;
  std::vector<Vec3d> p{synth::world_point(kFrame, 0.1 * l, 0, 0), synth::world_point(kFrame, 0.2 * l, 0.01, 0),
                       synth::world_point(kFrame, 0.3 * l, 0, 0), synth::world_point(kFrame, 0.9 * l, 0, 0)};
  std::vector<std::int32_t> s{0, 1, 0, 1};
  std::vector<double> m{1, 3, 2, 5};
  const AxialMassProfile mp = axial_mass_profile(p, s, m, 1, drum(), 4);
  EXPECT_NEAR(mp.large_mass_fraction[0], 0.75, 1e-15);
  EXPECT_NEAR(mp.large_mass_fraction[1], 0.0, 1e-15);
  EXPECT_TRUE(std::isnan(mp.large_mass_fraction[2]));
  EXPECT_NEAR(mp.large_mass_fraction[3], 1.0, 1e-15);
  EXPECT_NEAR(mp.total_mass[0], 4, 1e-15);
  EXPECT_NEAR(mp.total_mass[2], 0, 1e-15);
}
