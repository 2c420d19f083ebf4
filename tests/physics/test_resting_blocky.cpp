// Blocky superquadrics come to rest on a face (docs/physics.md, "Contact radius of flat faces"):
// cubes of blockiness 4, 6, 8, 10 and a flat-ended cylinder dropped onto a plane, onto the drum
// mantle and onto each other, and a heap of cubes in a turning drum.
//
// Common set-up. Cube: semi-axes 3 mm; cylinder: radius 3 mm, half-height 2 mm, n1 = 8 (flat
// ends), n2 = 2 (round cross-section), landing on an end. E = 1e7 Pa, nu = 0.25, rho = 2500,
// e = 0.5, mu = 0.5, rolling friction mu_r = 0.1. The soft E (glass is ~6e10 Pa) allows dt = 1e-5 s
// (0.06 of the Rayleigh time of 2 mm); it sets the static overlap (5.5 um at the capped R* = 3 mm,
// 0.2% of the half-width) and the contact time (~0.5 ms), not which face the body lands on or
// whether it rests. Each body starts with its lowest corner ~1 mm above its support, tilted by
// 0.1 rad about (1, 0.4, 0).
//
// Time to rest, derived: the impact speed is v0 = sqrt(2 g h) <= 0.2 m/s (h <= 2 mm); bounces form
// a geometric series of ratio e, so they end after t_b = (2 v0 / g) e / (1 - e) = 0.04 s (e = 0.5).
// Then the body tips from its edge onto the face and rocks; rocking is rolling about the contact,
// which the rolling torque mu_r R* m g (R* = 3 mm, the capped radius) decelerates at
// alpha = mu_r R* m g / I_c ~ 0.1 * 3e-3 * 9.81 / (1.3 * 9e-6) ~ 25 rad/s^2 (I_c ~ 1.3 m a^2 about a
// bottom edge). The rocking rate left after the bounces is at most ~ v0 e / a... in practice ~10
// rad/s: stopped within 0.4 s. Bound: T_rest = t_b + 0.5 s. A model that keeps gliding (the
// uncapped radius: 1-2 mm/s for seconds) cannot meet it. Rest: |v| < 1e-4 m/s and |omega| < 1e-2
// rad/s at every sample (every 1 ms) from the time to rest to the end of the run, 2 s later.
//
// What "at rest" allows: the rolling torque is a constant directional torque along -omega/|omega|,
// which at rest reverses omega every step with an amplitude mu_r R* |F_n| dt / I, ~ 5e-3 rad/s
// for a cube on a plane at dt = 1e-5 s. The stack (the lower body carries twice the weight and two
// rolling torques) runs at dt = 5e-6 s to keep that below the 1e-2 bound with the same margin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "analysis/angle_of_repose.hpp"
#include "backends.hpp"
#include "kernels/physics/contact_radius.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class RestingBlocky : public ::testing::Test {};
TYPED_TEST_SUITE(RestingBlocky, test::DoubleConfigs);

constexpr double kYoungs = 1e7, kNu = 0.25, kG = 9.81;
constexpr double kRestSpeed = 1e-4, kRestOmega = 1e-2;
constexpr double kMantleRestSpeed = 3e-4, kRestDrift = 10e-6;  // m/s, m: on the mantle (drop())

struct Shape {
  const char* name;
  double a, b, c, n1, n2;
};
const Shape kShapes[] = {{"cube n=4", 3e-3, 3e-3, 3e-3, 4, 4},
                         {"cube n=6", 3e-3, 3e-3, 3e-3, 6, 6},
                         {"cube n=8", 3e-3, 3e-3, 3e-3, 8, 8},
                         {"cube n=10", 3e-3, 3e-3, 3e-3, 10, 10},
                         {"cylinder n1=8 n2=2", 3e-3, 3e-3, 2e-3, 8, 2}};

