// The stability guard: a run that blows up stops with exit code 3 and a message naming the step,
// the particle ids, the likely cause and the remedy, leaves checkpoint.h5 as it was and writes
// the last good state to last_good.h5, which --resume accepts; an energy blow-up without deep
// overlaps is caught by the speed bound; sound runs never trip it.
#include <gtest/gtest.h>

#include "apps/tumbler_cli.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine/stepper.hpp"

namespace fs = std::filesystem;

namespace tumbler {
namespace {

// 400 spheres (radii 1 and 1.6 mm, E = 5 MPa: T_R = 1.2e-4 s) poured into a drum of radius
// 20 mm that turns with a 1 s period from 0.05 s. @DT@ and @EXTRA@ are filled in per test.
const char* kScene = R"(
[simulation]
dt = @DT@
end_time = @END@
seed = 9

[[material]]
name = "glass"
youngs_modulus = 5e6

[interaction_default]
restitution = 0.5
friction = 0.4
rolling_friction = 0.02

[[species]]
name = "small"
shape = "sphere"
radius = 0.001
mass_fraction = 0.5

[[species]]
name = "large"
shape = "sphere"
radius = 0.0016
mass_fraction = 0.5

[wall.drum]
radius = 0.02
length = 0.012
period = 1.0
start_time = 0.05

[insertion]
region = { type = "cylinder", center = [0, 0, 0], axis = [0, 1, 0], radius = 0.018, length = 0.009 }
total_count = @COUNT@
batch_size = 200
every_steps = 2500

[output]
every = 0.004

[checkpoint]
every = 0.002

[numerics]
@EXTRA@
)";

std::string scene_text(const std::string& dt, const std::string& end, const std::string& count, const std::string& extra) {
  std::string s = kScene;
  auto put = [&](const std::string& key, const std::string& v) { s.replace(s.find(key), key.size(), v); };
  put("@DT@", dt);
  put("@END@", end);
  put("@COUNT@", count);
  put("@EXTRA@", extra);
  return s;
}

using tumbler::test::Result;

Result run(const std::string& args) { return tumbler::test::run_tumbler(args); }

fs::path tmp(const std::string& name) { return tumbler::test::fresh_dir("guard", name); }

std::int64_t failing_step(const std::string& out) {
  const std::string key = "unstable at step ";
  const auto at = out.find(key);
  if (at == std::string::npos) return -1;
  return std::stoll(out.substr(at + key.size()));
}

bool all_finite(const RunState& s) {
  for (std::size_t i = 0; i < s.particles.n; ++i)
    for (int d = 0; d < 3; ++d)
      if (!std::isfinite(s.particles.x(i, d)) || !std::isfinite(s.particles.v(i, d)) || !std::isfinite(s.particles.omega(i, d)))
        return false;
  for (double f : s.forces)
    if (!std::isfinite(f)) return false;
  return true;
}

TEST(Guard, ReferenceSpeedIsFreeFallAcrossTheDrumPlusWallSpeed) {
  const Scene s = io::parse_scene(scene_text("2e-5", "0.2", "400", ""), "<guard test>");
  const double expect = std::sqrt(2 * 9.81 * 0.04) + 2 * M_PI * 0.02;
  EXPECT_NEAR(guard_reference_speed(s, 0.0), expect, 1e-12);
  EXPECT_NEAR(guard_reference_speed(s, 100.0), expect, 1e-12);  // a drum bounds the fall
}

// dt = 5e-4 s is four Rayleigh times: the first impacts blow the bed up.
TEST(Guard, BlowUpExitsThreeAndWritesTheLastGoodState) {
  const fs::path d = tmp("blowup");
  std::ofstream(d / "s.toml") << scene_text("5e-4", "0.2", "400", "guard_every = 10");
  const std::string args = "run " + (d / "s.toml").string() + " --out " + (d / "o").string() + " --backend serial --quiet";
  const Result r = run(args);
  ASSERT_EQ(r.rc, 3) << r.out;
  const std::int64_t step = failing_step(r.out);
  ASSERT_GT(step, 0) << r.out;
  for (const char* s : {"particle id", "Likely cause:", "too large", "Remedy: use dt <=", "last_good.h5", "checkpoint.h5 is left as it was",
                        "--resume"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  // The message also went to the log.
  std::ifstream log(d / "o" / "run.log");
  const std::string log_text((std::istreambuf_iterator<char>(log)), {});
  EXPECT_NE(log_text.find("unstable at step"), std::string::npos);

  ASSERT_TRUE(fs::exists(d / "o" / "last_good.h5"));
  const RunState good = io::read_checkpoint((d / "o" / "last_good.h5").string());
  EXPECT_LT(good.step, step);
  EXPECT_GE(good.step, step - 10);  // kept every guard_every = 10 steps
  EXPECT_TRUE(all_finite(good));
  EXPECT_GT(good.particles.n, 0u);
  // checkpoint.h5 holds only states the guard passed.
  if (fs::exists(d / "o" / "checkpoint.h5")) {
    const RunState ck = io::read_checkpoint((d / "o" / "checkpoint.h5").string());
    EXPECT_LT(ck.step, step);
    EXPECT_TRUE(all_finite(ck));
  }

  // --resume accepts it; the unchanged scene replays the same failure (Serial is deterministic).
  const Result again = run("run " + (d / "s.toml").string() + " --out " + (d / "o").string() + " --backend serial --resume " +
                           (d / "o" / "last_good.h5").string());
  EXPECT_EQ(again.rc, 3) << again.out;
  EXPECT_NE(again.out.find("resumed from"), std::string::npos) << again.out;
  EXPECT_EQ(failing_step(again.out), step) << again.out;
  fs::remove_all(d);
}

// A few particles (no pair contacts) bouncing on the mantle with dt = 4e-4 s, five Hertz contact
// times: each wall impact gains energy while the overlaps stay below the (raised) overlap limit;
// the speed bound, 10 x (sqrt(2 g 2R) + omega R) = 10 m/s, catches it.
TEST(Guard, EnergyBlowUpIsCaughtByTheSpeedBound) {
  const fs::path d = tmp("energy");
  std::ofstream(d / "s.toml") << scene_text("4e-4", "0.5", "3", "guard_max_overlap = 1");
  const Result r = run("run " + (d / "s.toml").string() + " --out " + (d / "o").string() + " --backend serial --quiet");
  ASSERT_EQ(r.rc, 3) << r.out;
  EXPECT_NE(r.out.find("energy is blowing up"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("particle id"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d / "o" / "last_good.h5"));
  fs::remove_all(d);
}

// Engine level: a particle thrown far faster than the scene allows trips the speed bound after
// the first step, naming its id; the guard is latched and numerics.guard = false turns it off.
TEST(Guard, FastParticleIsNamed) {
  for (bool on : {true, false}) {
    Scene s = io::parse_scene(scene_text("2e-5", "0.2", "400", on ? "" : "guard = false"), "<guard test>");
    s.insertion.total_count = 0;
    Simulation<double, Kokkos::DefaultHostExecutionSpace, false> sim(s);
    sim.setup();
    sim.add_particle(0, {0, 0, 0}, {0, 0, 0});
    sim.add_particle(0, {0.005, 0, 0}, {30, 0, 0});  // 30 m/s > 10 x 1.01 m/s
    sim.add_particle(1, {-0.005, 0, 0}, {0, 0, 1});
    const std::int64_t done = sim.advance_guarded(100);
    const GuardReport& g = sim.report().guard;
    if (!on) {
      EXPECT_EQ(done, 100);
      EXPECT_EQ(g.trip, GuardTrip::None);
      continue;
    }
    EXPECT_EQ(done, 1);
    EXPECT_EQ(g.trip, GuardTrip::Speed);
    EXPECT_EQ(g.step, 1);
    ASSERT_EQ(g.particle_ids.size(), 1u);
    EXPECT_EQ(g.particle_ids[0], 1);
    EXPECT_GT(g.max_speed, g.speed_limit);
  }
}

// No false positives: the guard's test scene at a sound dt (pouring, settling, turning; 10,000
// steps, last good state every 50 steps) and the demo's first 6,250 steps (the first batch of
// 1,250 beads poured into the turning drum).
TEST(Guard, SoundRunsNeverTripIt) {
  const fs::path d = tmp("sound");
  std::ofstream(d / "s.toml") << scene_text("2e-5", "0.2", "400", "guard_every = 50");
  const Result r = run("run " + (d / "s.toml").string() + " --out " + (d / "o").string() + " --quiet");
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(r.out.find("unstable"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "o" / "last_good.h5"));

  std::ifstream in(std::string(TUMBLER_SOURCE_DIR) + "/scenes/demo.toml");
  std::string demo((std::istreambuf_iterator<char>(in)), {});
  demo.replace(demo.find("end_time = 1.6"), 14, "end_time = 0.1");
  demo.replace(demo.find("start_time = 0.5"), 16, "start_time = 0.02");
  std::ofstream(d / "demo.toml") << demo;
  const Result rd = run("run " + (d / "demo.toml").string() + " --out " + (d / "od").string() + " --quiet");
  EXPECT_EQ(rd.rc, 0) << rd.out;
  EXPECT_EQ(rd.out.find("unstable"), std::string::npos) << rd.out;
  fs::remove_all(d);
}

}  // namespace
}  // namespace tumbler
