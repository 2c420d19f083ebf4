// The superquadric pair evaluator's separation cache (kernels/forces/superquadric_pair.hpp): a pair
// found apart skips the narrow phase while a conservative bound says its gap cannot have
// closed. The check is against brute force: at every step, every pair of a cloud of spinning,
// tumbling ellipsoids and blocky superquadrics in a periodic box is evaluated directly with
// superquadric_contact, and the engine must report exactly the same number of touching pairs.
// A skip that missed a contact, even for one step, would show as a lower count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class SuperquadricPair : public ::testing::Test {};
TYPED_TEST_SUITE(SuperquadricPair, test::DoubleConfigs);

SpeciesSpec superquadric(const std::string& name, double a, double b, double c, double n = 2) {
  return test::superquadric_species(name, a, b, c, n);
}

constexpr double kBox = 0.0136;  // periodic cube (m)

// Touching pairs by direct evaluation of every pair (minimum image), from the host copy: those
// certainly touching (overlap > 1 nm) and those possibly touching (overlap > -1 nm): the engine's
// warm-started solve and this cold one agree to the Newton tolerance (1e-8 of the size, 1e-11 m),
// so only a pair within that of touching may come out either way.
struct Touching { int sure = 0, possible = 0; };
Touching brute_force_contacts(const HostParticles& h, const std::vector<SuperquadricShape<double>>& shapes) {
  Touching touching;
  for (std::size_t i = 0; i < h.n; ++i) {
    for (std::size_t j = i + 1; j < h.n; ++j) {
      Vec3<double> d{h.x(j, 0) - h.x(i, 0), h.x(j, 1) - h.x(i, 1), h.x(j, 2) - h.x(i, 2)};
      for (int k = 0; k < 3; ++k) d[k] -= kBox * std::floor(d[k] / kBox + 0.5);
      const Quat<double> qi{h.q(i, 0), h.q(i, 1), h.q(i, 2), h.q(i, 3)}, qj{h.q(j, 0), h.q(j, 1), h.q(j, 2), h.q(j, 3)};
      const auto c = superquadric_contact(shapes[std::size_t(h.species(i))], Vec3<double>{}, qi, shapes[std::size_t(h.species(j))], d, qj);
      const double overlap = c.contact ? c.overlap : c.scale > 1 ? -1.0 : 0.0;
      if (overlap > 1e-9) ++touching.sure;
      if (overlap > -1e-9) ++touching.possible;
    }
  }
  return touching;
}

// 64 bodies (a 2:1 prolate ellipsoid, a 4:1 disc-like oblate one, a blocky n = 6 box) on a
// jittered lattice, up to 2 m/s and 300 rad/s, frictionless and elastic so contacts open and
// close all the time. Pass: with the cache on and off, the engine's touching-pair count lies
// within brute force's [sure, possible] at every one of 1,200 steps; the cache leaves fewer than
// 60% of the narrow-phase solves (it skips separated pairs that are near in bounding-sphere terms).
template <class R, class E>
long long run_cloud(bool cache, int& steps_with_contacts) {
  Scene s = test::basic_scene(1e6, 1.0, 0.0, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.separation_cache = cache;
  s.species.push_back(superquadric("prolate", 1.6e-3, 0.8e-3, 0.8e-3, 2));
  s.species.push_back(superquadric("oblate", 1.6e-3, 1.6e-3, 0.4e-3, 2));
  s.species.push_back(superquadric("blocky", 1.0e-3, 0.8e-3, 0.6e-3, 6));
  const std::vector<SuperquadricShape<double>> shapes{
      {1.6e-3, 0.8e-3, 0.8e-3, 2, 2}, {1.6e-3, 1.6e-3, 0.4e-3, 2, 2}, {1.0e-3, 0.8e-3, 0.6e-3, 6, 6}};
  Simulation<R, E, true> sim(s);
  Domain<R> d;
  for (int k = 0; k < 3; ++k) { d.lo[k] = 0; d.hi[k] = R(kBox); d.periodic[k] = true; }
  sim.set_domain(d);
  // A jittered 4 x 4 x 4 lattice, spacing 3.4 mm: more than two bounding radii (3.2 mm), no initial overlap.
  std::mt19937 g(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int placed = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c, ++placed) {
        const Vec3<double> x{1.7e-3 + 3.4e-3 * a + 5e-5 * u(g), 1.7e-3 + 3.4e-3 * b + 5e-5 * u(g), 1.7e-3 + 3.4e-3 * c + 5e-5 * u(g)};
        const Vec3<double> v{1.2 * u(g), 1.2 * u(g), 1.2 * u(g)};
        const Vec3<double> w{300 * u(g), 300 * u(g), 300 * u(g)};
        sim.add_particle(placed % 3, x, v, w);
      }
  sim.setup();
  steps_with_contacts = 0;
  for (int step = 0; step < 1200; ++step) {
    sim.step();
    const Touching t = brute_force_contacts(sim.host_particles(), shapes);
    EXPECT_GE(sim.report().contacts, t.sure) << "cache " << cache << ", step " << step;
    EXPECT_LE(sim.report().contacts, t.possible) << "cache " << cache << ", step " << step;
    if (sim.report().contacts < t.sure || sim.report().contacts > t.possible) break;
    steps_with_contacts += t.sure > 0 ? 1 : 0;
  }
  return sim.report().newton_solves;
}

TYPED_TEST(SuperquadricPair, SeparationCacheNeverMissesAContact) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  int with_contacts_on = 0, with_contacts_off = 0;
  const long long solves_on = run_cloud<R, E>(true, with_contacts_on);
  const long long solves_off = run_cloud<R, E>(false, with_contacts_off);
  std::printf("[measured] 1200 steps, %d with contacts: narrow-phase solves %lld with the separation cache, %lld without\n",
              with_contacts_on, solves_on, solves_off);
  EXPECT_GT(with_contacts_on, 100);  // the cloud exercises contacts, not an empty box
  EXPECT_EQ(with_contacts_on, with_contacts_off);
  // The cache skips pairs whose separation bound still holds: measured 7308 solves against 38198
  // (0.19) on Serial and OpenMP (without the cache, the ellipsoid pairs a box test used to reject
  // uncounted are solved, and counted, every step). Asserted below 0.3: a cache that lost one in
  // seven of the skips it makes now would fail.
  EXPECT_LT(double(solves_on), 0.3 * double(solves_off));
}

}  // namespace
}  // namespace tumbler
