// tumbler compare end to end: one small drum (tests/apps/compare_drum.toml) run on Serial and on
// OpenMP with 2 threads must agree to round-off over the first frames and statistically at the
// end (exit 0); a run of the same drum turning twice as fast is refused as a different scene
// and, when compared anyway, disagrees (exit 4); a shorter run of the same scene is the same
// scene; a directory that is not a run is a clear error.
#include <gtest/gtest.h>

#include "apps/tumbler_cli.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using tumbler::test::Result;

Result run(const std::string& args, int threads = 1) { return tumbler::test::run_tumbler(args, threads); }

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// The numbers following every occurrence of "key": in a JSON text (null as NaN).
std::vector<double> values_of(const std::string& json, const std::string& key) {
  std::vector<double> v;
  const std::string k = "\"" + key + "\": ";
  for (std::size_t at = json.find(k); at != std::string::npos; at = json.find(k, at + 1)) {
    const char* s = json.c_str() + at + k.size();
    v.push_back(std::strncmp(s, "null", 4) == 0 ? std::nan("") : std::strtod(s, nullptr));
  }
  return v;
}

const std::string scene = std::string(TUMBLER_SOURCE_DIR) + "/tests/apps/compare_drum.toml";

// The two runs part within 0.1 s (contacts amplify round-off; the default OpenMP accumulation is
// not even reproducible run to run), so their late statistics are two samples of the same flow,
// and each quantity's difference is a draw of about N(0, sigma). At the default 3 sigma the five
// quantities together would fail about 1.3% of agreeing pairs: measured |difference| / tolerance
// over seeds 1-8 and 11 of this scene, 45 values, median 0.17, largest 0.75, one CI run at 1.05 in
// Lacey. At 4 sigma that chance is 3e-4, while the faster drum below still differs by 17 sigma in
// kinetic energy (measured; it exits 4 at 3 and at 4 sigma).
void serial_against_openmp_agrees(const fs::path& dir) {
  const fs::path out = dir / "cmp";
  const Result r = run("compare " + (dir / "serial").string() + " " + (dir / "openmp").string() + " --out " + out.string() + " --sigmas 4");
  ASSERT_EQ(r.rc, 0) << r.out;
  for (const char* s : {"Divergence", "Statistics", "kinetic_energy", "angle_of_repose", "axial_segregation_ratio",
                        "radial_segregation_index", "lacey_index", "tolerance", "AGREE"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  ASSERT_TRUE(fs::exists(out / "compare.json"));
  ASSERT_TRUE(fs::exists(out / "compare_frames.csv"));
  const std::string j = slurp(out / "compare.json");
  for (const char* k : {"run_a", "run_b", "backend", "precision", "same_scene", "common_frames", "divergence",
                        "length_scale_m", "velocity_scale_m_s", "threshold", "first_above_threshold", "statistics",
                        "window", "sigmas", "mean_a", "mean_b", "std_a", "n_eff_a", "difference", "floor", "tolerance",
                        "verdict", "agree"})
    EXPECT_NE(j.find(std::string("\"") + k + "\""), std::string::npos) << k;
  EXPECT_NE(j.find("\"backend\": \"serial\""), std::string::npos);
  EXPECT_NE(j.find("\"backend\": \"openmp\""), std::string::npos);
  EXPECT_NE(j.find("\"same_scene\": true"), std::string::npos);
  EXPECT_NE(j.find("\"agree\": true"), std::string::npos);
  EXPECT_EQ(j.find("DIFFER"), std::string::npos) << j;
  EXPECT_EQ(values_of(j, "common_frames"), std::vector<double>{141});  // 1.4 s, a frame every 0.01 s, and t = 0
  EXPECT_EQ(values_of(j, "tolerance").size(), 5u);

  // Early frames: until the poured beads first touch (t = 0.03 s) the two backends do the same
  // arithmetic on each particle (gravity, velocity Verlet, no sums over contacts), so positions and
  // velocities agree to round-off: at most about one ulp of a coordinate (0.04 m: 7e-18 m) per
  // step over the 670 steps, 5e-15 m = 2e-12 smallest radii. Measured: bitwise equal. The bound
  // is 1e-10 of a radius (velocity: of the wall speed) in every frame at t <= 0.03 s; at the first
  // contacts the sums differ in order (half list with atomics on Serial, full list on OpenMP) and
  // the non-Lipschitz onset of the Hertz damping (force ~ overlap^(1/4)) lifts round-off to 1e-3
  // radii within a few steps, which the command reports and does not count as a failure.
  const std::vector<double> time = values_of(j, "time"), dx = values_of(j, "max_position"),
                            dv = values_of(j, "max_velocity");
  ASSERT_EQ(dx.size(), 141u);
  ASSERT_EQ(dv.size(), 141u);
  // "time" also appears in the first_* references ahead of the frame list: take the last 141.
  ASSERT_GE(time.size(), 141u);
  const std::vector<double> ft(time.end() - 141, time.end());
  int early = 0;
  for (std::size_t i = 0; i < ft.size(); ++i) {
    if (ft[i] > 0.0301) break;
    ++early;
    EXPECT_LE(dx[i], 1e-10) << "t = " << ft[i];
    EXPECT_LE(dv[i], 1e-10) << "t = " << ft[i];
  }
  EXPECT_EQ(early, 4);
}

void different_scene_is_refused_and_differs_when_forced(const fs::path& dir) {
  const std::string a = (dir / "serial").string(), b = (dir / "fast").string();
  const Result r = run("compare " + a + " " + b + " --out " + (dir / "no").string());
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("different scene"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wall.drum.period: 0.8 against 0.4"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "no" / "compare.json"));
  // Forced: the drum turning twice as fast carries about four times the kinetic energy.
  const Result f = run("compare " + a + " " + b + " --out " + (dir / "forced").string() + " --allow-different-scenes");
  EXPECT_EQ(f.rc, 4) << f.out;
  EXPECT_NE(f.out.find("DIFFER"), std::string::npos) << f.out;
  const std::string j = slurp(dir / "forced" / "compare.json");
  EXPECT_NE(j.find("\"same_scene\": false"), std::string::npos);
  EXPECT_NE(j.find("\"agree\": false"), std::string::npos);
  const std::vector<double> ma = values_of(j, "mean_a"), mb = values_of(j, "mean_b");
  ASSERT_EQ(ma.size(), 5u);
  EXPECT_GT(mb[0], 2 * ma[0]) << "kinetic energy of the faster drum";
}

// A shorter run of the same scene (end_time 0.5 s) is the same scene: compared over the common frames.
void shorter_run_is_the_same_scene(const fs::path& dir) {
  const Result r = run("compare " + (dir / "serial").string() + " " + (dir / "short").string() + " --out " + (dir / "short_cmp").string());
  EXPECT_NE(r.rc, 1) << r.out;
  EXPECT_EQ(r.out.find("different scene"), std::string::npos) << r.out;
  const std::string j = slurp(dir / "short_cmp" / "compare.json");
  EXPECT_NE(j.find("\"same_scene\": true"), std::string::npos) << j;
  // Frames 0 to 0.49 s: the short run's last frame is its end, step round(0.5 / dt) = 11,111;
  // the long run's frame at 0.5 s is the first step at or past it, 11,112 (steps are matched).
  EXPECT_EQ(values_of(j, "common_frames"), std::vector<double>{50});
}

void not_a_run_is_a_clear_error(const fs::path& dir) {
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  const std::string a = (dir / "serial").string();
  struct Case { std::string args, expect; };
  const Case cases[] = {
      {"compare " + a + " " + empty.string(), "holds no trajectory.h5"},
      {"compare " + (dir / "missing").string() + " " + a, "does not exist"},
      {"compare " + a + " " + (dir / "fast.toml").string(), "is not a directory"},
  };
  for (const auto& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.rc, 1) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find("valid: a directory written by tumbler run"), std::string::npos) << r.out;
  }
  EXPECT_FALSE(fs::exists(empty / "compare.json"));
}

// One test, so that ctest (one process per test) makes the three runs once: about 30 s on two
// busy cores. Its name holds "OpenMP": ctest gives it both processors.
TEST(Compare, SerialAgainstOpenMP) {
  const fs::path dir = fs::temp_directory_path() / ("tumbler_compare_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string text = slurp(scene);
  text.replace(text.find("period = 0.8"), 12, "period = 0.4");
  std::ofstream(dir / "fast.toml") << text;
  const Result s = run("run " + scene + " --out " + (dir / "serial").string() + " --backend serial --quiet");
  ASSERT_EQ(s.rc, 0) << s.out;
  const Result o = run("run " + scene + " --out " + (dir / "openmp").string() + " --backend openmp --threads 2 --quiet", 2);
  ASSERT_EQ(o.rc, 0) << o.out;
  const Result f = run("run " + (dir / "fast.toml").string() + " --out " + (dir / "fast").string() + " --backend serial --quiet");
  ASSERT_EQ(f.rc, 0) << f.out;
  std::string shorter = slurp(scene);
  shorter.replace(shorter.find("end_time = 1.4"), 14, "end_time = 0.5");
  std::ofstream(dir / "short.toml") << shorter;
  const Result sh = run("run " + (dir / "short.toml").string() + " --out " + (dir / "short").string() + " --backend serial --quiet");
  ASSERT_EQ(sh.rc, 0) << sh.out;
  {
    SCOPED_TRACE("serial against openmp");
    serial_against_openmp_agrees(dir);
  }
  {
    SCOPED_TRACE("a different scene");
    different_scene_is_refused_and_differs_when_forced(dir);
  }
  {
    SCOPED_TRACE("a shorter run of the scene");
    shorter_run_is_the_same_scene(dir);
  }
  {
    SCOPED_TRACE("not a run");
    not_a_run_is_a_clear_error(dir);
  }
  fs::remove_all(dir);
}

}  // namespace
