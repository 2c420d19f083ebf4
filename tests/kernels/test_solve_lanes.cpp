// Ellipsoid solves side by side (kernels/geometry/ellipsoid_pair.hpp: solve_ellipsoid_lanes, and
// the batched entry loop of kernels/forces/accumulation.hpp). Batching is a change of speed only:
// every lane does one pair's arithmetic in the scalar solve's order, so a batch of any width, full
// or partial, gives the bits of one solve at a time, and an engine run gives the same trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec3<double>& a, const Vec3<double>& b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }

// One pair of the sample: A at the origin with orientation qa, B at xb with qb, a warm start.
struct Sample {
  SuperquadricShape<double> a, b;
  Quat<double> qa, qb;
  Vec3<double> xb;
  SqWarmStart<double> warm;
};

// Thesis-like prolate 2:1 and oblate 4:1 ellipsoids at random orientations, from 5% overlap of the
// smaller semi-axis to 30% apart, half of them warm-started from a solve a little earlier, half cold
// (no multiplier: the centre-line start).
std::vector<Sample> samples(int count) {
  const SuperquadricShape<double> prolate{1.2e-3, 2.4e-3, 1.2e-3, 2, 2}, oblate{3e-3, 0.75e-3, 3e-3, 2, 2};
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u(-1, 1), w(0, 1);
  auto random_quat = [&] { return quat_axis_angle(Vec3<double>{u(g), u(g), u(g)}, M_PI * w(g)); };
  std::vector<Sample> out;
  while (int(out.size()) < count) {
    Sample s;
    s.a = w(g) < 0.5 ? prolate : oblate;
    s.b = w(g) < 0.5 ? prolate : oblate;
    s.qa = random_quat();
    s.qb = random_quat();
    const Quat<double> qb = s.qb;
    const Vec3<double> dir = normalized(Vec3<double>{u(g), u(g), u(g)});
    // Distance at which the pair touches along dir (bisection on the general solver), then moved.
    double lo = 0, hi = 1e-2;
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (lo + hi);
      const auto r = superquadric_contact(s.a, Vec3<double>{}, s.qa, s.b, mid * dir, qb);
      if (r.contact) lo = mid; else hi = mid;
    }
    const double smaller = std::fmin(std::fmin(s.a.a, s.a.b), std::fmin(s.b.a, s.b.b));
    // A third overlapping (up to 5%), a third just apart (up to 1%: these iterate to their gap),
    // a third well apart (up to 30%: the first evaluation proves most of them apart).
    const double third = w(g), depth = w(g);
    const double shift = third < 1.0 / 3 ? -0.05 * depth : third < 2.0 / 3 ? 0.01 * depth : 0.3 * depth;
    const Vec3<double> xb = (lo + smaller * shift) * dir;
    if (w(g) < 0.5) {
      const auto before = superquadric_contact(s.a, Vec3<double>{}, s.qa, s.b, xb - 2e-5 * dir, qb);
      s.warm = before.warm;
    }
    s.xb = xb;
    // Only pairs within their bounding spheres reach the narrow phase (and the batch).
    if (!(norm2(xb) < std::pow(bounding_radius(s.a) + bounding_radius(s.b), 2))) continue;
    out.push_back(s);
  }
  return out;
}

void expect_same(const SqContactResult<double>& one, const SqContactResult<double>& lane, int k) {
  EXPECT_EQ(one.contact, lane.contact) << "pair " << k;
  EXPECT_EQ(one.converged, lane.converged) << "pair " << k;
  EXPECT_EQ(one.fallback, lane.fallback) << "pair " << k;
  EXPECT_EQ(one.iterations, lane.iterations) << "pair " << k;
  EXPECT_TRUE(same_bits(one.scale, lane.scale)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.overlap, lane.overlap)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.normal, lane.normal)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.point, lane.point)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.radius_a, lane.radius_a)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.radius_b, lane.radius_b)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.warm.lambda, lane.warm.lambda)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.warm.point_a, lane.warm.point_a)) << "pair " << k;
  EXPECT_TRUE(same_bits(one.warm.point_b, lane.warm.point_b)) << "pair " << k;
}

