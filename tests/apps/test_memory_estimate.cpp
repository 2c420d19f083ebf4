// tumbler check's memory estimate (apps/driver/scene_summary.hpp): it follows what the engine
// allocates for the scene's model — the contact pool's width by shape and contact reuse, the
// precision, the threads' force copies — and lands on the engine's allocations measured on the
// settled 5k drum beds (docs/performance.md: 0.81 kB a sphere, 1.07 kB an ellipsoid, double).
#include <gtest/gtest.h>

#include "apps/driver/scene_summary.hpp"

using namespace tumbler;

namespace {

Scene drum_of(ShapeKind shape, double n = 2) {
  Scene s;
  SpeciesSpec sp;
  sp.name = "grain";
  sp.shape = shape;
  sp.radius = 1e-3;
  sp.semi_axes = {1e-3, 2e-3, 1e-3};
  sp.n1 = sp.n2 = n;
  sp.count = 5000;
  s.species.push_back(sp);
  return s;
}

TEST(MemoryEstimate, FollowsTheModelAndTheMeasuredBeds) {
  const Scene spheres = drum_of(ShapeKind::Sphere);
  const Scene ellipsoids = drum_of(ShapeKind::Superquadric);
  const Scene blocky = drum_of(ShapeKind::Superquadric, 4);
  Scene reuse = ellipsoids;
  reuse.numerics.contact_reuse = 1e-3;
  const auto sph = app::memory_estimate(spheres, 5000, 2);
  const auto ell = app::memory_estimate(ellipsoids, 5000, 2);
  const auto blk = app::memory_estimate(blocky, 5000, 2);
  const auto reu = app::memory_estimate(reuse, 5000, 2);
  EXPECT_DOUBLE_EQ(sph.total, 5000 * sph.per_particle);
  // The process's Kokkos allocations at their peak on the settled 5k beds, OpenMP 2 threads,
  // double (perf/memory_by_label.cpp after --resume, 2026-12-23): 4.05 and 5.37 MB, 0.81 and
  // 1.07 kB a particle. The estimate is built from the arrays with the list sizes of those beds;
  // it must land within 10% of them (it reads 0.78 and 1.02 kB).
  EXPECT_NEAR(sph.per_particle, 810, 81);
  EXPECT_NEAR(ell.per_particle, 1074, 107);
  // Pool widths 4 (ellipsoids), 10 (other superquadrics), 27 (contact reuse).
  EXPECT_LT(sph.per_particle, ell.per_particle);
  EXPECT_LT(ell.per_particle, blk.per_particle);
  EXPECT_LT(blk.per_particle, reu.per_particle);
  EXPECT_NEAR(blk.per_particle - ell.per_particle, 4.25 * 1.25 * 6 * 8, 1e-9);
  // Float halves the reals, not the indices, the float gap bounds or the double positions of the
  // reorder's scratch: the engine measured 754 B against 957 B (0.79) on the ellipsoid bed.
  Scene single = ellipsoids;
  single.simulation.precision = Precision::Float;
  const auto flt = app::memory_estimate(single, 5000, 2);
  EXPECT_LT(flt.per_particle, 0.8 * ell.per_particle);
  EXPECT_GT(flt.per_particle, 0.6 * ell.per_particle);
  // Each OpenMP thread adds its force and torque copy.
  EXPECT_DOUBLE_EQ(app::memory_estimate(spheres, 5000, 4).per_particle - sph.per_particle, 2 * 6 * 8);
}

}  // namespace
