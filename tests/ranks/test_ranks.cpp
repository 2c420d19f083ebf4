// A run divided among ranks (kernels/engine/detail/stepper_ranks.hpp), run by ctest under
// mpiexec on 1 to 4 ranks, on Serial and OpenMP (one thread a rank: the ranks share two cores).
// Every rank also runs the same scene alone (a one-rank Comm), the reference:
//  - a pair pressed together across the cut between two ranks, sliding so that its contact and
//    one of its particles cross the cut while it touches: the trajectory of the one-rank run to
//    round-off, its tangential spring carried through the migration (no touching pair lost);
//    spheres, and ellipsoids (whose pair state also holds the Newton warm start);
//  - a cloud of frictional spheres in free space, colliding as it spreads through the boxes of
//    every rank: linear and angular momentum conserved to round-off, every id present exactly
//    once at every check, migration both ways over at least 20 rebuilds, the one-rank run's
//    state reproduced to round-off while the two have not yet diverged;
//  - a checkpoint gathered on P ranks resumes on these ranks and on one, where it left off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "backends.hpp"
#include "core/comm.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class Ranks : public ::testing::Test {};
struct Names {
  template <class T>
  static std::string GetName(int) { return std::string(test::backend_name<typename T::execution_space>()) + "_" + test::real_name<typename T::real_type>(); }
};
TYPED_TEST_SUITE(Ranks, test::DoubleConfigs, Names);

std::shared_ptr<const Comm> everyone() { return world(); }

// Two boxes cut at x = cut (ranks 0 and 1); further ranks own boxes far away (empty).
Decomposition cut_at(double cut, int ranks) {
  Decomposition d;
  const double inf = 1e300;
  for (int r = 0; r < ranks; ++r) {
    RankBox b;
    b.lo = {-inf, -inf, -inf};
    b.hi = {inf, inf, inf};
    if (r == 0) b.hi[0] = cut;
    else if (r == 1) { b.lo[0] = cut; if (ranks > 2) b.hi[1] = 1.0; }
    else { b.lo[0] = cut; b.lo[1] = 1.0 + double(r - 2); if (r + 1 < ranks) b.hi[1] = 1.0 + double(r - 1); }
    d.boxes.push_back(b);
  }
  return d;
}

// Largest difference of positions (m), velocities (m/s) and spins between two id-ordered copies.
struct Gap {
  double x = 0, v = 0, w = 0;
};
Gap difference(const HostParticles& a, const HostParticles& b) {
  Gap g;
  EXPECT_EQ(a.n, b.n);
  for (std::size_t i = 0; i < std::min(a.n, b.n); ++i) {
    EXPECT_EQ(a.id(i), b.id(i));
    for (int d = 0; d < 3; ++d) {
      g.x = std::max(g.x, std::abs(a.x(i, d) - b.x(i, d)));
      g.v = std::max(g.v, std::abs(a.v(i, d) - b.v(i, d)));
      g.w = std::max(g.w, std::abs(a.omega(i, d) - b.omega(i, d)));
    }
  }
  return g;
}

// Two soft particles (E = 0.1 MPa: a contact of ~2.4 ms) meeting head-on along x at 0.05 m/s
// just beside the cut at x = 0, while the pair drifts at +vx and slides (particle 0 spins about
// z, particle 1 moves in z): particle 0 starts at x = -0.7 r and crosses the cut while they touch.
template <class Real, class Exec, bool SQ>
void pair_across_the_cut(double vx) {
  Scene s = test::basic_scene(1e5, 0.5, 0.5, 5e-6);
  s.simulation.gravity = {0, 0, 0};
  const double r = 1e-3;
  if (SQ) s.species.push_back(test::superquadric_species("rod", 1.2e-3, 0.8e-3, 0.8e-3));
  else s.species.push_back(test::sphere_species("ball", r));
  const double reach = SQ ? 1.2e-3 : r;  // the contact along x
  const double half = reach * 0.999;
  auto add = [&](Simulation<Real, Exec, SQ>& sim) {
    sim.add_particle(0, {-half + 0.3 * r, 0, 0}, {vx + 0.025, 0.0, 0.0}, {0, 0, 20});
    sim.add_particle(0, {half + 0.3 * r, 0.05 * r, 0}, {vx - 0.025, 0.0, 0.01});
  };
  Simulation<Real, Exec, SQ> alone(s), ranks(s);
  ranks.set_comm(everyone());
  ranks.fix_decomposition(cut_at(0.0, everyone()->size()));
  // On several ranks every rank adds both; each keeps what its box holds.
  add(alone);
  add(ranks);
  alone.setup();
  ranks.setup();
  double worst = 0;
  bool crossed = false;
  for (int chunk = 0; chunk < 40; ++chunk) {
    alone.advance(10);
    ranks.advance(10);
    const HostParticles a = in_id_order(alone.host_particles()), b = in_id_order(ranks.host_particles());
    ASSERT_EQ(b.n, 2u);
    const Gap g = difference(a, b);
    worst = std::max({worst, g.x / r, g.v / std::abs(vx)});
    const bool touching = alone.report().contacts > 0;
    EXPECT_EQ(ranks.report().contacts > 0, touching) << "chunk " << chunk;
    crossed = crossed || (touching && a.x(0, 0) > 0);
  }
  EXPECT_TRUE(crossed) << "particle 0 must cross the cut while the pair touches";
  // The two runs evaluate the pair from the same inputs (measured: the same bits on 2 to 4
  // ranks); the bound leaves room for round-off of a different order of adds.
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(ranks.report().history_lost, 0);
  EXPECT_EQ(alone.report().history_lost, 0);
  if (ranks.distributed()) {
    double moved = double(ranks.traffic().particles_sent);
    everyone()->sum(&moved, 1);
    EXPECT_GE(moved, 1.0) << "particle 0 must migrate";
  }
}