// W lanes at a time, the last batch partial (n = count mod W lanes, the rest padding).
template <int W>
void check_lanes(const std::vector<Sample>& all, int& contacts, int& apart_first) {
  const SqContactOptions<double> opt;
  for (std::size_t first = 0; first < all.size(); first += W) {
    const int n = int(std::min<std::size_t>(W, all.size() - first));
    detail::EllipsoidLanes<double, W> z;
    for (int q = 0; q < n; ++q) {
      const Sample& s = all[first + std::size_t(q)];
      z.set_world(q, s.a, s.b, s.qa, s.qb, s.xb, s.warm.lambda);
    }
    z.pad(n);
    detail::ellipsoid_lanes(z, opt);
    for (int q = 0; q < n; ++q) {
      const Sample& s = all[first + std::size_t(q)];
      SqContactResult<double> lane;
      const SqContactResult<double> one = superquadric_contact(s.a, Vec3<double>{}, s.qa, s.b, s.xb, s.qb, opt, s.warm);
      detail::finish_ellipsoid_lane(z, q, opt, lane);
      expect_same(one, lane, int(first) + q);
      contacts += one.contact ? 1 : 0;
      apart_first += (one.converged && !one.contact && one.iterations == 0) ? 1 : 0;
    }
  }
}

// 1,003 pairs (so every width ends on a partial batch): each width's lanes give superquadric_contact's
// result to the bit, field by field; the sample holds touching pairs, pairs the first evaluation
// proves apart, and pairs that iterate to a gap.
TEST(SolveLanes, EveryWidthGivesTheScalarSolveBitForBit) {
  const std::vector<Sample> all = samples(1003);
  for (int width : {1, 4, 8, 16}) {
    int contacts = 0, apart_first = 0;
    if (width == 1) check_lanes<1>(all, contacts, apart_first);
    if (width == 4) check_lanes<4>(all, contacts, apart_first);
    if (width == 8) check_lanes<8>(all, contacts, apart_first);
    if (width == 16) check_lanes<16>(all, contacts, apart_first);
    EXPECT_GT(contacts, 100) << "width " << width;
    EXPECT_GT(apart_first, 100) << "width " << width;
    EXPECT_LT(contacts + apart_first, 1003 - 30) << "width " << width;  // and some that iterate to a gap (65 measured)
    if (width == 1) std::printf("[measured] 1003 pairs: %d touching, %d proven apart at the first evaluation, %d iterated to a gap\n", contacts, apart_first, 1003 - contacts - apart_first);
  }
}

// A settling cloud of prolate and oblate ellipsoids with friction in a periodic box, run with the
// solves one at a time and 4, 8 and 16 side by side. Serial: the same trajectory to the bit over
// 600 steps (the batched loop applies forces in entry order). OpenMP: the partners' shares arrive
// by atomics in thread order, so runs differ in the last bits; the narrow phase must still do the
// same work (solves, iterations, contacts at every step) and end within 1e-12 m.
template <class R, class E>
struct CloudRun {
  HostParticles end;
  std::vector<long long> solves, iterations;
  std::vector<int> contacts;
};
template <class R, class E>
CloudRun<R, E> run_cloud(int lanes, int steps) {
  Scene s = test::basic_scene(1e6, 0.6, 0.4, 1e-6);
  s.simulation.gravity = {0, 0, -30};
  s.numerics.solve_lanes = lanes;
  s.numerics.accumulation = Accumulation::HalfAtomic;
  s.species.push_back(test::superquadric_species("prolate", 0.8e-3, 1.6e-3, 0.8e-3, 2));
  s.species.push_back(test::superquadric_species("oblate", 1.6e-3, 0.4e-3, 1.6e-3, 2));
  Simulation<R, E, true> sim(s);
  constexpr double box = 0.0136;
  Domain<R> d;
  for (int k = 0; k < 3; ++k) { d.lo[k] = 0; d.hi[k] = R(box); d.periodic[k] = true; }
  sim.set_domain(d);
  std::mt19937 g(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int placed = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c, ++placed) {
        const Vec3<double> x{1.7e-3 + 3.4e-3 * a + 4e-4 * u(g), 1.7e-3 + 3.4e-3 * b + 4e-4 * u(g), 1.7e-3 + 3.4e-3 * c + 4e-4 * u(g)};
        const Quat<double> q = quat_axis_angle(Vec3<double>{u(g), u(g), u(g)}, M_PI * u(g));
        sim.add_particle(placed % 2, x, Vec3<double>{1.5 * u(g), 1.5 * u(g), 1.5 * u(g)}, Vec3<double>{200 * u(g), 200 * u(g), 200 * u(g)}, q);
      }
  sim.setup();
  CloudRun<R, E> out;
  for (int k = 0; k < steps; ++k) {
    sim.step();
    out.solves.push_back(sim.report().newton_solves);
    out.iterations.push_back(sim.report().newton_iterations);
    out.contacts.push_back(sim.report().contacts);
  }
  out.end = sim.host_particles();
  return out;
}

