// Insertion (kernels/engine/insertion.cpp and the engine's batches): particles are placed without
// overlapping anything, inside the region; a single batch that cannot fit is an error with the
// numbers; a batch that fits only in part places that part and the rest comes with later
// batches, until every particle of the scene is in; a region with no room at all is an error.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backends.hpp"
#include "core/error.hpp"
#include "kernels/engine/insertion.hpp"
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

}  // namespace
}  // namespace tumbler
