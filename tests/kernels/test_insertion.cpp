// Insertion (kernels/engine/insertion.cpp and the engine's batches): particles are placed without
// overlapping anything, inside the region; a single batch that cannot fit is an error with the
// numbers; a batch that fits only in part places that part and the rest comes with later
// batches, until every particle of the scene is in; a region with no room at all is an error.
// Particles that grow in place ([insertion] grow_from) are placed small and reach full size in
// the contact geometry: pairs come into contact as they grow (lists and separation bounds follow
// the size), a bed too dense to place at full size is grown without deep overlaps, and a run
// stopped while they grow goes on as the run it came from.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backends.hpp"
#include "core/error.hpp"
#include "kernels/engine/insertion.hpp"
#include "core/exec_traits.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

InsertionSpec box_region(double half) {
  InsertionSpec ins;
  ins.region.kind = RegionSpec::Kind::Box;
  ins.region.lo = {-half, -half, -half};
  ins.region.hi = {half, half, half};
  ins.max_attempts = 200;
  return ins;
}

// Every placed sphere lies inside the box and overlaps no other one and no existing one.
void expect_disjoint_inside(const std::vector<PlacedParticle>& placed, const std::vector<double>& radius,
                            const std::vector<std::array<double, 4>>& existing, double half) {
  for (std::size_t a = 0; a < placed.size(); ++a) {
    const double ra = radius[placed[a].species];
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(placed[a].x[k] - ra, -half - 1e-15);
      EXPECT_LE(placed[a].x[k] + ra, half + 1e-15);
    }
    for (std::size_t b = a + 1; b < placed.size(); ++b) {
      const double d = std::hypot(placed[a].x[0] - placed[b].x[0], placed[a].x[1] - placed[b].x[1], placed[a].x[2] - placed[b].x[2]);
      EXPECT_GE(d, ra + radius[placed[b].species]) << a << " " << b;
    }
    for (const auto& e : existing) {
      const double d = std::hypot(placed[a].x[0] - e[0], placed[a].x[1] - e[1], placed[a].x[2] - e[2]);
      EXPECT_GE(d, ra + e[3]);
    }
  }
}

TEST(PlaceParticles, FitsWhenThereIsRoom) {
  // 50 spheres of 1 mm and 10 of 2 mm in a 2 cm box: bounding-sphere fill 0.015.
  const std::vector<double> radius{1e-3, 2e-3};
  std::vector<int> todo(50, 0);
  todo.insert(todo.end(), 10, 1);
  SplitMix64 rng{7};
  const auto placed = place_particles(box_region(0.01), todo, radius, {}, rng, "test");
  ASSERT_EQ(placed.size(), todo.size());
  expect_disjoint_inside(placed, radius, {}, 0.01);
}

TEST(PlaceParticles, ASingleBatchThatCannotFitIsAnErrorWithTheNumbers) {
  // 2,000 spheres of 1 mm in a 1 cm box: their bounding spheres would fill 1.05 of it.
  const std::vector<double> radius{1e-3};
  const std::vector<int> todo(2000, 0);
  SplitMix64 rng{7};
  try {
    place_particles(box_region(0.005), todo, radius, {}, rng, "scene.toml [insertion]");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("scene.toml [insertion]"), std::string::npos) << m;
    EXPECT_NE(m.find("cannot hold"), std::string::npos) << m;
    EXPECT_NE(m.find("of 2000 particles"), std::string::npos) << m;
    EXPECT_NE(m.find("fill fraction"), std::string::npos) << m;
    EXPECT_NE(m.find("smaller batches"), std::string::npos) << m;  // what to do
  }
}

TEST(PlaceParticles, PartialPlacementKeepsWhatFitsAndEveryParticleGetsItsTries) {
  const std::vector<double> radius{1e-3, 3e-3};
  std::vector<int> todo(400, 0);
  todo.insert(todo.end(), 40, 1);
  SplitMix64 rng{11};
  const auto placed = place_particles(box_region(0.006), todo, radius, {}, rng, "test", true);
  ASSERT_GT(placed.size(), 0u);
  ASSERT_LT(placed.size(), todo.size());
  expect_disjoint_inside(placed, radius, {}, 0.006);
  // A large particle that found no spot does not stop the small ones behind it.
  int small = 0;
  for (const auto& p : placed) small += p.species == 0;
  EXPECT_GT(small, 0);
}