TYPED_TEST(Ranks, SpherePairAcrossTheCutMatchesOneRank) {
  pair_across_the_cut<typename TypeParam::real_type, typename TypeParam::execution_space, false>(0.6);
}

TYPED_TEST(Ranks, EllipsoidPairAcrossTheCutMatchesOneRank) {
  pair_across_the_cut<typename TypeParam::real_type, typename TypeParam::execution_space, true>(0.6);
}

// A cloud of 400 spheres (1 mm) in a 3 cm cube, random velocities of 0.3 m/s, no gravity, no
// walls, friction 0.5 and restitution 0.5: it collides and spreads.
Scene cloud_scene(std::int64_t count) {
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 2e-6);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("ball", 1e-3, count));
  s.insertion.region.kind = RegionSpec::Kind::Box;
  s.insertion.region.lo = {-0.015, -0.015, -0.015};
  s.insertion.region.hi = {0.015, 0.015, 0.015};
  s.insertion.velocity = {0, 0, 0};
  s.insertion.batch_size = count;
  s.insertion.every_steps = 1000000000;
  return s;
}

template <class Real, class Exec>
void give_random_velocities(Simulation<Real, Exec, false>& sim, unsigned seed) {
  // Velocities by id, so that every rank count draws the same ones.
  auto& p = sim.particles();
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto id = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.id);
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  for (int i = 0; i < sim.owned(); ++i) {
    std::mt19937_64 g(seed + unsigned(id(i)));
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    // Towards the centre, plus noise: the cloud collides before it spreads.
    for (int d = 0; d < 3; ++d) v(i, d) = Real(-40.0 * x(i, d) + u(g));
  }
  Kokkos::deep_copy(p.v, v);
}

