// Superquadric contact reuse ([numerics] contact_reuse; kernels/forces/superquadric_pair.hpp): a
// touching pair carries its last solve to first order while it moves little relative to its
// partner. Checked against solving every step on the same pair, and through a checkpoint.
#include <gtest/gtest.h>

#include <cmath>

#include "backends.hpp"
#include "core/exec_traits.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class ContactReuse : public ::testing::Test {};
TYPED_TEST_SUITE(ContactReuse, test::DoubleConfigs);

// Two 2:1 prolate ellipsoids (1.6 x 0.8 x 0.8 mm) overlapping by ~4 um along x, tilted, drifting
// past each other at 2 mm/s with a slow relative spin: a contact whose relative motion per step
// (dt = 1e-6 s) is ~2e-9 m, far below the reuse bound's 1e-4 x 0.8 mm = 8e-8 m.
Scene pair_scene(double reuse) {
  Scene s = test::basic_scene(1e7, 0.5, 0.3, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.contact_reuse = reuse;
  s.species.push_back(test::superquadric_species("prolate", 1.6e-3, 0.8e-3, 0.8e-3, 2));
  return s;
}

template <class R, class E>
void place_pair(Simulation<R, E, true>& sim) {
  const Quat<double> qa = quat_axis_angle(Vec3<double>{0, 0, 1}, 0.3);
  const Quat<double> qb = quat_axis_angle(Vec3<double>{0, 1, 1}, 0.7);
  sim.add_particle(0, {0, 0, 0}, {0, 0.001, 0}, {0, 0, 1.0}, qa);
  // Centre distance along x where the two touch, found by bisection on the solver, then 2 um closer.
  double lo = 1.0e-3, hi = 4.0e-3;
  const SuperquadricShape<double> sh{1.6e-3, 0.8e-3, 0.8e-3, 2, 2};
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    const auto c = superquadric_contact(sh, Vec3<double>{}, qa, sh, Vec3<double>{mid, 0, 0}, qb);
    (c.contact ? lo : hi) = mid;
  }
  sim.add_particle(0, {lo - 4e-6, 0, 0}, {0, -0.001, 0}, {0.5, 0, 0}, qb);
  sim.setup();
}

template <class R, class E>
Vec3<double> force_on_first(Simulation<R, E, true>& sim) {
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().f);
  auto id = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().id);
  const int i = id(0) == 0 ? 0 : 1;
  return {double(f(i, 0)), double(f(i, 1)), double(f(i, 2))};
}

// 100 steps with reuse and without (the pair pushes itself apart after ~140), the force on the first body compared at every step. The
// carried contact keeps the normal of its last solve: its error is ~ motion / R* radians, with
// motion <= 16 steps x 2e-9 m and R* ~ 0.4 mm, ~1e-4 of the force at most; the overlap error is
// second order (~1e-13 m of ~4e-6 m). Measured 4.1e-5 of |F|; bound 1e-4. Most evaluations are carried (15 of 16
// between solves).
TYPED_TEST(ContactReuse, ACarriedContactMatchesTheSolveEveryStep) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Simulation<R, E, true> solved(pair_scene(0)), carried(pair_scene(1e-4));
  place_pair(solved);
  place_pair(carried);
  double worst = 0;
  for (int n = 0; n < 100; ++n) {
    solved.step();
    carried.step();
    const Vec3<double> a = force_on_first(solved), b = force_on_first(carried);
    ASSERT_GT(norm(a), 1e-5) << "the pair must stay in contact, step " << n;
    worst = std::max(worst, norm(a - b) / norm(a));
  }
  EXPECT_LT(worst, 1e-4);  // measured 4.1e-5
  EXPECT_GT(worst, 0.0);  // the carried forces are not the solved ones bit for bit
  const StepReport& r = carried.report();
  EXPECT_EQ(solved.report().contact_reuses, 0);
  // 101 evaluations (set-up and 100 steps), at most 16 carried after each solve.
  EXPECT_GT(r.contact_reuses, 70);
  EXPECT_LE(r.contact_reuses, 101 * 16 / 17 + 1);
}

// A pair that slides fast relative to the bound solves every step: 0.5 m/s x 1e-6 s = 5e-7 m a
// step, above 1e-4 x 0.8 mm.
TYPED_TEST(ContactReuse, AFastPairSolvesEveryStep) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = pair_scene(1e-4);
  Simulation<R, E, true> sim(s);
  sim.add_particle(0, {0, 0, 0}, {0, 0.25, 0}, {}, {});
  sim.add_particle(0, {3.2e-3 - 2e-6, 0, 0}, {0, -0.25, 0}, {}, {});  // touching at their tips, long axes along x
  sim.setup();
  for (int n = 0; n < 50; ++n) {
    sim.step();
    ASSERT_EQ(sim.report().contacts, 1) << "step " << n;
  }
  EXPECT_EQ(sim.report().contact_reuses, 0);
}

// The carried solve is part of the state: a run restored from a mid-run state() goes on exactly
// as the run it came from (Serial: one order of operations; other backends to round-off).
TYPED_TEST(ContactReuse, TheCarriedSolveSurvivesACheckpoint) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Simulation<R, E, true> straight(pair_scene(1e-4));
  place_pair(straight);
  for (int n = 0; n < 37; ++n) straight.step();  // mid-way between two solves
  Simulation<R, E, true> resumed(pair_scene(1e-4));
  resumed.restore(straight.state());
  for (int n = 0; n < 100; ++n) { straight.step(); resumed.step(); }
  const HostParticles a = straight.host_particles(), b = resumed.host_particles();
  const double tol = exec_is_serial<E>() ? 0.0 : 1e-12;
  for (std::size_t i = 0; i < a.n; ++i)
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(a.x(i, d), b.x(i, d), tol * 1e-3);
      EXPECT_NEAR(a.v(i, d), b.v(i, d), tol);
    }
  EXPECT_GT(resumed.report().contact_reuses, 50);  // the resumed run carries from the restored solve
}

}  // namespace
}  // namespace tumbler
