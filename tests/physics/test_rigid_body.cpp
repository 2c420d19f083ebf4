// Rotational dynamics of superquadrics: the NO_SQUISH integrator on a torque-free asymmetric
// top (energy and |L| kept, intermediate-axis flip), a spheroid at rest on a plane stays at rest,
// and a prolate spheroid dropped on a plane comes to rest lying flat.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class RigidBody : public ::testing::Test {};
TYPED_TEST_SUITE(RigidBody, test::DoubleConfigs);

SpeciesSpec ellipsoid(const std::string& name, double a, double b, double c, double n = 2) {
  return test::superquadric_species(name, a, b, c, n);
}

// Torque-free asymmetric top spinning close to its intermediate axis: the Dzhanibekov flip.
// NO_SQUISH keeps |L| to round-off (every sub-step is a rotation) and the energy to O((ω dt)²)
// without drift. Measured over 1e5 steps at ω dt = 2e-3: |dE|/E ≤ 2.3e-7 (asserted below 1e-6,
// 4x: the O((ω dt)²) = 4e-6 oscillation times the moments' asymmetry) and |d|L||/|L| ≤ 1.0e-10
// (1e5 rotations each exact to ~1e-16; asserted below 1e-9).
TYPED_TEST(RigidBody, FreeAsymmetricTopConservesAndFlips) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 2e-4);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(ellipsoid("top", 1e-3, 2e-3, 3e-3));
  Simulation<R, E, true> sim(s);
  // Mostly about body y (intermediate moment), a small perturbation about x.
  sim.add_particle(0, {0, 0, 0}, {0, 0, 0}, {0.01, 10.0, 0.0});
  sim.setup();
  const EnergyReport e0 = sim.energy();
  const double L0 = std::sqrt(e0.angular_momentum[0] * e0.angular_momentum[0] + e0.angular_momentum[1] * e0.angular_momentum[1] +
                              e0.angular_momentum[2] * e0.angular_momentum[2]);
  double max_de = 0, max_dl = 0, min_wy = 1e9, max_wy = -1e9;
  for (int k = 0; k < 100; ++k) {
    sim.advance(1000);
    const EnergyReport e = sim.energy();
    const double L = std::sqrt(e.angular_momentum[0] * e.angular_momentum[0] + e.angular_momentum[1] * e.angular_momentum[1] +
                               e.angular_momentum[2] * e.angular_momentum[2]);
    max_de = std::max(max_de, std::fabs(e.kinetic_rotational - e0.kinetic_rotational) / e0.kinetic_rotational);
    max_dl = std::max(max_dl, std::fabs(L - L0) / L0);
    auto h = sim.host_particles();
    const Quat<double> q{h.q(0, 0), h.q(0, 1), h.q(0, 2), h.q(0, 3)};
    const Vec3<double> wb = rotate_inv(q, Vec3<double>{h.omega(0, 0), h.omega(0, 1), h.omega(0, 2)});
    min_wy = std::min(min_wy, wb.y);
    max_wy = std::max(max_wy, wb.y);
  }
  std::printf("[measured] free top over 1e5 steps: max |dE|/E %.2e, max |d|L||/|L| %.2e, body omega_y in [%.2f, %.2f]\n", max_de, max_dl,
              min_wy, max_wy);
  EXPECT_LT(max_de, 1e-6);
  EXPECT_LT(max_dl, 1e-9);
  // The flip: the spin about the body y axis reverses.
  EXPECT_GT(max_wy, 9.0);
  EXPECT_LT(min_wy, -9.0);
}

// An oblate spheroid resting flat on a plane stays at rest: no spurious torque from the contact.
TYPED_TEST(RigidBody, SpheroidAtRestStaysAtRest) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(1e7, 0.3, 0.5, 2e-6);
  s.species.push_back(ellipsoid("oblate", 3e-3, 3e-3, 0.75e-3));
  s.planes.push_back(test::floor_plane());
  Simulation<R, E, true> sim(s);
  sim.add_particle(0, {0, 0, 0.75e-3}, {0, 0, 0});
  sim.setup();
  sim.advance(20000);
  auto h = sim.host_particles();
  const double v = std::hypot(h.v(0, 0), std::hypot(h.v(0, 1), h.v(0, 2)));
  const double w = std::hypot(h.omega(0, 0), std::hypot(h.omega(0, 1), h.omega(0, 2)));
  std::printf("[measured] resting spheroid after 0.04 s: |v| %.2e m/s, |omega| %.2e rad/s, x drift %.2e m\n", v, w,
              std::hypot(h.x(0, 0), h.x(0, 1)));
  // It settles from the initial zero-overlap state into its static overlap (the e = 0.3 damping
  // stops that in a few contact times) and nothing else moves it. Measured after 0.04 s: |v|
  // 6.7e-15 m/s, |ω| 0 and no drift (Serial and OpenMP). Bounds: 1e-12 m/s, 1e-12 rad/s, 1e-12 m
  // — a spurious force or torque of 1e-10 of the weight acting over the 0.04 s would exceed them.
  EXPECT_LT(v, 1e-12);
  EXPECT_LT(w, 1e-12);
  EXPECT_LT(std::hypot(h.x(0, 0), h.x(0, 1)), 1e-12);
}

