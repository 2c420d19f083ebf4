// Conservation laws of an isolated system of spheres (no walls, no gravity), for every force
// accumulation strategy (HalfAtomic, HalfScatter, Full) on every backend.
//
// Linear momentum: every pair force enters its two particles with opposite signs (half lists:
// +F_i and −F_i from one evaluation; full list: two evaluations whose inputs are exact negations
// up to the rounding of the relative velocity), so Σ m v changes only by rounding, ~ε per
// force update. Angular momentum about the origin, spin included: the torques are arm × F with
// the arms meeting at one contact point (x_i + arm_i = x_j + arm_j), so
// Σ x × F + Σ τ = 0, and velocity Verlet conserves Σ x × m v + I ω exactly in exact arithmetic
// (the drift x += dt v is parallel to v; both kicks use forces and torques from the same
// positions). Rounding over 2000 steps and a few hundred contacts leaves relative drifts
// (measured on Serial and OpenMP, every strategy) of ≤ 2.6e-16 in p and ≤ 6.1e-15 in L. Bounds,
// per unit of the initial Σ|m v_i| (resp. Σ |x_i × m v_i| + I|ω_i|): 5e-15 for p, the growth
// ε sqrt(steps) = 1.1e-16 × 45 of a random walk of one rounding per step; 5e-14 for L, eight
// times the measured drift (the arms' rounding enters it too). A missing reaction force would
// show at ~1e-3.
// Angular momentum is checked on a free cluster, not in the periodic box: minimum-image forces
// across the box boundary are not central about the origin, so L is not conserved there.
//
// Energy: e = 1 and μ = 0 leave the Hertz spring conservative. E = kinetic (translation +
// rotation) + Σ 8/15 Y* sqrt(R*) δ^{5/2} over open contacts; velocity Verlet keeps it bounded
// with O((dt/t_c)²) fluctuations while contacts are open. Bound: 3e-4 of E(0) at ~45 steps per
// contact (measured 6.7e-5 for every strategy and backend, so 4.5x; a non-conservative force, e.g. damping or friction left on, shows
// at ~1e-2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class Momentum : public ::testing::Test {};
TYPED_TEST_SUITE(Momentum, test::DoubleConfigs);

constexpr double kR = 1e-3, kYoungs = 1e7, kNu = 0.25, kDt = 5e-6;
constexpr int kN = 50, kSteps = 2000;
const double kBox = 1.016e-2;  // 50 spheres of 1 mm at volume fraction 0.2

const char* mode_name(Accumulation a) {
  switch (a) {
    case Accumulation::HalfAtomic: return "HalfAtomic";
    case Accumulation::HalfScatter: return "HalfScatter";
    case Accumulation::Full: return "Full";
    default: return "Auto";
  }
}

struct Init { std::vector<Vec3<double>> x, v, w; };

// 50 of the 64 sites of a 4×4×4 lattice (spacing `spacing`, jittered by ±0.2 mm, so no sphere
// overlaps), shifted by `offset`; random velocities (±vmax per component) plus `converge` times
// the position relative to the cluster centre (negative: the cluster collapses on itself), and
// random spins (±wmax).
Init lattice(double spacing, const Vec3<double>& offset, double vmax, double converge, double wmax, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<int> sites(64);
  for (int k = 0; k < 64; ++k) sites[k] = k;
  std::shuffle(sites.begin(), sites.end(), rng);
  Init in;
  for (int k = 0; k < kN; ++k) {
    const int s = sites[k];
    const Vec3<double> rel{spacing * (s % 4 - 1.5) + 2e-4 * u(rng), spacing * ((s / 4) % 4 - 1.5) + 2e-4 * u(rng),
                           spacing * (s / 16 - 1.5) + 2e-4 * u(rng)};
    in.x.push_back(offset + rel);
    in.v.push_back(Vec3<double>{vmax * u(rng), vmax * u(rng), vmax * u(rng)} + converge * rel);
    in.w.push_back({wmax * u(rng), wmax * u(rng), wmax * u(rng)});
  }
  return in;
}