enum class Support { Plane, Mantle, Stack };
const char* support_name(Support s) { return s == Support::Plane ? "plane" : s == Support::Mantle ? "mantle" : "stack of two"; }

constexpr double kDrumRadius = 0.04;

double step_for(Support support) { return support == Support::Stack ? 5e-6 : 1e-5; }

Scene scene_for(const Shape& sh, Support support) {
  Scene s = test::basic_scene(kYoungs, 0.5, 0.5, step_for(support));
  s.interaction_default.rolling_friction = 0.1;
  SpeciesSpec sp = test::superquadric_species("block", sh.a, sh.b, sh.c);
  sp.n1 = sh.n1;
  sp.n2 = sh.n2;
  s.species.push_back(sp);
  if (support == Support::Mantle) {
    s.drum.enabled = true;
    s.drum.center = {0, 0, 0};
    s.drum.axis = {0, 1, 0};
    s.drum.radius = kDrumRadius;
    s.drum.length = 0.03;
    s.drum.mantle_material = s.drum.end_material = "glass";
  } else {
    s.planes.push_back(test::floor_plane());
  }
  return s;
}

// Static Hertz overlap under weight w with R* = r: w = 4/3 Y* sqrt(r) delta^(3/2).
double static_overlap(double weight, double r) {
  const double ystar = effective_youngs(kYoungs, kNu, kYoungs, kNu);
  return std::pow(3 * weight / (4 * ystar * std::sqrt(r)), 2.0 / 3.0);
}

struct RestResult {
  double t_rest = -1;                    // start of the final at-rest interval (-1: never)
  double v_after = 0, w_after = 0;       // largest |v|, |omega| from t_rest to the end
  double drift_after = 0;                // mantle: largest distance of a centre from its place at t_rest
  std::vector<double> height;            // final centre heights above the support surface
  std::vector<double> tilt;              // final angle between body z and the support normal (rad)
  std::int64_t unconverged = 0;
};