TEST(PlaceParticles, PartialPlacementAvoidsExistingParticles) {
  const std::vector<double> radius{1e-3};
  std::vector<std::array<double, 4>> existing;
  for (int i = -2; i <= 2; ++i) existing.push_back({i * 2e-3, 0, 0, 1e-3});
  SplitMix64 rng{5};
  const auto placed = place_particles(box_region(0.005), std::vector<int>(300, 0), radius, existing, rng, "test", true);
  ASSERT_GT(placed.size(), 0u);
  expect_disjoint_inside(placed, radius, existing, 0.005);
}

TEST(PlaceParticles, AFullRegionIsAnError) {
  // The region (a 4 mm box) is taken by one 2 mm sphere at its centre: no 1 mm sphere fits.
  const std::vector<double> radius{1e-3};
  const std::vector<std::array<double, 4>> existing{{0, 0, 0, 2e-3}};
  SplitMix64 rng{3};
  try {
    place_particles(box_region(0.002), std::vector<int>(10, 0), radius, existing, rng, "scene.toml [insertion]", true);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("full"), std::string::npos) << m;
    EXPECT_NE(m.find("1 already present"), std::string::npos) << m;
  }
}

template <class C>
class BatchedInsertion : public ::testing::Test {};
TYPED_TEST_SUITE(BatchedInsertion, test::DoubleConfigs);

// 600 spheres in batches of 300 into a box that holds fewer than 300 at once: the first batch
// is short, the rest follow as the earlier ones fall away onto the floor, and all 600 end up
// in the scene, none overlapping another by more than a Hertz contact would.
TYPED_TEST(BatchedInsertion, ABatchThatFitsInPartIsCompletedByLaterBatches) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-5);
  s.species.push_back(test::sphere_species("beads", 1.5e-3, 600));
  PlaneSpec floor;
  floor.point = {0, 0, 0};
  floor.normal = {0, 0, 1};
  floor.material = "glass";
  s.planes.push_back(floor);
  s.insertion.region.kind = RegionSpec::Kind::Box;
  s.insertion.region.lo = {-0.015, -0.015, 0.05};
  s.insertion.region.hi = {0.015, 0.015, 0.06};  // bounding-sphere fill of one batch: 0.47
  s.insertion.batch_size = 300;
  s.insertion.every_steps = 4000;                 // 0.04 s: a batch falls 8 mm, out of the region
  Simulation<R, E> sim(s);
  sim.setup();
  const std::size_t first = sim.size();
  EXPECT_GT(first, 0u);
  EXPECT_LT(first, 300u);
  EXPECT_EQ(sim.report().short_batches, 1);
  EXPECT_EQ(sim.report().to_insert, 600);
  int batches = 1;
  while (!sim.insertion_done() && batches < 20) {
    sim.advance(s.insertion.every_steps);
    ++batches;
  }
  EXPECT_TRUE(sim.insertion_done());
  EXPECT_EQ(sim.size(), 600u);
  EXPECT_EQ(sim.report().inserted, 600);
  EXPECT_GT(batches, 2);  // more than the two a roomy region would need
  EXPECT_LT(sim.report().max_overlap_ratio, 0.05);
  // Every persistent id is there once.
  auto h = sim.host_particles();
  std::vector<int> seen(600, 0);
  for (std::size_t i = 0; i < h.n; ++i) {
    ASSERT_GE(h.id(i), 0);
    ASSERT_LT(h.id(i), 600);
    seen[std::size_t(h.id(i))] += 1;
  }
  for (int c : seen) EXPECT_EQ(c, 1);
}

