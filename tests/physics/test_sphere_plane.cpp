// First vertical slice: gravity, velocity Verlet and Hertz sphere–plane contact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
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
    Position z;  // positions are double at either precision
    Real vz;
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
// symplectic integrator up to O(dt²) fluctuations during contact, and the apex is sampled where
// the speed is zero (a sampling error of g dt²/8 = 5e-12 m). Measured on Serial and OpenMP,
// float and double: apex within 4.9e-6 of h0 (2.5e-8 m); tolerance 3e-5 (6x).
TYPED_TEST(SpherePlane, ElasticDropReturnsToHeight) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double h0 = 5e-3;
  const auto r = drop<R, E>(1.0, h0, 2e-6);
  std::printf("[measured] elastic drop: apex %.9g m for h0 %.6g m (relative error %.2e)\n", r.apex, h0, (r.apex - h0) / h0);
  EXPECT_NEAR(r.apex, h0, 3e-5 * h0) << "apex " << r.apex;
}

// Restitution: rebound/impact normal velocity against e, for a normal impact at 0.3 m/s without
// gravity (gravity during the ~0.23 ms contact would change the rebound velocity by g t_c ≈
// 2.3 mm/s, 2.4% of the e = 0.3 rebound). The LIGGGHTS damping form is exact for the Hertz spring
// (checked against the independent ODE solution in test_restitution); what is left is the time
// discretisation of the damping (~60 steps per contact at dt = 4e-6 s), first order in dt and
// growing as e falls. Measured on Serial and OpenMP, float and double: −0.35% (e = 0.3), −0.26%
// (e = 0.5), −0.004% (e = 0.9). Tolerances 1% for e ≤ 0.5 (3x) and 0.02% at e = 0.9 (5x).
TYPED_TEST(SpherePlane, RestitutionMatchesInput) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  for (double e : {0.3, 0.5, 0.9}) {
    // dt = 4e-6 s resolves the ~230 µs Hertz contact with ~60 steps.
    const auto r = drop<R, E>(e, 1e-5, 4e-6, -0.3, false);
    const double measured = -r.v_out / r.v_in;
    std::printf("[measured] e=%.2f rebound ratio %.5f (error %.3f%%)\n", e, measured, 100 * (measured - e) / e);
    EXPECT_NEAR(measured, e, (e < 0.7 ? 1e-2 : 2e-4) * e) << "e = " << e << " measured " << measured;
    ::testing::Test::RecordProperty("restitution_" + std::to_string(e), std::to_string(measured));
  }
}

// A sphere at rest on the floor sits at the Hertz static overlap m g = 4/3 Y* sqrt(R) δ^{3/2}.
// Measured: double within 1.5e-11 of Hertz (after 40 ms the damped oscillation has decayed to
// round-off; 1e-8 would still catch a force error of 1.5e-8 of the weight); float −2.6e-5
// (positions are double and the gap to the plane is formed in double, so what is left is
// float's rounding of the force balance; with float positions it was −0.44%, the overlap being
// ~5000 ulps of a 1 mm coordinate). Tolerances 1e-8 (double) and 1e-4 (float, 3.8x).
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
  std::printf("[measured] static overlap %.9g m, Hertz %.9g m (relative error %.2e)\n", measured, delta, (measured - delta) / delta);
  EXPECT_NEAR(measured, delta, (sizeof(R) == 8 ? 1e-8 : 1e-4) * delta) << "static overlap " << measured << " vs Hertz " << delta;
}

}  // namespace
}  // namespace tumbler