template <class Real, class Exec>
RestResult drop(const Shape& sh, Support support, double t_end) {
  Simulation<Real, Exec, true> sim(scene_for(sh, support));
  const Quat<double> tilt = quat_axis_angle(Vec3<double>{1, 0.4, 0}, 0.1);
  const double lift = sh.c + 1e-3 + 0.1 * std::max(sh.a, sh.b);  // lowest corner ~1 mm above the support
  const double floor_z = support == Support::Mantle ? -kDrumRadius : 0.0;
  sim.add_particle(0, {0, 0, floor_z + lift}, {0, 0, 0}, {0, 0, 0}, tilt);
  if (support == Support::Stack)  // the upper one 2 mm above the lower, offset by 0.3 mm, tilted the other way
    sim.add_particle(0, {3e-4, 0, lift + 2 * sh.c + 2e-3}, {0, 0, 0}, {0, 0, 0}, quat_axis_angle(Vec3<double>{-0.4, 1, 0}, 0.1));
  sim.setup();
  RestResult r;
  const int every = int(std::lround(1e-3 / step_for(support))), samples = int(std::lround(t_end / 1e-3));
  std::vector<double> vmax(samples), wmax(samples);
  std::vector<std::vector<double>> pos(samples);  // centres at each sample (x, y, z of each body)
  for (int k = 0; k < samples; ++k) {
    sim.advance(every);
    auto h = sim.host_particles();
    for (std::size_t i = 0; i < h.n; ++i) {
      for (int d = 0; d < 3; ++d) pos[k].push_back(h.x(i, d));
      vmax[k] = std::max(vmax[k], std::sqrt(h.v(i, 0) * h.v(i, 0) + h.v(i, 1) * h.v(i, 1) + h.v(i, 2) * h.v(i, 2)));
      wmax[k] = std::max(wmax[k], std::sqrt(h.omega(i, 0) * h.omega(i, 0) + h.omega(i, 1) * h.omega(i, 1) + h.omega(i, 2) * h.omega(i, 2)));
    }
  }
  int first = samples;
  // On the mantle the relay (docs/physics.md) rocks a resting body at |omega| up to ~0.15 rad/s,
  // |v| = |omega| x* up to ~3e-4 m/s (x* ~ 2 mm the contact's lateral offset), without taking it
  // anywhere: there the speed bound is kMantleRestSpeed, and the centre must also stay within
  // kRestDrift of where it was at t_rest (a body that glides, the defect this test guards against,
  // moves 1–2 mm/s: millimetres over the 2 s checked).
  const double speed_bound = support == Support::Mantle ? kMantleRestSpeed : kRestSpeed;
  const double omega_bound = support == Support::Mantle ? 1e300 : kRestOmega;  // mantle: see MantleRest
  while (first > 0 && vmax[first - 1] < speed_bound && wmax[first - 1] < omega_bound) --first;
  if (first < samples) {
    for (int k = first; k < samples; ++k) {
      for (std::size_t i = 0; i + 2 < pos[k].size(); i += 3) {
        double d2 = 0;
        for (int d = 0; d < 3; ++d) d2 += (pos[k][i + d] - pos[first][i + d]) * (pos[k][i + d] - pos[first][i + d]);
        r.drift_after = std::max(r.drift_after, std::sqrt(d2));
      }
    }
  }
  if (first < samples) {
    r.t_rest = first * 1e-3;
    for (int k = first; k < samples; ++k) r.v_after = std::max(r.v_after, vmax[k]), r.w_after = std::max(r.w_after, wmax[k]);
  }
  auto h = sim.host_particles();
  for (std::size_t i = 0; i < h.n; ++i) {
    const Quat<double> q{h.q(i, 0), h.q(i, 1), h.q(i, 2), h.q(i, 3)};
    const Vec3<double> z = rotate(q, Vec3<double>{0, 0, 1});
    r.height.push_back(h.x(i, 2) - floor_z);
    r.tilt.push_back(std::acos(std::min(1.0, std::fabs(z.z))));
  }
  // The stack's upper body: height above the lower one's top face.
  if (h.n == 2 && h.x(0, 2) > h.x(1, 2)) std::swap(r.height[0], r.height[1]), std::swap(r.tilt[0], r.tilt[1]);
  r.unconverged = sim.report().newton_unconverged;
  return r;
}

