// Normal impacts against Hertz theory (Chung & Ooi 2011, tests 1–3): two spheres, and a sphere
// and a plane, no gravity, no friction.
//
// Theory (m* = m1 m2/(m1 + m2), R* = R1 R2/(R1 + R2), a wall has R, m → ∞; v the relative
// approach speed): energy balance ½ m* v² = 8/15 Y* sqrt(R*) δ^{5/2} gives
//   δ_max = (15 m* v² / (16 Y* sqrt(R*)))^{2/5},
// and the scaled impact (kernels/physics/restitution.hpp) gives
//   t_c = 3.2181 (m* / (4/3 Y* sqrt(R*)))^{2/5} v^{-1/5}  (undamped).
// With damping the rebound ratio is the input e (the LIGGGHTS β form is exact for Hertz, see
// tests/kernels/test_restitution.cpp).
//
// Contact entry and exit times are found by linear interpolation of the overlap between steps
// (the spheres move at constant speed outside contact), so the duration is resolved far below
// dt; the Verlet error over a contact resolved by ≥ 140 steps is O((dt/t_c)²) ≲ 5e-5.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <cstdio>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class SphereImpact : public ::testing::Test {};
TYPED_TEST_SUITE(SphereImpact, test::AllConfigs);

constexpr double kYoungs = 1e7, kNu = 0.25, kRho = 2500;

double sphere_mass(double r) { return kRho * 4.0 / 3.0 * M_PI * r * r * r; }

// Undamped scaled contact duration in closed form, 2 (5/4)^{2/5} sqrt(π) Γ(7/5)/Γ(9/10) = 3.218065
// (test_restitution.cpp); the rounded 3.2181 would itself be an error of 1.1e-5.
const double kScaledDuration = 2 * std::pow(1.25, 0.4) * std::sqrt(M_PI) * std::tgamma(1.4) / std::tgamma(0.9);

struct Theory { double delta_max, t_c; };
Theory hertz_theory(double mstar, double rstar, double v) {
  const double ystar = effective_youngs(kYoungs, kNu, kYoungs, kNu);
  return {std::pow(15 * mstar * v * v / (16 * ystar * std::sqrt(rstar)), 0.4),
          kScaledDuration * std::pow(mstar / (4.0 / 3.0 * ystar * std::sqrt(rstar)), 0.4) * std::pow(v, -0.2)};
}

struct Measured {
  double t_contact = 0, delta_max = 0;
  double v_in = 0, v_out = 0;  // relative normal velocity (approach positive), before and after
  double ke0 = 0, ke1 = 0;
};

// Follows the overlap δ(step) until the contact has opened, then reads the velocities.
// overlap() reads the positions it needs (two scalars per step at most).
template <class Sim, class Overlap, class RelVel>
Measured follow_contact(Sim& sim, double dt, Overlap overlap, RelVel rel_normal_velocity) {
  Measured m;
  m.v_in = rel_normal_velocity();
  m.ke0 = sim.energy().kinetic_translational;
  double prev = overlap(), t_in = -1, t_out = -1;
  for (int k = 1; k < 200000 && t_out < 0; ++k) {
    sim.step();
    const double d = overlap();
    if (t_in < 0 && d > 0) t_in = (k - 1 + (-prev) / (d - prev)) * dt;
    if (t_in >= 0) m.delta_max = std::max(m.delta_max, d);
    if (t_in >= 0 && d <= 0) t_out = (k - 1 + prev / (prev - d)) * dt;
    prev = d;
  }
  sim.step();  // one more step: the kick after the last contact force has been applied
  m.t_contact = t_out - t_in;
  m.v_out = rel_normal_velocity();
  m.ke1 = sim.energy().kinetic_translational;
  return m;
}

// Two spheres approach along x at relative speed v, in the centre-of-mass frame.
template <class Real, class Exec>
Measured pair_impact(double e, double r1, double r2, double v, double dt) {
  Scene s = test::basic_scene(kYoungs, e, 0.0, dt);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.sort_particles = false;  // keep indices 0 and 1 for the per-step reads
  s.species.push_back(test::sphere_species("a", r1));
  s.species.push_back(test::sphere_species("b", r2));
  Simulation<Real, Exec> sim(s);
  const double m1 = sphere_mass(r1), m2 = sphere_mass(r2);
  const double gap = 3 * v * dt;
  sim.add_particle(0, {-r1 - 0.5 * gap, 0, 0}, {v * m2 / (m1 + m2), 0, 0});
  sim.add_particle(1, {r2 + 0.5 * gap, 0, 0}, {-v * m1 / (m1 + m2), 0, 0});
  sim.setup();
  auto x = [&](int i, const auto& view) {
    typename std::decay_t<decltype(view)>::non_const_value_type val;  // positions: double at either precision
    Kokkos::deep_copy(val, Kokkos::subview(view, i, 0));
    return double(val);
  };
  auto overlap = [&] { return r1 + r2 - (x(1, sim.particles().x) - x(0, sim.particles().x)); };
  auto rel = [&] { return x(0, sim.particles().v) - x(1, sim.particles().v); };
  return follow_contact(sim, dt, overlap, rel);
}

// A sphere falls onto the floor plane z = 0 at speed v (no gravity).
template <class Real, class Exec>
Measured wall_impact(double e, double r, double v, double dt) {
  Scene s = test::basic_scene(kYoungs, e, 0.0, dt);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("a", r));
  s.planes.push_back(test::floor_plane());
  Simulation<Real, Exec> sim(s);
  sim.add_particle(0, {0, 0, r + 3 * v * dt}, {0, 0, -v});
  sim.setup();
  auto z = [&](const auto& view) {
    typename std::decay_t<decltype(view)>::non_const_value_type val;  // positions: double at either precision
    Kokkos::deep_copy(val, Kokkos::subview(view, 0, 2));
    return double(val);
  };
  auto overlap = [&] { return r - z(sim.particles().x); };
  auto rel = [&] { return -z(sim.particles().v); };
  return follow_contact(sim, dt, overlap, rel);
}

