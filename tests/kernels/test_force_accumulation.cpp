// The accumulation strategies (half list + atomics, half list + ScatterView, full list) give the
// same forces and torques to round-off on a dense random packing with friction and rotation, and
// the team policy of the row kernels gives what the range policy gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <cstdio>
#include <random>
#include <cstdlib>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class ForceAccumulationTest : public ::testing::Test {};
TYPED_TEST_SUITE(ForceAccumulationTest, test::AllConfigs);

template <class Real, class Exec>
HostParticles run_with(Accumulation acc, std::vector<double>& f_out, PairPolicy policy = PairPolicy::Range,
                       int team_size = 0, int vector_length = 0) {
  Scene s = test::basic_scene(1e6, 0.5, 0.4, 1e-5);
  s.numerics.pair_policy = policy;
  s.numerics.team_size = team_size;
  s.numerics.vector_length = vector_length;
  s.interaction_default.rolling_friction = 0.05;
  s.species.push_back(test::sphere_species("small", 1e-3));
  s.species.push_back(test::sphere_species("large", 2e-3));
  s.planes.push_back(test::floor_plane());
  Simulation<Real, Exec> sim(s);
  sim.set_accumulation(acc);
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1, 1);
  // Spheres on a lattice with jitter so that many overlap a little.
  int k = 0;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b)
      for (int c = 0; c < 5; ++c, ++k)
        sim.add_particle(k % 3 == 0 ? 1 : 0, {a * 2.6e-3 + 2e-4 * u(gen), b * 2.6e-3 + 2e-4 * u(gen), 1.5e-3 + c * 2.6e-3},
                         {0.05 * u(gen), 0.05 * u(gen), 0.05 * u(gen)}, {10 * u(gen), 10 * u(gen), 10 * u(gen)});
  sim.setup();
  // Five steps: the springs are in use, and no contact has yet opened or closed at a step
  // that round-off could shift (which would make the runs diverge legitimately).
  sim.advance(5);
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().f);
  auto t = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().torque);
  auto h = sim.host_particles();
  f_out.assign(6 * h.n, 0);
  for (std::size_t i = 0; i < h.n; ++i)
    for (int d = 0; d < 3; ++d) { f_out[6 * h.id(i) + d] = f(i, d); f_out[6 * h.id(i) + 3 + d] = t(i, d); }
  EXPECT_GT(sim.report().contacts, 100);
  return h;
}

TYPED_TEST(ForceAccumulationTest, StrategiesAgreeToRoundOff) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  std::vector<double> fa, fs, ff;
  run_with<R, E>(Accumulation::HalfAtomic, fa);
  run_with<R, E>(Accumulation::HalfScatter, fs);
  run_with<R, E>(Accumulation::Full, ff);
  double scale = 0;
  for (double v : fa) scale = std::max(scale, std::fabs(v));
  // Round-off of sums of ~12 terms in a different order, over 5 steps, relative to the largest
  // force/torque component: bounded by 12 ε per step, 5 steps: 7e-15 in double (ε = 1.1e-16) and
  // 3.6e-6 in float (ε = 6e-8); asserted below 1e-14 and 5e-6. Measured on Serial and OpenMP:
  // 2.9e-16 and 1.7e-7 (five steps do not let the stiff contacts amplify the difference).
  const double tol = (sizeof(R) == 8 ? 1e-14 : 5e-6) * scale;
  double worst_s = 0, worst_f = 0;
  for (std::size_t k = 0; k < fa.size(); ++k) {
    worst_s = std::max(worst_s, std::fabs(fs[k] - fa[k]) / scale);
    worst_f = std::max(worst_f, std::fabs(ff[k] - fa[k]) / scale);
  }
  std::printf("[measured] %s_%s: largest difference / largest component: scatter vs atomic %.2e, full vs half %.2e\n",
              test::backend_name<E>(), test::real_name<R>(), worst_s, worst_f);
  for (std::size_t k = 0; k < fa.size(); ++k) {
    EXPECT_NEAR(fs[k], fa[k], tol) << "scatter vs atomic, entry " << k;
    EXPECT_NEAR(ff[k], fa[k], tol) << "full vs half, entry " << k;
  }
}

// The team policy (rows of a team, a row's partners over vector lanes, the row's share reduced
// across lanes) against the range policy (a thread per row), in both accumulations it serves.
// Host backends run one lane per row and add in the range policy's order: the same bits where
// the range policy itself is deterministic (full list; the half list on Serial). Elsewhere
// (atomics on OpenMP, lanes on a GPU) the sums differ in order: round-off, bounded as above.
TYPED_TEST(ForceAccumulationTest, TeamPolicyMatchesRangePolicy) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const bool host = Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename E::memory_space>::accessible;
  for (Accumulation acc : {Accumulation::Full, Accumulation::HalfAtomic}) {
    std::vector<double> range, team, team_small;
    run_with<R, E>(acc, range);
    run_with<R, E>(acc, team, PairPolicy::Team);
    run_with<R, E>(acc, team_small, PairPolicy::Team, host ? 1 : 8, host ? 1 : 2);
    const bool same_bits = host && (acc == Accumulation::Full || test::backend_name<E>() == std::string("Serial"));
    double scale = 0, worst = 0;
    for (double v : range) scale = std::max(scale, std::fabs(v));
    for (std::size_t k = 0; k < range.size(); ++k)
      worst = std::max({worst, std::fabs(team[k] - range[k]) / scale, std::fabs(team_small[k] - range[k]) / scale});
    std::printf("[measured] %s_%s %s: team vs range, largest difference / largest component %.2e\n", test::backend_name<E>(),
                test::real_name<R>(), acc == Accumulation::Full ? "full" : "half_atomic", worst);
    const double tol = same_bits ? 0.0 : (sizeof(R) == 8 ? 1e-14 : 5e-6) * scale;
    for (std::size_t k = 0; k < range.size(); ++k) {
      EXPECT_NEAR(team[k], range[k], tol) << "entry " << k;
      EXPECT_NEAR(team_small[k], range[k], tol) << "entry " << k << " (smaller teams)";
    }
  }
}

// Team sizes and vector lengths outside what a backend can launch are refused with the key (a
// host backend runs teams of one row).
TEST(ForceAccumulation, RefusesBadTeamShapes) {
  for (auto [ts, vl] : {std::pair{0, 3}, std::pair{0, 64}, std::pair{-1, 0}, std::pair{2000, 0}, std::pair{2, 0}}) {
    Scene s = test::basic_scene(1e6, 0.5, 0.4, 1e-5);
    s.species.push_back(test::sphere_species("small", 1e-3));
    s.numerics.pair_policy = PairPolicy::Team;
    s.numerics.team_size = ts;
    s.numerics.vector_length = vl;
    try {
      Simulation<double, Kokkos::DefaultHostExecutionSpace> sim(s);
      ADD_FAILURE() << "team size " << ts << ", vector length " << vl << " accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(vl != 0 ? "[numerics].vector_length" : "[numerics].team_size"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace tumbler
