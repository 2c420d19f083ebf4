// The tangential spring survives neighbour-list rebuilds (matched by partner id, also when the
// particles are reordered, including reorders that swap the two particles of a touching pair)
// and is reset when the contact opens. Flowing drums of spheres and of ellipsoids lose no
// touching pair's history over many sorted rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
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

// A sliding pair whose particles swap indices at rebuilds, with a sustained tangential force.
// Prescribed kinematics (positions and velocities reset every step): the two spheres touch along
// the normal (1, 0, -1)/sqrt(2) (A upper left, B lower right) with a fixed overlap, and translate
// together along +z at U = 2 m/s through a grid anchored by a fixed third sphere out of reach
// (the grid's origin is the particles' lower corner, and this one stays there; it also puts a
// cell boundary between A's and B's x, so that in one z row A is the first). The cell
// sort orders by (z, y, x) cell: while both are in one z row A comes first (smaller x); when A has
// crossed into the next row and B not yet, B comes first. B spins at 1 rad/s about y, so the
// surfaces slide at 1 mm/s: the spring saturates after ~750 steps (mu F_n / k_t over v_t dt, measured) and
// the friction force then stays at the Coulomb limit mu F_n exactly. A lost spring would drop it
// to the damping part alone, gamma_t v_t ~ 0.1 mu F_n, for hundreds of steps.
struct SwapRun {
  std::vector<double> ft;  // |tangential force on A| per step
  std::vector<Vec3<double>> ft_dir;  // its direction
  int owner_swaps = 0;     // steps after which the pair's state was held by the other particle
  double coulomb = 0;      // mu |F_n| (constant: fixed overlap, no normal velocity)
  int swaps = 0;           // steps after which A's and B's index order had changed
  std::int64_t lost = -1, carried = 0, rebuilds = 0;
  int last_owner = -1;
};

template <class Real, class Exec>
SwapRun swapping_pair(Accumulation acc) {
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.sort_particles = true;
  s.numerics.skin = 2e-4;
  s.species.push_back(test::sphere_species("s", 1e-3));
  Simulation<Real, Exec> sim(s);
  sim.set_accumulation(acc);
  const double overlap = 2e-6, c = (2e-3 - overlap) / std::sqrt(2.0), U = 2.0, wb = 1.0, dt = 1e-6;
  const Vec3<double> a0{0, 0, 0}, b0{c, 0, -c};
  sim.add_particle(0, a0, {0, 0, U});                  // id 0: A
  sim.add_particle(0, b0, {0, 0, U}, {0, wb, 0});      // id 1: B
  sim.add_particle(0, {-4.5e-3, 0, -4e-3}, {0, 0, 0});  // id 2: anchors the grid's origin
  sim.setup();
  SwapRun out;
  int prev_order = -1;
  for (int k = 0; k < 4000; ++k) {
    sim.force_rebuild();
    sim.step();
    auto& p = sim.particles();
    auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.id);
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
    auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.omega);
    auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.f);
    const double z = U * dt * double(k + 1);
    int ia = -1, ib = -1;
    for (int i = 0; i < 3; ++i) {
      if (hid(i) == 0) ia = i;
      if (hid(i) == 1) ib = i;
    }
    // The normal as the step saw it (the contact force moves the pair by ~dt^2 F/m within a step).
    const Vec3<double> n = normalized(Vec3<double>{double(hx(ia, 0) - hx(ib, 0)), double(hx(ia, 1) - hx(ib, 1)), double(hx(ia, 2) - hx(ib, 2))});
    for (int i = 0; i < 3; ++i) {
      const std::int64_t id = hid(i);
      const Vec3<double> x0 = id == 0 ? a0 : id == 1 ? b0 : Vec3<double>{-4.5e-3, 0, -4e-3};
      const double moving = id == 2 ? 0.0 : 1.0;
      hx(i, 0) = Real(x0.x); hx(i, 1) = Real(x0.y); hx(i, 2) = Real(x0.z + moving * z);
      hv(i, 0) = 0; hv(i, 1) = 0; hv(i, 2) = Real(moving * U);
      hw(i, 0) = 0; hw(i, 1) = Real(id == 1 ? wb : 0.0); hw(i, 2) = 0;
    }
    const Vec3<double> fa{double(hf(ia, 0)), double(hf(ia, 1)), double(hf(ia, 2))};
    const double fn = dot(fa, n);
    out.ft.push_back(norm(fa - fn * n));
    out.ft_dir.push_back(normalized(fa - fn * n));
    // Which particle holds the pair's state (a half list by cell hands it over as the pair
    // crosses cell rows; a half list by id never does).
    const RunState st = sim.state();
    for (std::size_t c = 0; c < st.history.owner_id.size(); ++c) {
      if (st.history.partner_id[c] < 0 || acc == Accumulation::Full) continue;
      const int owner = int(st.history.owner_id[c]);
      if (out.last_owner >= 0 && owner != out.last_owner) out.owner_swaps += 1;
      out.last_owner = owner;
    }
    out.coulomb = 0.5 * std::fabs(fn);
    const int order = ia < ib ? 0 : 1;
    if (prev_order >= 0 && order != prev_order) out.swaps += 1;
    prev_order = order;
    Kokkos::deep_copy(p.v, hv);
    Kokkos::deep_copy(p.x, hx);
    Kokkos::deep_copy(p.omega, hw);
  }
  out.lost = sim.report().history_lost;
  out.carried = sim.report().history_carried;
  out.rebuilds = sim.report().rebuilds;
  return out;
}