template <class Real, class Exec>
struct System {
  Simulation<Real, Exec> sim;
  System(const Scene& s, Accumulation a, bool periodic, const Init& in) : sim(s) {
    if (periodic) {
      Domain<Real> d;
      for (int k = 0; k < 3; ++k) { d.lo[k] = 0; d.hi[k] = Real(kBox); d.periodic[k] = true; }
      sim.set_domain(d);
    }
    sim.set_accumulation(a);
    for (int i = 0; i < kN; ++i) sim.add_particle(0, in.x[i], in.v[i], in.w[i]);
    sim.setup();
  }
};

Scene scene(double e, double mu) {
  Scene s = test::basic_scene(kYoungs, e, mu, kDt);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("s", kR));
  return s;
}

double mass() { return 2500 * 4.0 / 3.0 * M_PI * kR * kR * kR; }

// Σ|m v_i| and Σ(|x_i × m v_i| + I|ω_i|) of the initial state: the scales drifts are measured in.
void scales(const HostParticles& h, double& p_scale, double& l_scale) {
  const double m = mass(), I = 0.4 * m * kR * kR;
  p_scale = l_scale = 0;
  for (std::size_t i = 0; i < h.n; ++i) {
    const Vec3<double> x{h.x(i, 0), h.x(i, 1), h.x(i, 2)}, v{h.v(i, 0), h.v(i, 1), h.v(i, 2)}, w{h.omega(i, 0), h.omega(i, 1), h.omega(i, 2)};
    p_scale += m * norm(v);
    l_scale += norm(cross(x, m * v)) + I * norm(w);
  }
}

double diff3(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

const Accumulation kModes[] = {Accumulation::HalfAtomic, Accumulation::HalfScatter, Accumulation::Full};

// Periodic box, e = 1, μ = 0.5 (friction and spin exchange on), random velocities and spins.
TYPED_TEST(Momentum, LinearMomentumConservedInPeriodicBox) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Init in = lattice(kBox / 4, {kBox / 2, kBox / 2, kBox / 2}, 0.5, 0.0, 300.0, 11);
  for (Accumulation a : kModes) {
    System<R, E> sys(scene(1.0, 0.5), a, true, in);
    double p_scale, l_scale;
    scales(sys.sim.host_particles(), p_scale, l_scale);
    const EnergyReport e0 = sys.sim.energy();
    double worst = 0;
    long contact_steps = 0;
    for (int k = 0; k < kSteps; ++k) {
      sys.sim.step();
      contact_steps += sys.sim.report().contacts;
      if ((k + 1) % 100 == 0) worst = std::max(worst, diff3(sys.sim.energy().momentum, e0.momentum) / p_scale);
    }
    std::printf("[measured] %s_%s %s periodic box: max |p - p0| / sum|p_i| = %.3e over %d steps (%ld contact-steps, %lld rebuilds)\n",
                test::backend_name<E>(), test::real_name<R>(), mode_name(a), worst, kSteps, contact_steps,
                (long long)sys.sim.report().rebuilds);
    EXPECT_EQ(sys.sim.accumulation(), a);
    EXPECT_GT(contact_steps, 1000) << "the gas must actually collide for the test to mean anything";
    EXPECT_LT(worst, 5e-15) << mode_name(a);
  }
}