template <class Real, class Exec>
const char* cfg() {
  static const std::string n = std::string(test::backend_name<Exec>()) + "_" + test::real_name<Real>();
  return n.c_str();
}

// Elastic (e = 1) normal impact: contact duration, maximum overlap and recovered kinetic energy
// against Hertz theory. Equal spheres (R = 1 mm), unequal spheres (1 mm and 0.5 mm: checks m* and
// R* for unlike partners) and a sphere on a plane (R* = R, m* = m), at 0.5 m/s with dt = 1e-6 s
// (141–272 steps per contact). Tolerances, from the measured errors on Serial and OpenMP, float
// and double:
//  * t_c within 2e-4: measured ≤ 3e-5 (velocity Verlet's O((dt/t_c)²) ≤ 5e-5 for the 141-step
//    contact of the unequal pair, entry and exit interpolated).
//  * δ_max within 3e-4: measured ≤ 3e-5; the sampled maximum misses the true one by at most
//    (π²/8)(dt/t_c)² ≈ 6e-5, plus the same O((dt/t_c)²) integration error.
//  * kinetic energy out/in within 1e-4 and v_out/v_in within 5e-5: measured |KE ratio − 1| ≤ 5.6e-6
//    (double) and 2.7e-5 (float, positions of ~1e-3 m rounded to 1e-10 m against a 4e-5 m
//    overlap); velocity Verlet is symplectic, so nothing drifts over the contact.
TYPED_TEST(SphereImpact, ElasticHertzDurationOverlapAndEnergy) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double v = 0.5, dt = 1e-6;
  struct Case { const char* name; double r1, r2; bool wall; };
  for (const Case c : {Case{"equal spheres", 1e-3, 1e-3, false}, Case{"unequal spheres", 1e-3, 0.5e-3, false},
                       Case{"sphere-plane", 1e-3, 0, true}}) {
    const Measured m = c.wall ? wall_impact<R, E>(1.0, c.r1, v, dt) : pair_impact<R, E>(1.0, c.r1, c.r2, v, dt);
    const double m1 = sphere_mass(c.r1);
    const double mstar = c.wall ? m1 : m1 * sphere_mass(c.r2) / (m1 + sphere_mass(c.r2));
    const double rstar = c.wall ? c.r1 : c.r1 * c.r2 / (c.r1 + c.r2);
    const Theory th = hertz_theory(mstar, rstar, v);
    std::printf("[measured] %s %s: t_c %.6g s (Hertz %.6g, %+.3f%%), delta_max %.6g m (Hertz %.6g, %+.3f%%), KE out/in %.7f, v_out/v_in %.7f\n",
                cfg<R, E>(), c.name, m.t_contact, th.t_c, 100 * (m.t_contact / th.t_c - 1), m.delta_max, th.delta_max,
                100 * (m.delta_max / th.delta_max - 1), m.ke1 / m.ke0, m.v_out / m.v_in);
    EXPECT_NEAR(m.t_contact, th.t_c, 2e-4 * th.t_c) << c.name;
    EXPECT_NEAR(m.delta_max, th.delta_max, 3e-4 * th.delta_max) << c.name;
    EXPECT_NEAR(m.ke1 / m.ke0, 1.0, 1e-4) << c.name;
    EXPECT_NEAR(m.v_out / m.v_in, -1.0, 5e-5) << c.name;
  }
}

// Damped normal impact: the rebound ratio −v_out/v_in equals the input e, between two equal
// spheres (relative normal velocity) and against a plane. The residual is the time
// discretisation of the damping, which sees the half-step velocity v_{n+1/2}: it is first order
// in dt and largest for strong damping — measured for e = 0.1: −3.2%, −1.45%, −0.75%, −0.38%,
// −0.22% at dt = 4, 2, 1, 0.5, 0.25 µs (t_c ≈ 0.36 ms at e = 0.1). At dt = 1 µs, measured on
// Serial and OpenMP, float and double: e = 0.1: −0.72 to −0.80%; e = 0.5: ≤ 0.05%; e = 0.9:
// ≤ 0.01%. Tolerances: 1.1% at e = 0.1 (a deterministic first-order error of 0.75% ± 0.05%
// between the cases, so 1.1% fails if the damping's discretisation error grows by half), 0.2% at
// e = 0.5 and 0.05% at e = 0.9 (4–5x the measured error: the float rounding of the ~1e-5 m
// overlap moves the ratio by up to 2e-4).
TYPED_TEST(SphereImpact, RestitutionPairAndWall) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double v = 0.5, dt = 1e-6;
  for (double e : {0.1, 0.5, 0.9}) {
    const Measured p = pair_impact<R, E>(e, 1e-3, 1e-3, v, dt);
    const Measured w = wall_impact<R, E>(e, 1e-3, v, dt);
    const double ep = -p.v_out / p.v_in, ew = -w.v_out / w.v_in;
    std::printf("[measured] %s e=%.1f: sphere-sphere %.5f (%+.3f%%), sphere-plane %.5f (%+.3f%%)\n", cfg<R, E>(), e, ep,
                100 * (ep / e - 1), ew, 100 * (ew / e - 1));
    const double tol = e < 0.3 ? 0.011 : e < 0.7 ? 2e-3 : 5e-4;  // relative, see above
    EXPECT_NEAR(ep, e, tol * e) << "pair, e = " << e;
    EXPECT_NEAR(ew, e, tol * e) << "wall, e = " << e;
  }
}

}  // namespace
}  // namespace tumbler
