// A batch of ensemble members (kernels/engine/members.hpp): members that differ in friction,
// stiffness, count, insertion and the drum's turn run in one store through one set of kernels,
// and each member's trajectory is bit for bit the one it has alone. On Serial with the default
// half list; on OpenMP with the full list, whose sums have a fixed order (the default half list
// on threads adds in whatever order the threads come, alone or not). The members rebuild at
// steps of their own (the batch rebuilds more often than any member alone), a turning mesh wall
// is shared with each member's own materials, a member that the guard stops leaves while the
// others go on, and members a batch cannot share are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "backends.hpp"
#include "core/error.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

// A 4 cm drum turning about y, spheres (or ellipsoids) poured in batches onto its mantle.
Scene drum_member(std::int64_t count, double friction, double period, double youngs = 1e7, bool ellipsoids = false) {
  Scene s = test::basic_scene(youngs, 0.5, friction, 1e-5);
  s.simulation.end_time = 1;
  s.drum.enabled = true;
  s.drum.radius = 0.02;
  s.drum.length = 0.016;
  s.drum.axis = {0, 1, 0};
  s.drum.mantle_material = s.drum.end_material = "glass";
  s.drum.angular_velocity = 2 * 3.14159265358979 / period;
  s.drum.start_time = 0.01;
  if (ellipsoids) {
    s.species.push_back(test::superquadric_species("rods", 1.5e-3, 0.9e-3, 0.9e-3));
    s.species.back().count = count;
  } else {
    s.species.push_back(test::sphere_species("small", 1e-3, count));
    s.species.push_back(test::sphere_species("large", 1.5e-3, count / 4));
  }
  s.insertion.region.kind = RegionSpec::Kind::Box;
  s.insertion.region.lo = {-0.012, -0.006, -0.015};
  s.insertion.region.hi = {0.012, 0.006, 0.0};
  s.insertion.velocity = {0, 0, -0.4};
  s.insertion.batch_size = 50;
  s.insertion.every_steps = 700;
  return s;
}

// A paddle of two triangles in the plane x = 0, from near the mantle at the bottom (z = -19.5 mm)
// up to z = -6 mm, turning about the drum's axis at 2π rad/s from t = 0.01 s (the same for every
// member): a mesh wall with a motion, which the pour (on its +x side) rests against.
MeshSpec paddle() {
  MeshSpec ms;
  ms.name = "paddle";
  ms.file = ms.path = "<paddle>";
  ms.material = "glass";
  ms.vertices = {{0.0, -0.008, -0.0195}, {0.0, 0.008, -0.0195}, {0.0, 0.008, -0.006}, {0.0, -0.008, -0.006}};
  ms.triangles = {{0, 1, 2}, {0, 2, 3}};
  ms.motion = MeshSpec::Motion::Rotation;
  ms.axis = {0, 1, 0};
  ms.point = {0, 0, 0};
  ms.angular_velocity = 2 * 3.14159265358979;
  ms.start_time = 0.01;
  return ms;
}

template <class Sim>
HostParticles run_alone(const Scene& s, int steps, Accumulation acc, std::int64_t* rebuilds = nullptr, GuardReport* trip = nullptr) {
  Sim sim(s);
  sim.set_accumulation(acc);
  sim.setup();
  sim.advance_guarded(steps);
  if (rebuilds) *rebuilds = sim.report().rebuilds;
  if (trip) *trip = sim.report().guard;
  return sim.host_particles();
}

// The members as one batch, set up and stepped.
template <class Sim>
std::unique_ptr<Sim> run_batch(const std::vector<Scene>& members, int steps, Accumulation acc) {
  auto batch = std::make_unique<Sim>(members);
  batch->set_accumulation(acc);
  batch->setup();
  batch->advance(steps);
  return batch;
}

