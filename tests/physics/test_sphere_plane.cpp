// First vertical slice: gravity, velocity Verlet and Hertz sphere–plane contact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backends.hpp"
#include "kernels/simulation.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class SpherePlane : public ::testing::Test {};
TYPED_TEST_SUITE(SpherePlane, test::AllConfigs);

// Drops one sphere from rest at height h0 (bottom above the floor) and records the vertical
// velocity just before and just after the first impact, and the highest point after it.
template <class Real, class Exec>
struct DropResult { double v_in, v_out, apex; };

template <class Real, class Exec>
DropResult<Real, Exec> drop(double restitution, double h0, double dt, double v0 = 0, bool gravity = true) {
  Scene s = test::basic_scene(1e7, restitution, 0.0, dt);
  if (!gravity) s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("s", 1e-3));
  s.planes.push_back(test::floor_plane());
  Simulation<Real, Exec> sim(s);
  sim.add_particle(0, {0, 0, 1e-3 + h0}, {0, 0, v0});
  sim.setup();
  double v_in = 0, v_out = 0, apex = -1, prev_v = 0;
  bool touched = false, left = false;
  auto z_and_v = [&] {
    Real z, vz;
    Kokkos::deep_copy(z, Kokkos::subview(sim.particles().x, 0, 2));
    Kokkos::deep_copy(vz, Kokkos::subview(sim.particles().v, 0, 2));
    return std::pair<double, double>(z, vz);
  };
  for (int k = 0; k < 2000000; ++k) {
    sim.step();
    const auto [z, vz] = z_and_v();
    const bool in_contact = z < 1e-3;
    if (!touched && in_contact) { touched = true; v_in = prev_v; }
    if (touched && !left && !in_contact) { left = true; v_out = vz; }
    if (left) {
      apex = std::max(apex, z - 1e-3);
      if (vz < 0 || !gravity) break;
    }
    prev_v = vz;
  }
  return {v_in, v_out, apex};
}

// e = 1, no friction: the sphere returns to its drop height. Energy is conserved by the
// symplectic integrator up to O(dt²) fluctuations during contact; 1% bounds the discrete
// detection of the apex and the interpolation-free contact entry at dt = 1e-6 s.
TYPED_TEST(SpherePlane, ElasticDropReturnsToHeight) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double h0 = 5e-3;
  const auto r = drop<R, E>(1.0, h0, 2e-6);
  std::printf("[measured] elastic drop: apex %.6g m for h0 %.6g m (error %.3f%%)\n", r.apex, h0, 100 * (r.apex - h0) / h0);
  EXPECT_NEAR(r.apex, h0, 0.01 * h0) << "apex " << r.apex;
}

// Restitution: rebound/impact normal velocity against e, for a normal impact at 0.3 m/s without
// gravity (gravity during the ~0.23 ms contact would change the rebound velocity by g t_c ≈
// 2.3 mm/s, 2.4% of the e = 0.3 rebound). The LIGGGHTS damping form is exact for the Hertz spring
// (checked against the independent ODE solution in test_restitution); 2% covers the time
// discretisation of the contact (~60 steps at dt = 4e-6 s).
TYPED_TEST(SpherePlane, RestitutionMatchesInput) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  for (double e : {0.3, 0.5, 0.9}) {
    // dt = 4e-6 s resolves the ~230 µs Hertz contact with ~60 steps.
    const auto r = drop<R, E>(e, 1e-5, 4e-6, -0.3, false);
    const double measured = -r.v_out / r.v_in;
    std::printf("[measured] e=%.2f rebound ratio %.5f (error %.3f%%)\n", e, measured, 100 * (measured - e) / e);
    EXPECT_NEAR(measured, e, 0.02 * e) << "e = " << e << " measured " << measured;
    ::testing::Test::RecordProperty("restitution_" + std::to_string(e), std::to_string(measured));
  }
}

// A sphere at rest on the floor sits at the Hertz static overlap m g = 4/3 Y* sqrt(R) δ^{3/2}.
TYPED_TEST(SpherePlane, StaticOverlapIsHertz) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(1e7, 0.3, 0.5, 1e-6);
  const double radius = 1e-3;
  s.species.push_back(test::sphere_species("s", radius));
  s.planes.push_back(test::floor_plane());
  Simulation<R, E> sim(s);
  sim.add_particle(0, {0, 0, radius}, {0, 0, 0});
  sim.setup();
  sim.advance(40000);  // 40 ms: many contact times, damped to rest
  const double ystar = effective_youngs(1e7, 0.25, 1e7, 0.25);
  const double m = 2500 * 4.0 / 3.0 * M_PI * radius * radius * radius;
  const double delta = std::pow(m * 9.81 / (4.0 / 3.0 * ystar * std::sqrt(radius)), 2.0 / 3.0);
  const double measured = radius - sim.host_particles().x(0, 2);
  std::printf("[measured] static overlap %.6g m, Hertz %.6g m (error %.3f%%)\n", measured, delta, 100 * (measured - delta) / delta);
  EXPECT_NEAR(measured, delta, 0.01 * delta) << "static overlap " << measured << " vs Hertz " << delta;
}

}  // namespace
}  // namespace tumbler
