// tumbler check's time-step warning depends on the shape: it prints the stable limit that
// perf/dt_sweep.py measured (perf/results/dt_sweep.json: spheres 1.04 T_R, superquadrics 0.97 T_R)
// and warns above that limit over the safety factor 5 (docs/stability.md).
#include <gtest/gtest.h>

#include "apps/tumbler_cli.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using tumbler::test::Result;

Result run(const std::string& args) { return tumbler::test::run_tumbler(args); }

// The demo scene with its dt replaced, written to a temporary file; `superquadric` turns the
// large species into a 2:1 ellipsoid of the same smallest semi-axis (so T_R is unchanged).
std::string demo_with(const std::string& dt, bool superquadric) {
  std::ifstream in(std::string(TUMBLER_SOURCE_DIR) + "/scenes/demo.toml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("dt = 1.6e-5"), 11, "dt = " + dt);
  if (superquadric) {
    const std::string from = "shape = \"sphere\"\nradius = 0.0025";
    text.replace(text.find(from), from.size(), "shape = \"superquadric\"\nsemi_axes = [0.0025, 0.0025, 0.005]\nblockiness = [2, 2]");
  }
  const fs::path d = fs::temp_directory_path() / ("tumbler_check_dt_" + std::to_string(getpid()));
  fs::create_directories(d);
  const fs::path f = d / (std::string(superquadric ? "sq_" : "sphere_") + dt + ".toml");
  std::ofstream(f) << text;
  return f.string();
}

// The demo's smallest sphere (1.5 mm, E = 5e6 Pa) has T_R = 1.83e-4 s: dt = 3.75e-5 s is 0.205 T_R,
// below the sphere threshold 0.208 and above the superquadric one 0.194.
TEST(CheckDt, ThresholdDependsOnShapeAndNamesTheMeasuredLimit) {
  const Result sph = run("check " + demo_with("3.75e-5", false) + " --sample-steps 0");
  EXPECT_EQ(sph.rc, 0) << sph.out;
  EXPECT_NE(sph.out.find("measured stable limit for spheres 1 T_R"), std::string::npos) << sph.out;
  EXPECT_EQ(sph.out.find("WARNING: dt >"), std::string::npos) << sph.out;
  const Result sq = run("check " + demo_with("3.75e-5", true) + " --sample-steps 0");
  EXPECT_EQ(sq.rc, 0) << sq.out;
  EXPECT_NE(sq.out.find("measured stable limit for superquadrics 0.97 T_R"), std::string::npos) << sq.out;
  EXPECT_NE(sq.out.find("WARNING: dt > 0.19 T_R"), std::string::npos) << sq.out;
  // Both accept the step well below the limit.
  const Result ok = run("check " + demo_with("1.6e-5", true) + " --sample-steps 0");
  EXPECT_EQ(ok.out.find("WARNING: dt >"), std::string::npos) << ok.out;
  fs::remove_all(fs::temp_directory_path() / ("tumbler_check_dt_" + std::to_string(getpid())));
}

}  // namespace