template <class C>
class SolveLanesEngine : public ::testing::Test {};
TYPED_TEST_SUITE(SolveLanesEngine, test::AllConfigs);

TYPED_TEST(SolveLanesEngine, BatchedNarrowPhaseRunsTheSameTrajectory) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const bool bitwise = exec_is_serial<E>();
  const int steps = bitwise ? 600 : 150;
  const CloudRun<R, E> one = run_cloud<R, E>(1, steps);
  int total_contacts = 0;
  for (int c : one.contacts) total_contacts += c;
  long long total_solves = 0;
  for (long long n : one.solves) total_solves += n;
  EXPECT_GT(total_contacts, steps);  // the cloud has contacts through the run ...
  EXPECT_GT(total_solves, 10 * steps);  // ... and ellipsoid solves every step
  for (int lanes : {4, 8, 16}) {
    const CloudRun<R, E> batched = run_cloud<R, E>(lanes, steps);
    ASSERT_EQ(batched.end.n, one.end.n);
    for (int k = 0; k < steps; ++k) {
      ASSERT_EQ(batched.solves[std::size_t(k)], one.solves[std::size_t(k)]) << lanes << " lanes, step " << k;
      ASSERT_EQ(batched.iterations[std::size_t(k)], one.iterations[std::size_t(k)]) << lanes << " lanes, step " << k;
      ASSERT_EQ(batched.contacts[std::size_t(k)], one.contacts[std::size_t(k)]) << lanes << " lanes, step " << k;
    }
    double worst = 0;
    for (std::size_t i = 0; i < one.end.n; ++i) {
      ASSERT_EQ(batched.end.id(i), one.end.id(i));
      for (int d = 0; d < 3; ++d) {
        if (bitwise) {
          EXPECT_TRUE(same_bits(double(batched.end.x(i, d)), double(one.end.x(i, d)))) << lanes << " lanes, particle " << i;
          EXPECT_TRUE(same_bits(double(batched.end.v(i, d)), double(one.end.v(i, d)))) << lanes << " lanes, particle " << i;
          EXPECT_TRUE(same_bits(double(batched.end.omega(i, d)), double(one.end.omega(i, d)))) << lanes << " lanes, particle " << i;
        }
        worst = std::fmax(worst, std::fabs(double(batched.end.x(i, d)) - double(one.end.x(i, d))));
      }
      if (bitwise) {
        for (int c = 0; c < 4; ++c) EXPECT_TRUE(same_bits(double(batched.end.q(i, c)), double(one.end.q(i, c)))) << lanes << " lanes, particle " << i;
      }
    }
    std::printf("[measured] %d lanes: largest position difference %.2e m after %d steps\n", lanes, worst, steps);
    EXPECT_LT(worst, 1e-12) << lanes << " lanes";
  }
}

}  // namespace
}  // namespace tumbler