// A scene of one species with no gravity whose particles grow from half size over 1000 steps;
// the test places them itself after setup().
Scene growth_pair_scene(const SpeciesSpec& sp) {
  Scene s = test::basic_scene(1e7, 0.5, 0.3, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(sp);
  s.insertion.region.kind = RegionSpec::Kind::Box;
  s.insertion.region.hi = {0.01, 0.01, 0.01};
  s.insertion.grow_from = 0.5;
  s.insertion.grow_time = 1e-3;
  return s;
}

// Two particles at rest, centres `touch - overlap` apart along the unit vector `dir` (`touch`: where
// they would just touch at full size) and at half size well apart. Growth must bring them into
// contact, which the lists and the separation bounds have to follow: they push each other apart
// with equal and opposite momenta and end out of contact.
template <class R, class E, bool SQ>
void expect_growth_brings_contact(const SpeciesSpec& sp, const Vec3<double>& dir, double touch, double overlap) {
  Simulation<R, E, SQ> sim(growth_pair_scene(sp));
  sim.setup();
  EXPECT_EQ(sim.growth_scale(), 0.5);
  const double d = touch - overlap;
  sim.add_particle(0, (-0.5 * d) * dir, {0, 0, 0});
  sim.add_particle(0, (0.5 * d) * dir, {0, 0, 0});
  sim.advance(100);
  EXPECT_EQ(sim.report().contacts, 0) << "apart at 0.55 of full size";
  EXPECT_NEAR(sim.growth_scale(), 0.55, 1e-12);
  bool touched = false;
  for (int n = 0; n < 900; ++n) {
    sim.step();
    touched = touched || sim.report().contacts == 1;
  }
  EXPECT_EQ(sim.growth_scale(), 1.0);
  EXPECT_TRUE(touched) << "grown into contact";
  sim.advance(4000);
  const HostParticles h = in_id_order(sim.host_particles());
  const Vec3<double> v0{h.v(0, 0), h.v(0, 1), h.v(0, 2)}, v1{h.v(1, 0), h.v(1, 1), h.v(1, 2)};
  EXPECT_LT(dot(v0, dir), 0.0);
  EXPECT_GT(dot(v1, dir), 0.0);
  EXPECT_LT(norm(v0 + v1), 1e-9 * norm(v1));  // equal masses: momentum conserved to round-off
  EXPECT_EQ(sim.report().contacts, 0) << "pushed out of contact";
}

template <class C>
class GrowInPlace : public ::testing::Test {};
TYPED_TEST_SUITE(GrowInPlace, test::DoubleConfigs);

// Spheres of 1 mm radius 0.1 mm into each other at full size: 0.9 mm apart at half size, beyond
// the lists' reach then (2 x the half-size radius + skin), so the lists must follow the growth.
TYPED_TEST(GrowInPlace, SpheresGrowIntoContactAndPushApart) {
  expect_growth_brings_contact<typename TypeParam::real_type, typename TypeParam::execution_space, false>(
      test::sphere_species("beads", 1e-3), {1, 0, 0}, 2e-3, 1e-4);
}

// Prolate superquadrics (2 x 1 x 1 mm, blockiness 3), parallel, offset along their boxes'
// diagonal, 0.05 mm into each other at full size. Growing, their bounding boxes overlap (from 0.7 of
// full size) before the bodies touch (0.98): the narrow phase finds them apart and the separation
// cache keeps a gap bound, which the growth must drop.
TYPED_TEST(GrowInPlace, SuperquadricsGrowIntoContactAndPushApart) {
  const Vec3<double> dir = normalized(Vec3<double>{2, 1, 0});
  const SuperquadricShape<double> sh{2e-3, 1e-3, 1e-3, 3, 3};
  double lo = 1e-3, hi = 5e-3;  // the full-size touching distance along dir, by bisection on the solver
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (superquadric_contact(sh, Vec3<double>{}, Quat<double>{}, sh, mid * dir, Quat<double>{}).contact ? lo : hi) = mid;
  }
  ASSERT_LT(lo, 0.99 * 2 * std::sqrt(5.0) * 1e-3) << "the bodies touch inside their boxes' corners";
  expect_growth_brings_contact<typename TypeParam::real_type, typename TypeParam::execution_space, true>(
      test::superquadric_species("prolate", 2e-3, 1e-3, 1e-3, 3), dir, lo, 5e-5);
}

