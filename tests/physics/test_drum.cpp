// A rotating drum with end plates: particles never leave it, friction drags the bed in the
// direction of rotation, and the free surface settles at a dynamic angle of repose.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "analysis/angle_of_repose.hpp"
#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class DrumTest : public ::testing::Test {};
TYPED_TEST_SUITE(DrumTest, test::DoubleConfigs);

Scene drum_scene(double friction) {
  // Soft beads (E = 5 MPa) so that dt = 2e-5 s is 0.11 of the Rayleigh time of the 2 mm beads.
  Scene s = test::basic_scene(5e6, 0.5, friction, 2e-5);
  s.species.push_back(test::sphere_species("small", 1.0e-3, 500));
  s.species.push_back(test::sphere_species("large", 1.5e-3, 150));
  s.drum.enabled = true;
  s.drum.center = {0, 0, 0};
  s.drum.axis = {0, 1, 0};
  s.drum.radius = 0.025;
  s.drum.length = 0.012;
  s.drum.mantle_material = s.drum.end_material = "glass";
  s.drum.angular_velocity = M_PI;  // 2 s period, about +y
  s.drum.start_time = 0.3;
  s.insertion.region.kind = RegionSpec::Kind::Cylinder;
  s.insertion.region.center = {0, 0, 0};
  s.insertion.region.axis = {0, 1, 0};
  s.insertion.region.radius = 0.023;
  s.insertion.region.length = 0.011;
  return s;
}

TYPED_TEST(DrumTest, BedStaysInsideTiltsAndShiftsWithRotation) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Scene s = drum_scene(0.3);
  Simulation<R, E> sim(s);
  sim.setup();
  ASSERT_EQ(sim.size(), 650u);
  const double R_drum = s.drum.radius, half = 0.5 * s.drum.length;
  auto max_excursion = [&] {
    // Largest (distance beyond the mantle or end plate) over all particles, in units of radius.
    auto h = sim.host_particles();
    double worst = -1e9;
    for (std::size_t i = 0; i < h.n; ++i) {
      const double r = sim.tables().species[h.species(i)].radius;
      const double rho = std::hypot(h.x(i, 0), h.x(i, 2));
      worst = std::max(worst, (rho + r - R_drum) / r);
      worst = std::max(worst, (std::fabs(h.x(i, 1)) + r - half) / r);
    }
    return worst;
  };
  sim.advance(15000);  // settle: 0.3 s
  auto com_x = [&] {
    auto h = sim.host_particles();
    double m = 0, mx = 0;
    for (std::size_t i = 0; i < h.n; ++i) {
      const double mi = sim.tables().species[h.species(i)].mass;
      m += mi;
      mx += mi * h.x(i, 0);
    }
    return mx / m;
  };
  const double x_settled = com_x();
  EXPECT_LT(max_excursion(), 0.1) << "a particle is more than 10% of its radius into a wall";
  // Rotate 0.6 s (0.3 turn): the bed reaches its steady rolling state within about 0.2 s.
  std::vector<double> angles;
  double worst = -1e9;
  for (int k = 0; k < 12; ++k) {
    sim.advance(1500);
    worst = std::max(worst, max_excursion());
    if (k >= 6) {
      auto h = sim.host_particles();
      std::vector<Vec3d> pos(h.n);
      std::vector<std::int32_t> sp(h.n);
      for (std::size_t i = 0; i < h.n; ++i) { pos[i] = {h.x(i, 0), h.x(i, 1), h.x(i, 2)}; sp[i] = h.species(i); }
      analysis::DrumGeometry g{{0, 0, 0}, {0, 1, 0}, R_drum, s.drum.length};
      const auto fit = analysis::free_surface_angle(pos, sp, -1, g, {0, 0, -9.81});
      angles.push_back(fit.angle_deg);
    }
  }
  double angle = 0, spread = 0;
  for (double a : angles) angle += a / angles.size();
  for (double a : angles) spread += (a - angle) * (a - angle) / (angles.size() - 1);
  spread = std::sqrt(spread);
  for (double a : angles) std::printf("[measured] drum frame angle %.2f deg\n", a);
  const double x_rot = com_x();
  std::printf("[measured] drum: settled COM x %.3g mm, rotating COM x %.3g mm, dynamic angle of repose %.2f deg (frame std %.2f deg), worst wall excursion %.3f radii\n",
              1e3 * x_settled, 1e3 * x_rot, angle, spread, worst);
  // With ω along +y the wall at the bottom moves towards −x, so the bed climbs the −x side.
  EXPECT_LT(x_rot - x_settled, -0.05 * R_drum) << "the bed was not dragged in the direction of rotation";
  // The dynamic angle of repose against the reference measured for this drum: the mean of the six
  // frames at 0.33–0.48 s of rotation was 33.33 deg on Serial (frame std 1.48 deg) and 33.32 deg
  // on OpenMP (2 threads, a different trajectory after the first few thousand steps; frame std
  // 2.49 deg). The bed slumps in avalanches, so a frame departs from the mean by up to ~2.5 deg
  // and a six-frame mean of one trajectory by about std/sqrt(6) ≈ 1 deg; ±3 deg around 33.3 deg
  // allows three of those and would catch the bed's angle moving by a tenth. (The peers' much
  // larger 18k-sphere drum, at Froude number 0.07 against 0.025 here, settles at 30–32 deg in
  // LAMMPS, LIGGGHTS and Tumbler alike: docs/performance.md.)
  constexpr double kReferenceAngleDeg = 33.3, kAngleToleranceDeg = 3.0;
  EXPECT_NEAR(angle, kReferenceAngleDeg, kAngleToleranceDeg);
  // No tunnelling or escape: the deepest wall penetration stays a small fraction of a radius.
  EXPECT_LT(worst, 0.1);
}

}  // namespace
}  // namespace tumbler
