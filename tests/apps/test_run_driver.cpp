// The run driver (apps/driver/run_driver.hpp) in-process, as a test or a benchmark drives it:
// frames at the scene's times, a stop on request with a checkpoint, and a resume from that
// checkpoint that ends bitwise where an uninterrupted run ends (Serial: one order of operations).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "apps/driver/run_driver.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "io/trajectory_reader.hpp"
#include "tumbler_cli.hpp"

namespace fs = std::filesystem;
using namespace tumbler;

namespace {

// 60 spheres poured onto a floor: 2,500 steps, a frame every 500.
const char* kScene = R"([simulation]
dt = 2e-5
end_time = 0.05
seed = 5
[[material]]
name = "glass"
density = 2500
youngs_modulus = 1e7
poisson_ratio = 0.25
[interaction_default]
restitution = 0.5
friction = 0.4
[[species]]
name = "ball"
radius = 0.001
count = 60
[[wall.plane]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]
[insertion]
region = { type = "box", lo = [-0.008, -0.008, 0.002], hi = [0.008, 0.008, 0.016] }
[output]
every = 0.01
[checkpoint]
every = 0.02
)";

fs::path write_scene(const fs::path& dir) {
  const fs::path p = dir / "pour.toml";
  std::ofstream(p) << kScene;
  return p;
}

driver::RunOptions options(const fs::path& scene, const fs::path& out) {
  driver::RunOptions o;
  o.scene = scene.string();
  o.out = out.string();
  o.backend = "serial";
  o.quiet = true;
  return o;
}

}  // namespace

TEST(RunDriver, WritesAFrameAtEveryOutputTimeAndTheEndState) {
  const fs::path dir = test::fresh_dir("driver", "frames");
  driver::RunDriver run(options(write_scene(dir), dir / "run"));
  EXPECT_EQ(run.run(), driver::kRunDone);
  EXPECT_EQ(run.engine().step(), 2500);
  const io::Trajectory t = io::open_trajectory((dir / "run" / "trajectory.h5").string());
  ASSERT_EQ(t.frame_count(), 6);  // t = 0, 0.01, ..., 0.05
  for (std::int64_t k = 0; k < 6; ++k) EXPECT_EQ(t.read_frame(k, io::kPosition).step, 500 * k);
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoint.h5"));
  EXPECT_TRUE(fs::exists(dir / "run" / "run.log"));
}

TEST(RunDriver, AStopRequestCheckpointsAndTheResumeEndsBitwiseWhereAStraightRunEnds) {
  const fs::path dir = test::fresh_dir("driver", "resume");
  const fs::path scene = write_scene(dir);
  {
    driver::RunDriver straight(options(scene, dir / "straight"));
    ASSERT_EQ(straight.run(), driver::kRunDone);
  }
  {
    driver::RunOptions o = options(scene, dir / "split");
    o.stop_after = 0;  // stops after the first chunk, with a checkpoint
    driver::RunDriver first(o);
    EXPECT_EQ(first.run(), driver::kRunInterrupted);
    EXPECT_GT(first.engine().step(), 0);
    EXPECT_LT(first.engine().step(), 2500);
  }
  {
    driver::RunOptions o = options(scene, dir / "split");
    o.resume = (dir / "split" / "checkpoint.h5").string();
    driver::RunDriver rest(o);
    EXPECT_EQ(rest.run(), driver::kRunDone);
  }
  const RunState a = io::read_checkpoint((dir / "straight" / "checkpoint.h5").string());
  const RunState b = io::read_checkpoint((dir / "split" / "checkpoint.h5").string());
  ASSERT_EQ(a.step, b.step);
  ASSERT_EQ(a.particles.n, b.particles.n);
  for (std::size_t i = 0; i < a.particles.n; ++i)
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(a.particles.x(i, d), b.particles.x(i, d)) << "particle " << i;
      EXPECT_EQ(a.particles.v(i, d), b.particles.v(i, d)) << "particle " << i;
    }
}

TEST(RunDriver, ABadSceneIsAnErrorBeforeAnyFileIsWritten) {
  const fs::path dir = test::fresh_dir("driver", "bad");
  const fs::path scene = dir / "bad.toml";
  std::ofstream(scene) << "[simulation]\ndt = -1\nend_time = 1\n";
  EXPECT_THROW(driver::RunDriver(options(scene, dir / "run")), Error);
  EXPECT_FALSE(fs::exists(dir / "run" / "run.log"));
}