TYPED_TEST(Ranks, CloudConservesMomentumAndEveryParticle) {
  using Real = typename TypeParam::real_type;
  using Exec = typename TypeParam::execution_space;
  const Scene s = cloud_scene(400);
  Simulation<Real, Exec, false> alone(s), ranks(s);
  ranks.set_comm(everyone());
  alone.setup();
  ranks.setup();
  give_random_velocities(alone, 11);
  give_random_velocities(ranks, 11);
  alone.force_rebuild();
  ranks.force_rebuild();
  const EnergyReport e0 = ranks.energy();
  const EnergyReport a0 = alone.energy();
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(e0.momentum[d], a0.momentum[d], 1e-15);
  // Momentum scale: sum of m |v| (m 1.05e-5 kg, |v| ~ 0.1 m/s).
  double scale = 0;
  {
    const HostParticles h = ranks.host_particles();
    const double m = ranks.tables().species[0].mass;
    for (std::size_t i = 0; i < h.n; ++i) scale += m * std::sqrt(h.v(i, 0) * h.v(i, 0) + h.v(i, 1) * h.v(i, 1) + h.v(i, 2) * h.v(i, 2));
  }
  double worst_p = 0, worst_l = 0, early_gap = 0;
  for (int chunk = 0; chunk < 30; ++chunk) {
    ranks.advance(200);
    alone.advance(200);
    const HostParticles h = in_id_order(ranks.host_particles());
    ASSERT_EQ(h.n, 400u);
    std::set<std::int64_t> ids;
    for (std::size_t i = 0; i < h.n; ++i) ids.insert(h.id(i));
    ASSERT_EQ(ids.size(), 400u) << "a particle is duplicated";
    EXPECT_EQ(*ids.begin(), 0);
    EXPECT_EQ(*ids.rbegin(), 399);
    const EnergyReport e = ranks.energy();
    for (int d = 0; d < 3; ++d) {
      worst_p = std::max(worst_p, std::abs(e.momentum[d] - e0.momentum[d]) / scale);
      worst_l = std::max(worst_l, std::abs(e.angular_momentum[d] - e0.angular_momentum[d]) / (scale * 0.015));
    }
    if (chunk < 3) early_gap = std::max(early_gap, difference(in_id_order(alone.host_particles()), h).x / 1e-3);
  }
  // Round-off of 6000 steps of pair forces: measured 0.6-3e-16 (linear) and 3.4e-15 (angular,
  // as on one rank) of the momentum scale on 1-4 ranks.
  EXPECT_LT(worst_p, 1e-14);
  EXPECT_LT(worst_l, 3e-14);
  // The first 600 steps against one rank's run: measured the same bits, or 1e-17 radii.
  EXPECT_LT(early_gap, 1e-12);
  EXPECT_EQ(ranks.report().history_lost, 0);
  EXPECT_GT(ranks.report().history_carried, 2000);  // measured 2899 touching pairs carried
  // Touching pairs carried through the rebuilds: as many as on one rank (measured equal).
  EXPECT_NEAR(double(ranks.report().history_carried), double(alone.report().history_carried), 0.01 * double(alone.report().history_carried));
  EXPECT_GE(ranks.report().rebuilds, 20);
  if (ranks.distributed()) {
    // Every rank both sent and received migrants (the cloud spreads through every box).
    std::vector<double> sent(std::size_t(everyone()->size()), 0.0), got(sent);
    sent[std::size_t(everyone()->rank())] = double(ranks.traffic().particles_sent);
    got[std::size_t(everyone()->rank())] = double(ranks.traffic().particles_received);
    everyone()->sum(sent.data(), int(sent.size()));
    everyone()->sum(got.data(), int(got.size()));
    for (std::size_t r = 0; r < sent.size(); ++r) {
      EXPECT_GT(sent[r], 0) << "rank " << r;
      EXPECT_GT(got[r], 0) << "rank " << r;
    }
  }
}

TYPED_TEST(Ranks, CheckpointResumesOnTheseRanksAndOnOne) {
  using Real = typename TypeParam::real_type;
  using Exec = typename TypeParam::execution_space;
  const Scene s = cloud_scene(300);
  Simulation<Real, Exec, false> first(s);
  first.set_comm(everyone());
  first.setup();
  give_random_velocities(first, 5);
  first.force_rebuild();
  first.advance(1500);
  const RunState st = first.state();  // gathered: every particle, every open contact once
  ASSERT_EQ(st.particles.n, 300u);
  // On these ranks, and on one.
  Simulation<Real, Exec, false> again(s), one(s);
  again.set_comm(everyone());
  again.restore(st);
  one.restore(st);
  first.advance(300);
  again.advance(300);
  one.advance(300);
  const HostParticles f = in_id_order(first.host_particles());
  const Gap ga = difference(f, in_id_order(again.host_particles()));
  const Gap go = difference(f, in_id_order(one.host_particles()));
  // The resumed runs may add in another order than the run that wrote the checkpoint: round-off
  // (measured: the same bits after 300 steps, on 1 to 4 ranks).
  EXPECT_LT(ga.x / 1e-3, 1e-12);
  EXPECT_LT(go.x / 1e-3, 1e-12);
  EXPECT_EQ(again.report().history_lost, 0);
  EXPECT_EQ(one.report().history_lost, 0);
  EXPECT_EQ(again.step_index(), first.step_index());
}

}  // namespace
}  // namespace tumbler

int main(int argc, char** argv) {
  tumbler::mpi_start(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  // Only the first rank prints the results.
  if (tumbler::world()->rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  tumbler::initialize_kokkos(-1, tumbler::world()->size() > 1);  // OMP_NUM_THREADS (ctest: 1 a rank)
  const int rc = RUN_ALL_TESTS();
  Kokkos::finalize();
  // Every rank's verdict: a failure on any rank fails the test on all.
  const double failed = tumbler::world()->max(rc != 0 ? 1.0 : 0.0);
  tumbler::mpi_stop();
  return failed > 0.5 ? 1 : 0;
}