TYPED_TEST(ContactHistoryTest, SlidingPairKeepsItsSpringWhenASortSwapsItsIndices) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  std::vector<double> reference;
  for (Accumulation acc : {Accumulation::HalfAtomic, Accumulation::HalfScatter, Accumulation::Full}) {
    const SwapRun r = swapping_pair<R, E>(acc);
    // The test only means something if the sort did swap the pair (at least twice).
    ASSERT_GE(r.swaps, 2) << "no index swap happened";
    EXPECT_EQ(r.lost, 0) << "touching pairs lost their history at rebuilds";
    EXPECT_GE(r.carried, r.rebuilds - 1);
    // Saturated by step 1000 (~750 steps needed); from there on the force is the Coulomb limit at
    // every step, to round-off (1e-9 relative: the cap is a rescaling of the spring force).
    double worst = 0;
    for (std::size_t k = 1000; k < r.ft.size(); ++k) worst = std::max(worst, std::fabs(r.ft[k] - r.coulomb) / r.coulomb);
    EXPECT_LE(worst, 1e-9) << "friction force left the Coulomb limit (spring lost at a swap?)";
    // The spheres-only half lists take owners by cell: the pair's state changed hands, and came
    // across negated (a spring taken with the wrong sign would turn the friction force round,
    // leaving its size at the limit): its direction holds to round-off once saturated.
    if (acc != Accumulation::Full) {
      EXPECT_GE(r.owner_swaps, 2) << "the pair never changed owner";
    }
    double turn = 0;
    for (std::size_t k = 1000; k < r.ft_dir.size(); ++k) turn = std::max(turn, 1.0 - dot(r.ft_dir[k], r.ft_dir[1000]));
    EXPECT_LE(turn, 1e-12) << "the friction force turned (a spring carried with the wrong sign?)";
    // Half and full lists: the same forces after every sort (1e-12 relative: summation order).
    if (reference.empty()) reference = r.ft;
    for (std::size_t k = 0; k < r.ft.size(); ++k)
      ASSERT_NEAR(r.ft[k], reference[k], 1e-12 * r.coulomb) << "step " << k;
  }
}

// A flowing drum over many rebuilds with the sort on: no touching pair loses its history.
template <class Real, class Exec, bool SQ>
Scene flowing_drum_scene() {
  // Soft beads (E = 5 MPa, dt = 2e-5 s is 0.11 of their Rayleigh time), a drum turning from the
  // start so that the bed flows while it forms.
  Scene s = test::basic_scene(5e6, 0.5, 0.4, 2e-5);
  s.numerics.sort_particles = true;
  if (SQ) {
    s.species.push_back(test::superquadric_species("prolate", 1.0e-3, 2.0e-3, 1.0e-3));
    s.species.push_back(test::sphere_species("small", 1.0e-3));
    s.species.back().count = 40;
    s.species.front().count = 120;
  } else {
    s.species.push_back(test::sphere_species("small", 1.0e-3, 300));
    s.species.push_back(test::sphere_species("large", 1.5e-3, 100));
  }
  s.drum.enabled = true;
  s.drum.center = {0, 0, 0};
  s.drum.axis = {0, 1, 0};
  s.drum.radius = 0.02;
  s.drum.length = 0.01;  // 7 cm^3 of drum for 1.4-1.9 cm^3 of particles
  s.drum.mantle_material = s.drum.end_material = "glass";
  s.drum.angular_velocity = 2 * M_PI;
  s.drum.start_time = 0;
  s.insertion.region.kind = RegionSpec::Kind::Cylinder;
  s.insertion.region.center = {0, 0, 0};
  s.insertion.region.axis = {0, 1, 0};
  s.insertion.region.radius = 0.017;
  s.insertion.region.length = 0.008;
  s.insertion.batch_size = SQ ? 40 : 100;
  s.insertion.every_steps = 1500;
  return s;
}
template <class Real, class Exec, bool SQ>
StepReport flowing_drum() {
  Simulation<Real, Exec, SQ> sim(flowing_drum_scene<Real, Exec, SQ>());
  sim.setup();
  sim.advance(SQ ? 14000 : 15000);
  return sim.report();
}

