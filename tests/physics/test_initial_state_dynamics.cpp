// Scenes that set their own initial state ([[particle]]), run through the engine the command line
// uses (kernels/engine/engine.hpp) on every backend: a torque-free asymmetric top keeps its energy and
// |L| (as the direct rigid-body test in test_rigid_body.cpp does), two spheres given head-on
// rebound with the analytic velocities of restitution e, and insertion adds its particles beside
// the given ones without touching them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

#include "backends.hpp"
#include "io/scene_reader.hpp"
#include "core/quat.hpp"
#include "core/vec3.hpp"
#include "kernels/engine/engine.hpp"

namespace tumbler {
namespace {

template <class C>
class InitialStatePhysics : public ::testing::Test {};
TYPED_TEST_SUITE(InitialStatePhysics, test::DoubleConfigs);

template <class C>
std::string backend() {
  std::string b = test::backend_name<typename C::execution_space>();
  std::transform(b.begin(), b.end(), b.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return b;
}

// "key = [x, y, z]\n" with every digit, so the scene holds exactly these doubles.
std::string fmt_vec(const char* key, const Vec3<double>& v) {
  char b[160];
  std::snprintf(b, sizeof b, "%s = [%.17g, %.17g, %.17g]\n", key, v.x, v.y, v.z);
  return b;
}

double norm3(const double* a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// The 1 x 2 x 3 mm ellipsoid of test_rigid_body.cpp, turned by 0.7 rad about (1, 1, 1)/sqrt(3),
// spinning mostly about its intermediate (body y) axis: omega_body = (0.01, 10, 0) rad/s, given
// in the world frame as R omega_body. NO_SQUISH keeps |L| to round-off and E to O((omega dt)^2)
// without drift. Over 3e4 steps at omega dt = 2e-3, measured on Serial and OpenMP: |dE|/E
// 2.3e-7 and |d|L||/|L| 1.1e-10; allowed 5e-7 (the bounded oscillation, 2x) and 1e-9 (round-off).
TYPED_TEST(InitialStatePhysics, AsymmetricTopFromSceneConservesEnergyAndAngularMomentum) {
  const double angle = 0.7, s3 = 1 / std::sqrt(3.0);
  const Quat<double> q{std::cos(angle / 2), std::sin(angle / 2) * s3, std::sin(angle / 2) * s3, std::sin(angle / 2) * s3};
  const Vec3<double> wb{0.01, 10.0, 0.0};
  const Vec3<double> ww = rotate(q, wb);
  const std::string text = "[simulation]\ndt = 2e-4\nend_time = 20\ngravity = [0, 0, 0]\n"
                           "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e7\n"
                           "[[species]]\nname = \"top\"\nshape = \"superquadric\"\nsemi_axes = [1e-3, 2e-3, 3e-3]\n"
                           "[[particle]]\nposition = [0.01, 0.02, 0.03]\nrotation_axis = [1, 1, 1]\nrotation_angle = 0.7\n" +
                           fmt_vec("angular_velocity", ww);
  const Scene scene = io::parse_scene(text, "top.toml");
  auto engine = make_engine(scene, backend<TypeParam>());
  engine->setup();
  ASSERT_EQ(engine->size(), 1u);
  {
    // The orientation and spin arrive as given: the body-frame spin is (0.01, 10, 0).
    const HostParticles h = engine->host_particles();
    const Quat<double> hq{h.q(0, 0), h.q(0, 1), h.q(0, 2), h.q(0, 3)};
    const Vec3<double> b = rotate_inv(hq, Vec3<double>{h.omega(0, 0), h.omega(0, 1), h.omega(0, 2)});
    EXPECT_NEAR(b.x, wb.x, 1e-12);
    EXPECT_NEAR(b.y, wb.y, 1e-12);
    EXPECT_NEAR(b.z, wb.z, 1e-12);
    EXPECT_EQ(h.x(0, 0), 0.01);
    EXPECT_EQ(h.id(0), 0);
  }
  const EnergyReport e0 = engine->energy();
  const double L0 = norm3(e0.angular_momentum);
  double max_de = 0, max_dl = 0;
  for (int k = 0; k < 30; ++k) {
    engine->advance(1000);
    const EnergyReport e = engine->energy();
    max_de = std::max(max_de, std::fabs(e.kinetic_rotational - e0.kinetic_rotational) / e0.kinetic_rotational);
    max_dl = std::max(max_dl, std::fabs(norm3(e.angular_momentum) - L0) / L0);
  }
  std::printf("[measured] %s top from a scene over 3e4 steps: max |dE|/E %.2e, max |d|L||/|L| %.2e\n",
              backend<TypeParam>().c_str(), max_de, max_dl);
  EXPECT_LT(max_de, 5e-7);
  EXPECT_LT(max_dl, 1e-9);
  EXPECT_EQ(engine->report().guard.trip, GuardTrip::None);
}

// Two spheres of 1 and 1.5 mm given head-on (+0.5 and -0.3 m/s along x), no gravity, no
// friction force (a central impact has no tangential velocity). Momentum conservation and the
// restitution e fix the rebound: v_i' = v_cm - e (v_i - v_cm). The Hertz-Mindlin damping gives e
// exactly for Hertz contact up to its first-order time discretisation, which at e = 0.5 and
// dt = 1 us (about 250 steps per contact) test_sphere_impact.cpp measures at <= 0.05%.
TYPED_TEST(InitialStatePhysics, HeadOnCollisionGivenByTheScene) {
  const double e = 0.5, u1 = 0.5, u2 = -0.3;
  const std::string text = "[simulation]\ndt = 1e-6\nend_time = 0.01\ngravity = [0, 0, 0]\n"
                           "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e7\n"
                           "[interaction_default]\nrestitution = 0.5\nfriction = 0.5\n"
                           "[[species]]\nname = \"a\"\nradius = 1e-3\n"
                           "[[species]]\nname = \"b\"\nradius = 1.5e-3\n"
                           "[[particle]]\nspecies = \"a\"\nposition = [-0.0015, 0, 0]\nvelocity = [0.5, 0, 0]\n"
                           "[[particle]]\nspecies = \"b\"\nposition = [0.0015, 0, 0]\nvelocity = [-0.3, 0, 0]\n";
  const Scene scene = io::parse_scene(text, "collide.toml");
  auto engine = make_engine(scene, backend<TypeParam>());
  engine->setup();
  ASSERT_EQ(engine->size(), 2u);
  const double m1 = engine->tables().species[0].mass, m2 = engine->tables().species[1].mass;
  // 0.5 mm gap closed at 0.8 m/s: contact from 0.625 ms, over by about 1 ms; run 2 ms.
  int touched = 0;
  for (int k = 0; k < 2000; ++k) {
    engine->advance(1);
    touched += engine->report().contacts;
  }
  ASSERT_GT(touched, 100);
  EXPECT_EQ(engine->report().contacts, 0);
  const HostParticles h = engine->host_particles();
  double v[2] = {0, 0};
  for (std::size_t i = 0; i < 2; ++i) {
    v[h.id(i)] = h.v(i, 0);
    EXPECT_EQ(h.v(i, 1), 0.0);
    EXPECT_EQ(h.v(i, 2), 0.0);
    EXPECT_EQ(norm3(&h.omega(i, 0)), 0.0);
  }
  const double vcm = (m1 * u1 + m2 * u2) / (m1 + m2);
  const double w1 = vcm - e * (u1 - vcm), w2 = vcm - e * (u2 - vcm);
  std::printf("[measured] %s head-on: v1' %.6f (theory %.6f, %+.2e), v2' %.6f (theory %.6f, %+.2e); e measured %.6f\n",
              backend<TypeParam>().c_str(), v[0], w1, v[0] / w1 - 1, v[1], w2, v[1] / w2 - 1, (v[1] - v[0]) / (u1 - u2));
  // Momentum: to round-off (a pair force is applied equal and opposite).
  EXPECT_NEAR(m1 * v[0] + m2 * v[1], m1 * u1 + m2 * u2, 1e-12 * (m1 * std::fabs(u1) + m2 * std::fabs(u2)));
  // Restitution: measured 0.499795 (-0.041%) on Serial and OpenMP; 0.1% allows 2.4x that.
  // Velocities: measured within 1.3e-4 m/s (1.6e-4 of the closing speed); 2.5e-4 of it allowed.
  EXPECT_NEAR((v[1] - v[0]) / (u1 - u2), e, 1e-3 * e);
  EXPECT_NEAR(v[0], w1, 2.5e-4 * (u1 - u2));
  EXPECT_NEAR(v[1], w2, 2.5e-4 * (u1 - u2));
}

// Given particles first, then insertion adds its total on top, avoiding them: 3 given spheres in
// the middle of the insertion box, 40 inserted; no inserted sphere overlaps a given one.
TYPED_TEST(InitialStatePhysics, InsertionAddsItsCountAroundTheGivenParticles) {
  const std::string text = "[simulation]\ndt = 1e-5\nend_time = 0.01\n"
                           "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e7\n"
                           "[[species]]\nname = \"s\"\nradius = 1e-3\ncount = 40\n"
                           "[insertion]\nregion = { type = \"box\", lo = [-0.008, -0.008, 0.0], hi = [0.008, 0.008, 0.016] }\n"
                           "[[wall.plane]]\npoint = [0, 0, -0.001]\nnormal = [0, 0, 1]\n"
                           "[[particle]]\nposition = [0, 0, 0.008]\nvelocity = [0, 0, 1]\n"
                           "[[particle]]\nposition = [0.003, 0, 0.008]\n"
                           "[[particle]]\nposition = [-0.003, 0, 0.008]\nangular_velocity = [0, 0, 50]\n";
  const Scene scene = io::parse_scene(text, "mixed.toml");
  auto engine = make_engine(scene, backend<TypeParam>());
  engine->setup();
  ASSERT_EQ(engine->size(), 43u);
  EXPECT_EQ(engine->report().inserted, 40);
  const HostParticles h = engine->host_particles();
  double closest = 1e9;
  int given = 0;
  for (std::size_t i = 0; i < h.n; ++i) {
    if (h.id(i) > 2) continue;
    ++given;
    EXPECT_EQ(h.x(i, 0), scene.particles[std::size_t(h.id(i))].position[0]);
    for (std::size_t j = 0; j < h.n; ++j) {
      if (h.id(j) <= 2) continue;
      closest = std::min(closest, std::hypot(h.x(i, 0) - h.x(j, 0), h.x(i, 1) - h.x(j, 1), h.x(i, 2) - h.x(j, 2)));
    }
  }
  EXPECT_EQ(given, 3);
  EXPECT_GE(closest, 2e-3);  // two radii: the inserted bounding spheres avoid the given ones
  engine->advance(100);
  EXPECT_EQ(engine->report().guard.trip, GuardTrip::None);
}

}  // namespace
}  // namespace tumbler