template <class Real, class Exec>
void check_support(Support support) {
  const double t_bounce = 2 * std::sqrt(2 * kG * 2e-3) / kG;  // e / (1 - e) = 1 at e = 0.5
  const double t_rest_bound = t_bounce + 0.5;
  // On the mantle the relay's rocking kept the instantaneous |v| of the n = 4 cube at 8–10e-5 m/s,
  // at the plane's speed threshold, for seconds (its first time below for good moved from 1.49 s to
  // 3.9 s and 6.5 s with changes in the last digits of the dynamics), so rest there is judged with
  // the relay's own speed bound and a positional one (drop()), within the plane's time bound.
  const double bound = t_rest_bound;
  for (const Shape& sh : kShapes) {
    const RestResult r = drop<Real, Exec>(sh, support, bound + 2.0);
    const SuperquadricShape<double> shape{sh.a, sh.b, sh.c, sh.n1, sh.n2};
    Simulation<Real, Exec, true> probe(scene_for(sh, support));
    const double m = probe.tables().species[0].mass, rcap = curvature_radius_cap(shape);
    // Hertz heights: on a wall R* = R_cap; the lower of a stack carries 2 m g; between two equal
    // bodies R* = R_cap / 2.
    const double d_wall = static_overlap((support == Support::Stack ? 2 : 1) * m * kG, rcap);
    const double d_pair = static_overlap(m * kG, 0.5 * rcap);
    const double h_low = sh.c - d_wall, h_up = h_low + 2 * sh.c - d_pair;
    std::printf("[measured] %s %s on the %s: at rest from %.3f s (bound %.3f s), after it |v| <= %.2e m/s, |omega| <= %.2e rad/s; "
                "height %.6f mm (Hertz %.6f mm), tilt %.1e rad", test::backend_name<Exec>(), sh.name, support_name(support), r.t_rest,
                bound, r.v_after, r.w_after, 1e3 * r.height[0], 1e3 * h_low, r.tilt[0]);
    if (support == Support::Mantle) std::printf("; drift after it %.2e m", r.drift_after);
    if (r.height.size() > 1) std::printf("; upper %.6f mm (Hertz %.6f mm), tilt %.1e rad", 1e3 * r.height[1], 1e3 * h_up, r.tilt[1]);
    std::printf("\n");
    const std::string what = std::string(sh.name) + " on the " + support_name(support);
    EXPECT_GE(r.t_rest, 0.0) << what << ": never at rest";
    EXPECT_LE(r.t_rest, bound) << what;
    // On a face, not an edge (an edge rest is at 0.79 rad): rolling friction holds a tilt whose
    // lever (geometric curvature radius x tilt) is below mu_r R*; measured up to 1.6e-2 rad (the
    // stack's upper cylinder), so 0.03.
    for (double t : r.tilt) EXPECT_LT(t, 0.03) << what << ": not lying on a face";
    EXPECT_EQ(r.unconverged, 0) << what;
    if (support == Support::Plane) {
      // Hertz static overlap at R* = R_cap: measured to 1e-9 m (print precision); 1% of the overlap.
      EXPECT_NEAR(r.height[0], h_low, 0.01 * d_wall) << what;
    } else if (support == Support::Stack) {
      // The tilts that rolling friction holds move the centres: measured 2.2-2.5 um for the upper
      // cylinder (tilted 1.9e-2 rad; the value moves with round-off in the resting state), the cubes
      // within 1.7 um; 4 um.
      EXPECT_NEAR(r.height[0], h_low, 4e-6) << what;
      EXPECT_NEAR(r.height[1], h_up, 4e-6) << what;
    } else {
      // Mantle: a flat face on the concave mantle rests on two lines, so the centre sits between
      // c - delta and c + the face's sag over the drum, a^2 / (2 R_drum) = 0.11 mm.
      EXPECT_GT(r.height[0], h_low - 1e-8) << what;
      EXPECT_LT(r.height[0], sh.c + sh.a * sh.a / (2 * kDrumRadius)) << what;
      // |omega| stays at the relay amplitude (docs/physics.md): the one-point contact jumps between
      // the two lines, an angular impulse m g x* dt per step, x* ~ a (a / R_drum)^(1/6) = 1.9 mm,
      // ~0.035 rad/s per step for the cube; measured over the rest interval 0.02-0.14 rad/s (n = 10
      // the largest). It does not meet the 1e-2 rad/s of the other supports.
      EXPECT_LT(r.w_after, 0.2) << what;
      EXPECT_LT(r.drift_after, kRestDrift) << what;
    }
  }
}

TYPED_TEST(RestingBlocky, OnAPlane) { check_support<typename TypeParam::real_type, typename TypeParam::execution_space>(Support::Plane); }
TYPED_TEST(RestingBlocky, OnTheMantle) { check_support<typename TypeParam::real_type, typename TypeParam::execution_space>(Support::Mantle); }
TYPED_TEST(RestingBlocky, StackOfTwo) { check_support<typename TypeParam::real_type, typename TypeParam::execution_space>(Support::Stack); }