// A prolate spheroid dropped tilted onto a plane comes to rest lying flat: its long axis ends
// horizontal (the lowest potential energy), to within 2 degrees. A smooth ellipsoid rocking on a
// plane rolls without slip about a single moving contact point, which neither normal damping nor
// sliding friction dissipates (measured: with rolling_friction = 0 it rocks between lying and
// nearly upright for as long as we ran it); real particles lose that energy to rolling
// resistance, so the test uses the constant-torque rolling model with μ_r = 0.1.
TYPED_TEST(RigidBody, ProlateDroppedComesToRestLyingFlat) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(1e6, 0.3, 0.5, 5e-6);
  s.interaction_default.rolling_friction = 0.1;
  s.species.push_back(ellipsoid("prolate", 1.5e-3, 1.5e-3, 4.5e-3));
  s.planes.push_back(test::floor_plane());
  Simulation<R, E, true> sim(s);
  sim.add_particle(0, {0, 0, 7e-3}, {0, 0, 0}, {0, 0, 0}, quat_axis_angle(Vec3<double>{1, 0.3, 0}, 0.6));
  sim.setup();
  double tilt = 90;
  for (int k = 0; k < 60; ++k) {
    sim.advance(2000);  // 0.6 s in all
  }
  auto h = sim.host_particles();
  const Quat<double> q{h.q(0, 0), h.q(0, 1), h.q(0, 2), h.q(0, 3)};
  const Vec3<double> axis = rotate(q, Vec3<double>{0, 0, 1});
  tilt = std::asin(std::fabs(axis.z)) * 180 / M_PI;
  const double speed = std::hypot(h.v(0, 0), std::hypot(h.v(0, 1), h.v(0, 2)));
  std::printf("[measured] dropped prolate: long axis %.2f deg from horizontal, centre height %.3f mm (b = 1.5 mm), |v| %.1e\n", tilt,
              1e3 * h.x(0, 2), speed);
  // Measured: tilt 1.08 deg (rolling resistance holds a small tilt; asserted below 2 deg), centre
  // height 1.493 mm, |v| 9.3e-6 m/s (asserted below 1e-4: at rest, not rocking). The height is
  // the tilted ellipsoid's half-extent sqrt(b² cos² + c² sin²) less the Hertz static overlap
  // m g = 4/3 Y* sqrt(R*) δ^{3/2}, with R* between the two principal radii of curvature at the
  // contact, b = 1.5 mm and c²/b = 13.5 mm (δ = 11.3 and 5.4 µm): asserted inside that band.
  const double m = sim.tables().species[0].mass, ystar = effective_youngs(1e6, 0.25, 1e6, 0.25);
  auto hertz_static = [&](double rstar) { return std::pow(m * 9.81 / (4.0 / 3.0 * ystar * std::sqrt(rstar)), 2.0 / 3.0); };
  const double tilt_rad = tilt * M_PI / 180, b = 1.5e-3, c = 4.5e-3;
  const double half_extent = std::sqrt(b * b * std::cos(tilt_rad) * std::cos(tilt_rad) + c * c * std::sin(tilt_rad) * std::sin(tilt_rad));
  std::printf("[measured] prolate centre height band [%.4f, %.4f] mm\n", 1e3 * (half_extent - hertz_static(b)),
              1e3 * (half_extent - hertz_static(c * c / b)));
  EXPECT_LT(tilt, 2.0);
  EXPECT_GT(h.x(0, 2), half_extent - hertz_static(b));
  EXPECT_LT(h.x(0, 2), half_extent - hertz_static(c * c / b));
  EXPECT_LT(speed, 1e-4);
}

}  // namespace
}  // namespace tumbler
