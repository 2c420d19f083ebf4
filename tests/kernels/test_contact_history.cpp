// The tangential spring survives neighbour-list rebuilds (matched by partner id, also when the
// particles are reordered) and is reset when the contact opens.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "backends.hpp"
#include "kernels/simulation.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class ContactHistoryTest : public ::testing::Test {};
TYPED_TEST_SUITE(ContactHistoryTest, test::DoubleConfigs);

// Tangential force on the upper sphere (x component) while it slides slowly over a fixed one.
template <class Real, class Exec>
std::vector<double> sliding_force(bool rebuild_every_step, Accumulation acc) {
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.sort_particles = true;
  s.species.push_back(test::sphere_species("s", 1e-3));
  Simulation<Real, Exec> sim(s);
  sim.set_accumulation(acc);
  // Lower sphere created second so that sorting by cell may swap their indices.
  const double overlap = 2e-6;
  sim.add_particle(0, {0, 0, 2e-3 - overlap}, {1e-3, 0, 0});
  sim.add_particle(0, {0, 0, 0}, {0, 0, 0});
  sim.setup();
  std::vector<double> fx;
  for (int k = 0; k < 400; ++k) {
    if (rebuild_every_step) sim.force_rebuild();
    sim.step();
    // Keep both spheres on their paths: the upper one moves at constant velocity, the lower one
    // stays put (a prescribed kinematic test of the spring, not of dynamics).
    auto h = sim.host_particles();
    auto& p = sim.particles();
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
    auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.f);
    auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.omega);
    double f_upper = 0;
    for (int i = 0; i < 2; ++i) {
      const bool upper = h.id(i) == 0;
      hv(i, 0) = upper ? 1e-3 : 0; hv(i, 1) = 0; hv(i, 2) = 0;
      hx(i, 2) = upper ? 2e-3 - overlap : 0;
      if (!upper) { hx(i, 0) = 0; hx(i, 1) = 0; }
      hw(i, 0) = hw(i, 1) = hw(i, 2) = 0;
      if (upper) f_upper = hf(i, 0);
    }
    Kokkos::deep_copy(p.v, hv);
    Kokkos::deep_copy(p.x, hx);
    Kokkos::deep_copy(p.omega, hw);
    fx.push_back(f_upper);
  }
  return fx;
}

TYPED_TEST(ContactHistoryTest, SpringSurvivesForcedRebuilds) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  for (Accumulation acc : {Accumulation::HalfAtomic, Accumulation::Full}) {
    const auto base = sliding_force<R, E>(false, acc);
    const auto forced = sliding_force<R, E>(true, acc);
    // The spring builds up: the friction force opposes the sliding (negative x) and grows.
    EXPECT_LT(base.back(), 0.0);
    EXPECT_LT(base.back(), base[base.size() / 4]);
    // Continuity through rebuilds: identical force history whether or not the list is rebuilt
    // every step (1e-9 relative: only round-off from reordering may differ).
    double worst = 0;
    for (std::size_t k = 0; k < base.size(); ++k) worst = std::max(worst, std::fabs(base[k] - forced[k]));
    EXPECT_LE(worst, 1e-9 * std::fabs(base.back())) << "spring lost across rebuilds";
    // No jumps: consecutive forces change smoothly (the spring grows by k_t v dt per step).
    for (std::size_t k = 2; k < forced.size(); ++k)
      EXPECT_LE(std::fabs(forced[k] - forced[k - 1]), 2 * std::fabs(forced[1] - forced[0]) + 1e-12) << "jump at step " << k;
  }
}

TYPED_TEST(ContactHistoryTest, SpringResetsWhenContactOpens) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("s", 1e-3));
  Simulation<R, E> sim(s);
  // Glancing pass: touch, build a spring, separate.
  sim.add_particle(0, {-1e-3, 0, 1.999e-3}, {0.2, 0, 0});
  sim.add_particle(0, {0, 0, 0}, {0, 0, 0});
  sim.setup();
  sim.advance(30000);
  const RunState st = sim.state();
  EXPECT_EQ(sim.report().contacts, 0);
  EXPECT_TRUE(st.history.owner_id.empty()) << "a spring of an open contact was kept";
}

}  // namespace
}  // namespace tumbler