TYPED_TEST(ContactHistoryTest, FlowingSphereDrumLosesNoHistory) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const StepReport r = flowing_drum<R, E, false>();
  EXPECT_GE(r.rebuilds, 20);
  EXPECT_GT(r.history_carried, 100 * r.rebuilds / 10);
  EXPECT_EQ(r.history_lost, 0);
  std::printf("spheres: %lld rebuilds, %lld touching histories carried, %lld lost\n", (long long)r.rebuilds,
              (long long)r.history_carried, (long long)r.history_lost);
}

TYPED_TEST(ContactHistoryTest, FlowingEllipsoidDrumLosesNoHistory) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const StepReport r = flowing_drum<R, E, true>();
  EXPECT_GE(r.rebuilds, 20);
  EXPECT_GT(r.history_carried, 10 * r.rebuilds);
  EXPECT_EQ(r.history_lost, 0);
  EXPECT_EQ(r.pool_overflows, 0);
  std::printf("ellipsoids: %lld rebuilds, %lld touching histories carried, %lld lost, %lld solves, %.2f iterations per solve\n",
              (long long)r.rebuilds, (long long)r.history_carried, (long long)r.history_lost, (long long)r.newton_solves,
              double(r.newton_iterations) / double(std::max<std::int64_t>(1, r.newton_solves)));
}

// The ellipsoid drum keeps the compact pool (the spring and the multiplier, 4 columns); the same
// drum with a blocky species that never enters keeps the full one (the warm start's two points
// too, 10 columns). The ellipsoid solve starts from the multiplier alone, so both runs are the
// same run, bit for bit, and a checkpoint of either layout resumes in the other without a change.
TYPED_TEST(ContactHistoryTest, EllipsoidPoolLayoutsAreTheSameRunAndResumeAcross) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  // Full lists: each particle sums its own forces in list order, so OpenMP runs repeat bit for bit
  // too (atomic accumulation would not).
  Scene compact = flowing_drum_scene<R, E, true>();
  compact.numerics.accumulation = Accumulation::Full;
  Scene full = compact;
  full.species.push_back(test::superquadric_species("blocky", 1.2e-3, 1.2e-3, 1.2e-3, 3));
  auto positions = [](const Simulation<R, E, true>& sim) {
    const HostParticles h = sim.host_particles();
    std::vector<double> v;
    for (std::size_t i = 0; i < h.n; ++i)
      for (int d = 0; d < 3; ++d) v.push_back(double(h.x(i, d)));
    return v;
  };
  Simulation<R, E, true> a(compact), b(full);
  a.setup();
  b.setup();
  a.advance(6000);
  b.advance(6000);
  EXPECT_EQ(a.history_width(), 11);
  EXPECT_EQ(b.history_width(), 11);
  ASSERT_GT(a.report().contacts, 20);
  EXPECT_EQ(positions(a), positions(b)) << "the two pool layouts ran apart";
  // Across layouts: the compact state goes on in a full engine and the full state in a compact one.
  Simulation<R, E, true> a_in_full(full), b_in_compact(compact);
  a_in_full.restore(a.state());
  b_in_compact.restore(b.state());
  a.advance(3000);
  a_in_full.advance(3000);
  b_in_compact.advance(3000);
  EXPECT_EQ(positions(a_in_full), positions(a));
  EXPECT_EQ(positions(b_in_compact), positions(a));
  EXPECT_EQ(a_in_full.report().history_lost, 0);
}

}  // namespace
}  // namespace tumbler