// Member m's rows of the batch, with its own species and ids, by id.
std::map<std::int64_t, int> rows_by_id(const HostParticles& h, const std::vector<int>& keep) {
  std::map<std::int64_t, int> r;
  for (std::size_t i = 0; i < h.n; ++i)
    if (keep.empty() || keep[i]) r[h.id(i)] = int(i);
  return r;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The member's rows in the batch against its run alone: the same particles (ids, species) in the
// same state, bit for bit.
template <class Sim>
void expect_member_equals_alone(const Sim& batch, const HostParticles& hb, int m, const HostParticles& alone) {
  const BatchMembers& b = batch.members();
  const int S = b.species_per_member;
  std::vector<int> mine(hb.n, 0);
  for (std::size_t i = 0; i < hb.n; ++i) mine[i] = hb.species(i) / S == m;
  const auto in_batch = rows_by_id(hb, mine);
  const auto in_alone = rows_by_id(alone, {});
  ASSERT_EQ(in_batch.size(), in_alone.size()) << "member " << m;
  auto ib = in_batch.begin();
  int differing = 0;
  for (const auto& [id, i] : in_alone) {
    const int k = ib->second;
    ASSERT_EQ(ib->first - b.id_base[m], id) << "member " << m;
    ASSERT_EQ(hb.species(k) - m * S, alone.species(i));
    bool same = true;
    for (int d = 0; d < 3; ++d)
      same = same && same_bits(hb.x(k, d), alone.x(i, d)) && same_bits(hb.v(k, d), alone.v(i, d)) && same_bits(hb.omega(k, d), alone.omega(i, d));
    for (int d = 0; d < 4; ++d) same = same && same_bits(hb.q(k, d), alone.q(i, d));
    if (!same && differing++ == 0)
      ADD_FAILURE() << "member " << m << " particle " << id << ": x " << hb.x(k, 0) << " alone " << alone.x(i, 0) << " (diff "
                    << hb.x(k, 0) - alone.x(i, 0) << ")";
    ++ib;
  }
  EXPECT_EQ(differing, 0) << "member " << m << ": particles not bit for bit as alone";
}

template <class Config>
class BatchTest : public ::testing::Test {};
TYPED_TEST_SUITE(BatchTest, test::DoubleConfigs, );

template <class Exec>
Accumulation bitwise_accumulation() {
  return exec_is_serial<Exec>() ? Accumulation::HalfAtomic : Accumulation::Full;
}

TYPED_TEST(BatchTest, EachSphereMemberIsBitForBitItsRunAlone) {
  using Exec = typename TypeParam::execution_space;
  using Sim = Simulation<double, Exec, false>;
  const std::vector<Scene> members{drum_member(160, 0.3, 1.0), drum_member(120, 0.7, 0.5, 2e7), drum_member(200, 0.5, 2.0)};
  const Accumulation acc = bitwise_accumulation<Exec>();
  constexpr int kSteps = 4000;
  const auto owned = run_batch<Sim>(members, kSteps, acc);
  const Sim& batch = *owned;
  const HostParticles hb = batch.host_particles();
  std::int64_t most = 0;
  for (int m = 0; m < 3; ++m) {
    std::int64_t rebuilds = 0;
    const HostParticles alone = run_alone<Sim>(members[m], kSteps, acc, &rebuilds);
    most = std::max(most, rebuilds);
    expect_member_equals_alone(batch, hb, m, alone);
  }
  // The members rebuilt at steps of their own: the batch took more rebuilds than any of them.
  EXPECT_GT(batch.report().rebuilds, most);
  EXPECT_GT(batch.report().contacts, 100);  // the beds are in contact, not in free fall
  EXPECT_EQ(batch.report().inserted, 160 + 40 + 120 + 30 + 200 + 50);
}

TYPED_TEST(BatchTest, MembersShareATurningMeshWallAndStayBitForBitThemselves) {
  using Exec = typename TypeParam::execution_space;
  using Sim = Simulation<double, Exec, false>;
  std::vector<Scene> members{drum_member(150, 0.3, 1.0), drum_member(110, 0.7, 0.6, 2e7)};
  for (Scene& s : members) {
    s.meshes.push_back(paddle());
    s.insertion.region.lo[0] = 0.0025;  // the pour clear of the paddle, on its +x side
  }
  const Accumulation acc = bitwise_accumulation<Exec>();
  constexpr int kSteps = 4000;
  const auto owned = run_batch<Sim>(members, kSteps, acc);
  const Sim& batch = *owned;
  const HostParticles hb = batch.host_particles();
  for (int m = 0; m < 2; ++m) expect_member_equals_alone(batch, hb, m, run_alone<Sim>(members[m], kSteps, acc));
  // Both members lean on the paddle: particles left of the drum's bottom centre line are held
  // back by it (it has turned 0.19 rad by the end).
  int touching[2] = {0, 0};
  for (std::size_t i = 0; i < hb.n; ++i)
    if (std::fabs(hb.x(i, 0)) < 1.6e-3 && hb.x(i, 2) < -0.006) touching[hb.species(i) / batch.members().species_per_member] += 1;
  EXPECT_GT(touching[0], 3);
  EXPECT_GT(touching[1], 3);
}

TYPED_TEST(BatchTest, EachEllipsoidMemberIsBitForBitItsRunAlone) {
  using Exec = typename TypeParam::execution_space;
  using Sim = Simulation<double, Exec, true>;
  const std::vector<Scene> members{drum_member(100, 0.3, 1.0, 1e7, true), drum_member(150, 0.6, 0.7, 1e7, true)};
  const Accumulation acc = bitwise_accumulation<Exec>();
  constexpr int kSteps = 5000;
  const auto owned = run_batch<Sim>(members, kSteps, acc);
  const Sim& batch = *owned;
  const HostParticles hb = batch.host_particles();
  for (int m = 0; m < 2; ++m) expect_member_equals_alone(batch, hb, m, run_alone<Sim>(members[m], kSteps, acc));
  EXPECT_GT(batch.report().contacts, 100);
}

TYPED_TEST(BatchTest, AnUnstableMemberStopsAloneAndTheOthersGoOn) {
  using Exec = typename TypeParam::execution_space;
  using Sim = Simulation<double, Exec, false>;
  // Member 1 is 10,000 times softer: its pour sinks past the overlap limit.
  const std::vector<Scene> members{drum_member(120, 0.5, 1.0), drum_member(120, 0.5, 1.0, 1e3), drum_member(150, 0.4, 1.5)};
  const Accumulation acc = bitwise_accumulation<Exec>();
  constexpr int kSteps = 4000;
  GuardReport alone_trip;
  run_alone<Sim>(members[1], kSteps, acc, nullptr, &alone_trip);
  ASSERT_NE(alone_trip.trip, GuardTrip::None) << "the soft member must be unstable alone";
  const auto owned = run_batch<Sim>(members, kSteps, acc);
  const Sim& batch = *owned;
  const BatchMembers& b = batch.members();
  EXPECT_EQ(b.stopped[0], 0);
  EXPECT_EQ(b.stopped[2], 0);
  ASSERT_EQ(b.stopped[1], 1);
  EXPECT_EQ(b.trips[1].trip, alone_trip.trip);
  EXPECT_EQ(b.trips[1].step, alone_trip.step);
  ASSERT_FALSE(b.trips[1].particle_ids.empty());
  EXPECT_EQ(b.trips[1].particle_ids[0], alone_trip.particle_ids[0]);
  const HostParticles hb = batch.host_particles();
  for (std::size_t i = 0; i < hb.n; ++i) ASSERT_NE(hb.species(i) / b.species_per_member, 1) << "the stopped member left the store";
  expect_member_equals_alone(batch, hb, 0, run_alone<Sim>(members[0], kSteps, acc));
  expect_member_equals_alone(batch, hb, 2, run_alone<Sim>(members[2], kSteps, acc));
}

TEST(Batch, MembersThatCannotShareABatchAreRefusedWithTheReason) {
  using Sim = Simulation<double, Kokkos::Serial, false>;
  const auto refused = [](std::vector<Scene> members, const std::string& why) {
    try {
      Sim batch(members);
      ADD_FAILURE() << "no error for: " << why;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("member 1"), std::string::npos) << m;
      EXPECT_NE(m.find(why), std::string::npos) << m;
      EXPECT_NE(m.find("--jobs"), std::string::npos) << m;  // what to do instead
    }
  };
  Scene a = drum_member(100, 0.5, 1.0), b = a;
  b.simulation.dt = 2e-5;
  refused({a, b}, "time step");
  b = a;
  b.species[1].radius = 2e-3;
  refused({a, b}, "cell size");
  b = a;
  b.drum.radius = 0.03;
  refused({a, b}, "drum");
  b = a;
  b.meshes.push_back(paddle());
  refused({a, b}, "mesh walls differ");
}

}  // namespace
}  // namespace tumbler