// 300 spheres of 1.5 mm in a box their bounding spheres would fill to 35%: too dense to place at
// random at full size, easy at half size (4.4%). Grown over 0.02 s while they fall into a box of
// walls, they end a settled bed of full-size spheres that overlap no more than their weight presses them (Hertz:
// ~3e-6 m, 0.2% of the radius, at the bottom of the bed; bound 1%), with every sphere above the
// floor, every one inserted at once and the size exactly as the scene gives it along the way.
TYPED_TEST(GrowInPlace, ABedTooDenseToPlaceIsGrownWithoutDeepOverlaps) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double r = 1.5e-3;
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-5);
  s.species.push_back(test::sphere_species("beads", r, 300));
  s.planes.push_back(test::floor_plane(0));
  for (int k = 0; k < 4; ++k) {  // side walls at the region's sides
    PlaneSpec w = test::floor_plane(0);
    const double sign = k < 2 ? 1.0 : -1.0;
    w.point = {k % 2 == 0 ? -sign * 0.01 : 0.0, k % 2 == 1 ? -sign * 0.01 : 0.0, 0.0};
    w.normal = {k % 2 == 0 ? sign : 0.0, k % 2 == 1 ? sign : 0.0, 0.0};
    s.planes.push_back(w);
  }
  s.insertion.region.kind = RegionSpec::Kind::Box;
  s.insertion.region.lo = {-0.01, -0.01, 0.0};
  s.insertion.region.hi = {0.01, 0.01, 0.03};
  {
    SplitMix64 rng{s.simulation.seed};
    EXPECT_THROW(place_particles(s.insertion, std::vector<int>(300, 0), {r}, {}, rng, "test"), Error) << "does not fit at full size";
  }
  s.insertion.grow_from = 0.5;
  s.insertion.grow_time = 0.02;
  Simulation<R, E> sim(s);
  sim.setup();
  EXPECT_EQ(sim.size(), 300u);
  EXPECT_EQ(sim.growth_scale(), 0.5);
  sim.advance(1000);
  EXPECT_NEAR(sim.growth_scale(), 0.75, 1e-9);
  sim.advance(29000);  // to t = 0.3 s
  EXPECT_EQ(sim.growth_scale(), 1.0);
  EXPECT_EQ(sim.report().guard.trip, GuardTrip::None);
  ASSERT_LT(sim.report().max_speed, 0.02) << "the bed has settled";
  const HostParticles h = sim.host_particles();
  double closest = 1e300, lowest = 1e300;
  for (std::size_t i = 0; i < h.n; ++i) {
    lowest = std::min(lowest, h.x(i, 2));
    for (std::size_t j = i + 1; j < h.n; ++j)
      closest = std::min(closest, std::hypot(h.x(i, 0) - h.x(j, 0), h.x(i, 1) - h.x(j, 1), h.x(i, 2) - h.x(j, 2)));
  }
  EXPECT_GT(closest, 2 * r * (1 - 0.01)) << "full-size spheres overlap by at most 1% of the radius";
  EXPECT_LT(closest, 2 * r * 1.001) << "the bed is packed: its spheres touch";
  EXPECT_GT(lowest, r * (1 - 0.01)) << "and none sinks into the floor";
  EXPECT_LT(sim.report().max_overlap_ratio, 0.01);
}

// A run stopped while its particles grow goes on growing them as the run it came from (Serial:
// to round-off of the list order at the restore's rebuild).
TYPED_TEST(GrowInPlace, ARunRestoredMidGrowthGoesOnAsTheRunItCameFrom) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Scene s = growth_pair_scene(test::sphere_species("beads", 1e-3));
  Simulation<R, E> straight(s);
  straight.setup();
  straight.add_particle(0, {-0.95e-3, 0, 0}, {0, 0, 0});
  straight.add_particle(0, {0.95e-3, 0, 0}, {0, 0, 0});
  straight.advance(950);  // touching since step 900 (size 0.95), growing until step 1000
  ASSERT_EQ(straight.report().contacts, 1);
  Simulation<R, E> resumed(s);
  resumed.restore(straight.state());
  EXPECT_NEAR(resumed.growth_scale(), straight.growth_scale(), 1e-15);
  for (int n = 0; n < 1000; ++n) { straight.step(); resumed.step(); }
  const HostParticles a = in_id_order(straight.host_particles()), b = in_id_order(resumed.host_particles());
  ASSERT_EQ(a.n, b.n);
  for (std::size_t i = 0; i < a.n; ++i) {
    EXPECT_NEAR(a.x(i, 0), b.x(i, 0), 1e-15);
    EXPECT_NEAR(a.v(i, 0), b.v(i, 0), 1e-12);
  }
  EXPECT_GT(a.v(1, 0), 1e-3) << "the growth pushed them apart";
}

// Growth in place runs one scene a process: a batch of members refuses it with what to do.
TEST(GrowInPlaceBatch, ABatchRefusesGrowthWithWhatToDo) {
  Scene s = growth_pair_scene(test::sphere_species("beads", 1e-3));
  try {
    Simulation<double, Kokkos::Serial> sim(std::vector<Scene>{s, s});
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("grow_from"), std::string::npos) << m;
    EXPECT_NE(m.find("--jobs"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace tumbler