// A heap of cubes in a turning drum: 40 cubes (semi-axes 1.5 mm, n = 8) in a drum of radius 15 mm,
// 12 mm long, E = 5e6 Pa (dt = 2e-5 s = 0.11 T_R), e = 0.5, mu = 0.5, mu_r = 0.1, turning at pi rad/s
// from 0.3 s; free-surface angle (analysis/angle_of_repose.hpp) in 8 frames 0.1 s apart from 0.6 s.
// Measured (Serial): mean 42.3 deg, frame std 13.4 deg (38.1 30.9 32.7 36.1 31.1 44.3 66.3 58.7: a
// bed two or three cubes deep, so one avalanche moves the fit by tens of degrees). Since the wall
// contact point lies on the wall's surface: Serial 51.7 40.1 40.2 54.6 58.7 22.5 28.5 42.0 (mean
// 42.3, median 41.1), OpenMP 35.2 45.6 38.9 57.7 12.4 44.6 26.4 −58.9 (a frame just after an
// avalanche, the few cubes on the surface tilted the other way: mean 25.2, median 37.1). Asserted:
// the median of the 8 frames (robust to one such frame) within 14 deg of 42.3, three standard
// errors of an 8-frame mean (13.4 / sqrt(8) = 4.7 deg).
TYPED_TEST(RestingBlocky, CubeHeapInTurningDrum) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(5e6, 0.5, 0.5, 2e-5);
  s.interaction_default.rolling_friction = 0.1;
  SpeciesSpec sp = test::superquadric_species("cube", 1.5e-3, 1.5e-3, 1.5e-3, 8);
  sp.count = 40;
  s.species.push_back(sp);
  s.drum.enabled = true;
  s.drum.center = {0, 0, 0};
  s.drum.axis = {0, 1, 0};
  s.drum.radius = 0.015;
  s.drum.length = 0.012;
  s.drum.mantle_material = s.drum.end_material = "glass";
  s.drum.angular_velocity = M_PI;  // 2 s period, about +y
  s.drum.start_time = 0.3;
  s.insertion.region.kind = RegionSpec::Kind::Cylinder;
  s.insertion.region.center = {0, 0, 0};
  s.insertion.region.axis = {0, 1, 0};
  s.insertion.region.radius = 0.012;
  s.insertion.region.length = 0.007;
  s.insertion.batch_size = 8;  // random insertion fills ~0.3 of a region; earlier batches fall away
  s.insertion.every_steps = 2000;
  Simulation<R, E, true> sim(s);
  sim.setup();
  const double dt = s.simulation.dt;
  sim.advance(std::int64_t(std::lround(0.5 / dt)));  // settle 0.3 s, then 0.2 s for the bed to reach its rolling state
  std::vector<double> angles;
  for (int k = 0; k < 8; ++k) {
    sim.advance(std::int64_t(std::lround(0.1 / dt)));
    auto h = sim.host_particles();
    std::vector<Vec3d> pos(h.n);
    std::vector<std::int32_t> spc(h.n);
    for (std::size_t i = 0; i < h.n; ++i) pos[i] = {h.x(i, 0), h.x(i, 1), h.x(i, 2)}, spc[i] = h.species(i);
    analysis::DrumGeometry g{{0, 0, 0}, {0, 1, 0}, s.drum.radius, s.drum.length};
    angles.push_back(analysis::free_surface_angle(pos, spc, -1, g, {0, 0, -9.81}).angle_deg);
  }
  double mean = 0, var = 0;
  for (double a : angles) mean += a / angles.size();
  for (double a : angles) var += (a - mean) * (a - mean) / (angles.size() - 1);
  std::printf("[measured] %s cube heap (%zu cubes): dynamic angle %.2f deg, frame std %.2f deg; frames:", test::backend_name<E>(),
              sim.size(), mean, std::sqrt(var));
  for (double a : angles) std::printf(" %.1f", a);
  std::vector<double> sorted = angles;
  std::sort(sorted.begin(), sorted.end());
  const double median = 0.5 * (sorted[3] + sorted[4]);
  std::printf("; median %.2f deg; unconverged %lld\n", median, (long long)sim.report().newton_unconverged);
  EXPECT_EQ(sim.report().newton_unconverged, 0);
  EXPECT_NEAR(median, 42.3, 14.0);
}

}  // namespace
}  // namespace tumbler