// Free cluster (open domain) collapsing on itself, e = 1, μ = 0.5, off the origin so that the
// orbital part of L is large: linear and angular momentum (about the origin, spin included).
TYPED_TEST(Momentum, LinearAndAngularMomentumConservedInFreeCluster) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Init in = lattice(2.3e-3, {1e-2, -5e-3, 3e-3}, 0.2, -150.0, 300.0, 7);
  for (Accumulation a : kModes) {
    System<R, E> sys(scene(1.0, 0.5), a, false, in);
    double p_scale, l_scale;
    scales(sys.sim.host_particles(), p_scale, l_scale);
    const EnergyReport e0 = sys.sim.energy();
    double worst_p = 0, worst_l = 0, spin_exchange = 0;
    long contact_steps = 0;
    for (int k = 0; k < kSteps; ++k) {
      sys.sim.step();
      contact_steps += sys.sim.report().contacts;
      if ((k + 1) % 100 == 0) {
        const EnergyReport e = sys.sim.energy();
        worst_p = std::max(worst_p, diff3(e.momentum, e0.momentum) / p_scale);
        worst_l = std::max(worst_l, diff3(e.angular_momentum, e0.angular_momentum) / l_scale);
        spin_exchange = std::max(spin_exchange, std::fabs(e.kinetic_rotational - e0.kinetic_rotational) / e0.kinetic_rotational);
      }
    }
    std::printf("[measured] %s_%s %s free cluster: max |p - p0| / sum|p_i| = %.3e, max |L - L0| / sum(|x x p_i| + I|w_i|) = %.3e "
                "(%ld contact-steps, rotational KE changed by up to %.1f%%)\n",
                test::backend_name<E>(), test::real_name<R>(), mode_name(a), worst_p, worst_l, contact_steps, 100 * spin_exchange);
    EXPECT_GT(contact_steps, 1000);
    EXPECT_GT(spin_exchange, 0.01) << "friction must exchange spin for the angular check to mean anything";
    EXPECT_LT(worst_p, 5e-15) << mode_name(a);
    EXPECT_LT(worst_l, 5e-14) << mode_name(a);
  }
}

// Σ over pairs of 8/15 Y* sqrt(R*) δ^{5/2} (minimum image), plus kinetic energy.
double total_energy(const HostParticles& h, const EnergyReport& e) {
  const double ystar = effective_youngs(kYoungs, kNu, kYoungs, kNu), rstar = 0.5 * kR;
  double pe = 0;
  for (std::size_t i = 0; i < h.n; ++i)
    for (std::size_t j = i + 1; j < h.n; ++j) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        double d = h.x(i, k) - h.x(j, k);
        d -= kBox * std::floor(d / kBox + 0.5);
        d2 += d * d;
      }
      const double delta = 2 * kR - std::sqrt(d2);
      if (delta > 0) pe += 8.0 / 15.0 * ystar * std::sqrt(rstar) * std::pow(delta, 2.5);
    }
  return e.kinetic_translational + e.kinetic_rotational + pe;
}

// Periodic box, e = 1, μ = 0: total mechanical energy (including the Hertz spring energy of
// open contacts) stays within 3e-4 of its initial value over 2000 steps.
TYPED_TEST(Momentum, ElasticFrictionlessEnergyBounded) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Init in = lattice(kBox / 4, {kBox / 2, kBox / 2, kBox / 2}, 0.5, 0.0, 300.0, 11);
  for (Accumulation a : kModes) {
    System<R, E> sys(scene(1.0, 0.0), a, true, in);
    const double E0 = total_energy(sys.sim.host_particles(), sys.sim.energy());
    double worst = 0;
    long contact_steps = 0;
    for (int k = 0; k < kSteps; ++k) {
      sys.sim.step();
      contact_steps += sys.sim.report().contacts;
      if ((k + 1) % 20 == 0) worst = std::max(worst, std::fabs(total_energy(sys.sim.host_particles(), sys.sim.energy()) / E0 - 1));
    }
    std::printf("[measured] %s_%s %s elastic frictionless: max |E/E0 - 1| = %.3e over %d steps (%ld contact-steps)\n",
                test::backend_name<E>(), test::real_name<R>(), mode_name(a), worst, kSteps, contact_steps);
    EXPECT_GT(contact_steps, 1000);
    EXPECT_LT(worst, 3e-4) << mode_name(a);
  }
}

}  // namespace
}  // namespace tumbler
