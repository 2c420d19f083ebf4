// Nothing is lost: a run continued from a checkpoint ends where an uninterrupted run ends —
// bitwise on Serial, within a stated tolerance on OpenMP — and so does a run killed with SIGKILL
// and resumed; SIGINT/SIGTERM write a checkpoint and exit with a message saying how to resume.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine/engine.hpp"

namespace fs = std::filesystem;

namespace tumbler {
namespace {

// 400 spheres poured into a small drum that starts turning at 0.05 s; 0.2 s in all.
const char* kScene = R"(
[simulation]
dt = 2e-5
end_time = 0.2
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
total_count = 400
batch_size = 200
every_steps = 2500

[output]
every = 0.02

[checkpoint]
every = 0.04
)";

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tumbler_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Largest difference of positions and velocities between two states, matched by id.
double max_state_difference(const RunState& a, const RunState& b) {
  EXPECT_EQ(a.particles.n, b.particles.n);
  std::vector<std::size_t> row_of(a.particles.n + b.particles.n + 1, 0);
  for (std::size_t i = 0; i < b.particles.n; ++i) row_of[b.particles.id(i)] = i;
  double worst = 0;
  for (std::size_t i = 0; i < a.particles.n; ++i) {
    const std::size_t j = row_of[a.particles.id(i)];
    for (int d = 0; d < 3; ++d) {
      worst = std::max(worst, std::fabs(a.particles.x(i, d) - b.particles.x(j, d)));
      worst = std::max(worst, std::fabs(a.particles.v(i, d) - b.particles.v(j, d)));
    }
  }
  return worst;
}

bool bitwise_equal(const RunState& a, const RunState& b) {
  if (a.particles.n != b.particles.n || a.step != b.step || a.time != b.time) return false;
  for (std::size_t i = 0; i < a.particles.n; ++i) {
    if (a.particles.id(i) != b.particles.id(i)) return false;
    for (int d = 0; d < 3; ++d)
      if (a.particles.x(i, d) != b.particles.x(i, d) || a.particles.v(i, d) != b.particles.v(i, d) ||
          a.particles.omega(i, d) != b.particles.omega(i, d))
        return false;
  }
  return a.history.values == b.history.values && a.history.owner_id == b.history.owner_id;
}

// Engine level: 0 -> 2T equals 0 -> T, checkpoint to disk, restore into a fresh engine, T -> 2T.
void split_run(const std::string& backend, RunState& whole, RunState& split) {
  Scene s = io::parse_scene(kScene, "<resume test>");
  // On OpenMP only the full list sums each particle's forces in a fixed order (the default half
  // list with per-thread copies follows the dynamic schedule), so resume can be exact there.
  if (backend == "openmp") s.numerics.accumulation = Accumulation::Full;
  const std::int64_t half = 5000;  // T = 0.1 s: after both batches, while the drum turns
  auto a = make_engine(s, backend);
  a->setup();
  a->advance(2 * half);
  whole = a->state();
  auto b = make_engine(s, backend);
  b->setup();
  b->advance(half);
  const fs::path dir = temp_dir("split_" + backend);
  io::write_checkpoint((dir / "c.h5").string(), b->state());
  auto c = make_engine(s, backend);
  c->restore(io::read_checkpoint((dir / "c.h5").string()));
  c->advance(half);
  split = c->state();
  fs::remove_all(dir);
}

TEST(Resume, SplitRunIsBitwiseIdenticalOnSerial) {
  RunState whole, split;
  split_run("serial", whole, split);
  EXPECT_TRUE(bitwise_equal(whole, split)) << "max difference " << max_state_difference(whole, split);
}

// OpenMP with the full list (split_run sets it): each particle's forces are summed in a fixed order, so
// the split run is bitwise identical too; we assert the weaker documented guarantee, positions
// and velocities within 1e-9 m and 1e-9 m/s (round-off of a 400-particle chaotic bed over 5000
// steps stays far below that; a lost spring or wall phase would show at the 1e-6 level).
TEST(Resume, SplitRunAgreesOnOpenMP) {
  RunState whole, split;
  split_run("openmp", whole, split);
  EXPECT_LT(max_state_difference(whole, split), 1e-9);
  std::printf("[measured] OpenMP split run: bitwise %s, max |dx|,|dv| %.3g\n", bitwise_equal(whole, split) ? "yes" : "no",
              max_state_difference(whole, split));
}

struct Child {
  pid_t pid = -1;
  std::string log;
};

Child start_tumbler(const std::vector<std::string>& args, const fs::path& log) {
  Child c;
  c.log = log.string();
  c.pid = fork();
  if (c.pid == 0) {
    FILE* f = std::freopen(c.log.c_str(), "w", stderr);
    (void)f;
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(TUMBLER_EXE));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    setenv("OMP_NUM_THREADS", "1", 1);
    execv(TUMBLER_EXE, argv.data());
    _exit(127);
  }
  return c;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

bool wait_for_file(const fs::path& p, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(p)) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(Resume, KilledRunResumesToTheUninterruptedResult) {
  const fs::path dir = temp_dir("kill");
  const fs::path scene = dir / "scene.toml";
  std::ofstream(scene) << kScene;
  // Uninterrupted reference.
  Child ref = start_tumbler({"run", scene.string(), "--out", (dir / "ref").string(), "--backend", "serial", "--quiet"}, dir / "ref.log");
  ASSERT_EQ(wait_exit(ref.pid), 0) << slurp(dir / "ref.log");
  // Killed once its first checkpoint exists, then resumed.
  Child k = start_tumbler({"run", scene.string(), "--out", (dir / "k").string(), "--backend", "serial", "--quiet"}, dir / "k.log");
  ASSERT_TRUE(wait_for_file(dir / "k" / "checkpoint.h5", 120));
  kill(k.pid, SIGKILL);
  EXPECT_EQ(wait_exit(k.pid), 128 + SIGKILL);
  const RunState at_kill = io::read_checkpoint((dir / "k" / "checkpoint.h5").string());
  EXPECT_LT(at_kill.time, 0.2);
  Child r = start_tumbler({"run", scene.string(), "--out", (dir / "k").string(), "--backend", "serial", "--quiet", "--resume",
                           (dir / "k" / "checkpoint.h5").string()},
                          dir / "r.log");
  ASSERT_EQ(wait_exit(r.pid), 0) << slurp(dir / "r.log");
  const RunState a = io::read_checkpoint((dir / "ref" / "checkpoint.h5").string());
  const RunState b = io::read_checkpoint((dir / "k" / "checkpoint.h5").string());
  EXPECT_NEAR(b.time, 0.2, 1e-9);
  EXPECT_TRUE(bitwise_equal(a, b)) << "max difference " << max_state_difference(a, b);
  EXPECT_EQ(a.frames_written, b.frames_written) << "the resumed trajectory has a different number of frames";
  fs::remove_all(dir);
}

// A finished run goes further when resumed with a later end_time: the 0.2 s run resumed from its
// end checkpoint with end_time = 0.3 s ends bitwise where a straight 0.3 s run ends, with the same
// frames. Any other change to the scene is still refused, and so is an end time before the
// checkpoint's (the checkpoint's own end time resumes a finished run to no effect).
TEST(Resume, LaterEndTimeRunsAFinishedRunFurther) {
  const fs::path dir = temp_dir("extend");
  std::string longer = kScene;
  longer.replace(longer.find("end_time = 0.2"), 14, "end_time = 0.3");
  std::ofstream(dir / "long.toml") << longer;
  std::ofstream(dir / "scene.toml") << kScene;
  Child ref = start_tumbler({"run", (dir / "long.toml").string(), "--out", (dir / "ref").string(), "--backend", "serial", "--quiet"},
                            dir / "ref.log");
  ASSERT_EQ(wait_exit(ref.pid), 0) << slurp(dir / "ref.log");
  Child a = start_tumbler({"run", (dir / "scene.toml").string(), "--out", (dir / "x").string(), "--backend", "serial", "--quiet"},
                          dir / "a.log");
  ASSERT_EQ(wait_exit(a.pid), 0) << slurp(dir / "a.log");
  const std::string ckpt = (dir / "x" / "checkpoint.h5").string();
  EXPECT_NEAR(io::read_checkpoint(ckpt).time, 0.2, 1e-9);

  // Another change besides end_time: refused, the checkpoint untouched.
  std::string other = longer;
  other.replace(other.find("friction = 0.4"), 14, "friction = 0.5");
  std::ofstream(dir / "other.toml") << other;
  Child o = start_tumbler({"run", (dir / "other.toml").string(), "--out", (dir / "x").string(), "--backend", "serial", "--quiet",
                           "--resume", ckpt},
                          dir / "o.log");
  EXPECT_EQ(wait_exit(o.pid), 1);
  EXPECT_NE(slurp(dir / "o.log").find("different scene text"), std::string::npos) << slurp(dir / "o.log");

  // The longer end time: the run goes on from 0.2 s to 0.3 s.
  std::ofstream(dir / "scene.toml") << longer;
  Child r = start_tumbler({"run", (dir / "scene.toml").string(), "--out", (dir / "x").string(), "--backend", "serial", "--resume", ckpt},
                          dir / "r.log");
  ASSERT_EQ(wait_exit(r.pid), 0) << slurp(dir / "r.log");
  EXPECT_NE(slurp(dir / "r.log").find("goes on to t = 0.3 s"), std::string::npos) << slurp(dir / "r.log");
  const RunState want = io::read_checkpoint((dir / "ref" / "checkpoint.h5").string());
  const RunState got = io::read_checkpoint(ckpt);
  EXPECT_NEAR(got.time, 0.3, 1e-9);
  EXPECT_TRUE(bitwise_equal(want, got)) << "max difference " << max_state_difference(want, got);
  EXPECT_EQ(want.frames_written, got.frames_written);

  // Back to 0.2 s: before the checkpoint's 0.3 s.
  std::ofstream(dir / "scene.toml") << kScene;
  Child e = start_tumbler({"run", (dir / "scene.toml").string(), "--out", (dir / "x").string(), "--backend", "serial", "--quiet",
                           "--resume", ckpt},
                          dir / "e.log");
  EXPECT_EQ(wait_exit(e.pid), 1);
  EXPECT_NE(slurp(dir / "e.log").find("before the checkpoint's t = 0.3 s"), std::string::npos) << slurp(dir / "e.log");
  fs::remove_all(dir);
}

TEST(Resume, SigintAndSigtermCheckpointAndSayHowToResume) {
  for (int sig : {SIGINT, SIGTERM}) {
    const fs::path dir = temp_dir("sig" + std::to_string(sig));
    const fs::path scene = dir / "scene.toml";
    std::ofstream(scene) << kScene;
    Child c = start_tumbler({"run", scene.string(), "--out", (dir / "o").string(), "--backend", "serial", "--quiet"}, dir / "o.log");
    ASSERT_TRUE(wait_for_file(dir / "o" / "trajectory.xdmf", 120));
    kill(c.pid, sig);
    const int rc = wait_exit(c.pid);
    const std::string log = slurp(dir / "o.log");
    // The run takes about a second; the signal arrives within milliseconds of its first frame.
    EXPECT_EQ(rc, sig == SIGINT ? 130 : 143) << log;
    EXPECT_NE(log.find("Resume with: "), std::string::npos) << log;
    EXPECT_NE(log.find("--resume"), std::string::npos) << log;
    const RunState st = io::read_checkpoint((dir / "o" / "checkpoint.h5").string());
    EXPECT_GT(st.step, 0);
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace tumbler
