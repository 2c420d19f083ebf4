// End-to-end tests of analysis/analyze.hpp on a tiny synthetic trajectory.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "analysis/analyze.hpp"
#include "analysis/axial_segregation.hpp"
#include "analysis/plotting.hpp"
#include "core/error.hpp"
#include "synthetic_beds.hpp"
#include "synthetic_trajectory.hpp"

using namespace tumbler;
using namespace tumbler::analysis;
namespace fs = std::filesystem;

namespace {

const char* kCsvs[] = {
    "axial_segregation.csv",  "space_time_large_mass_fraction.csv", "space_time_total_mass.csv", "angle_of_repose.csv",
    "radial_segregation.csv", "concentration_at_radii.csv",         "radial_distribution.csv",   "lacey_index.csv"};
const char* kPngs[] = {"axial_segregation.png",     "space_time_large_mass_fraction.png",
                       "space_time_total_mass.png", "angle_of_repose.png",
                       "radial_segregation.png",    "concentration_at_radii.png",
                       "radial_distribution.png",   "lacey_index.png",
                       "snapshot_000000.png",       "snapshot_000002.png"};

class Analyze : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tumbler_analyze_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  // TUMBLER_KEEP_TEST_OUTPUT=1 keeps the run folder (to look at the plots).
  void TearDown() override {
    if (std::getenv("TUMBLER_KEEP_TEST_OUTPUT"))
      std::printf("kept %s\n", dir_.c_str());
    else
      fs::remove_all(dir_);
  }
  fs::path dir_;
};

// Three frames of 600 spheres in a half-filled drum (axis +y, gravity -z): frame 0 mixed,
// frame 2 in pure axial bands, the drum turning at pi rad/s (a quarter turn per 0.5 s).
synth::SyntheticTrajectory tiny_run() {
  synth::SyntheticTrajectory t;
  t.species = synth::binary_spheres(0.001, 0.002);
  t.drum->radius = 0.05;
  t.drum->length = 0.1;
  const DrumFrame f(DrumGeometry{t.drum->center, t.drum->axis, t.drum->radius, t.drum->length}, {0, 0, -1});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> z(0, t.drum->length);
  for (int k = 0; k < 3; ++k) {
    synth::SyntheticFrame fr;
    fr.time = 0.5 * k;
    fr.step = 50000 * k;
    fr.drum_angle = M_PI * fr.time;
    while (fr.position.size() < 600) {
      const auto xy = synth::uniform_in_disc(rng, 0.048);
      if (xy[1] > 0.4 * xy[0] - 0.005) continue;
      const double a = z(rng);
      const std::int32_t s = k < 2 ? std::int32_t(fr.position.size() % 2) : std::int32_t(int(a / 0.02) % 2);
      fr.position.push_back(synth::world_point(f, a, xy[0], xy[1]));
      fr.species.push_back(s);
    }
    t.frames.push_back(fr);
  }
  return t;
}

std::vector<double> read_doubles(const std::string& file, const char* name, std::vector<hsize_t>* dims = nullptr) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t s = H5Dget_space(d);
  std::vector<double> v(H5Sget_simple_extent_npoints(s));
  if (dims) {
    dims->resize(H5Sget_simple_extent_ndims(s));
    H5Sget_simple_extent_dims(s, dims->data(), nullptr);
  }
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

AnalyzeOptions quiet_numbers_only() {
  AnalyzeOptions o;
  o.plots = false;
  o.verbose = false;
  return o;
}

}  // namespace

// Numbers: analysis.h5 and every CSV are written, with the shapes and values the library
// functions give for the same frames (exact: the same code on the same data).
TEST_F(Analyze, WritesAnalysisFileAndCsvs) {
  const auto t = tiny_run();
  synth::write_synthetic_trajectory((dir_ / "trajectory.h5").string(), t);
  EXPECT_EQ(analyze_run(dir_.string(), quiet_numbers_only()), 0);
  const std::string h5 = (dir_ / "analysis" / "analysis.h5").string();
  ASSERT_TRUE(fs::exists(h5));
  const auto ratio = read_doubles(h5, "/axial_segregation/ratio");
  ASSERT_EQ(ratio.size(), 3u);
  const DrumGeometry d{t.drum->center, t.drum->axis, t.drum->radius, t.drum->length};
  for (int k = 0; k < 3; ++k)
    EXPECT_DOUBLE_EQ(ratio[k], axial_segregation(t.frames[k].position, t.frames[k].species, 0, d, 100).ratio);
  EXPECT_GT(ratio[2], ratio[0]);  // bands vs mixture
  // Each frame's floor is the shuffled-label floor of its own particles, seeded by the frame.
  const auto floor_mean = read_doubles(h5, "/axial_segregation/floor_mean");
  const std::vector<double> volumes = read_doubles(h5, "/species/volume");  // as the analysis computed them
  ASSERT_EQ(floor_mean.size(), 3u);
  for (int k = 0; k < 3; ++k)
    EXPECT_DOUBLE_EQ(floor_mean[k],
                     axial_segregation_floor(t.frames[k].position, t.frames[k].species, 0, 1, volumes, d, 100, 200, std::uint64_t(k) + 1).mean);
  EXPECT_LT(ratio[0], read_doubles(h5, "/axial_segregation/floor_hi95")[0]);  // the mixed frame reads inside its band
  std::vector<hsize_t> dims;
  const auto mass = read_doubles(h5, "/space_time/total_mass", &dims);
  ASSERT_EQ(dims.size(), 2u);
  EXPECT_EQ(dims[0], 3u);
  EXPECT_EQ(dims[1], 100u);
  double total = 0;
  for (int b = 0; b < 100; ++b) total += mass[b];
  EXPECT_NEAR(total, 300 * (t.species[0].mass + t.species[1].mass), 1e-12);
  const auto rev = read_doubles(h5, "/frames/revolutions");
  EXPECT_NEAR(rev[2], 0.5, 1e-12);  // pi rad/s for 1 s
  for (const char* name : {"/angle_of_repose/all_deg", "/radial_segregation/index", "/lacey/index"})
    EXPECT_EQ(read_doubles(h5, name).size(), 3u) << name;
  EXPECT_EQ(read_doubles(h5, "/concentration/small_per_area").size(), 6u);  // 3 frames x 2 radii
  EXPECT_EQ(read_doubles(h5, "/snapshots/000000/x").size(), 600u);
  EXPECT_EQ(read_doubles(h5, "/snapshots/000002/semi_major").size(), 600u);
  for (const char* csv : kCsvs) {
    std::ifstream in(dir_ / "analysis" / csv);
    ASSERT_TRUE(in) << csv;
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line.rfind("# ", 0), 0u) << csv;
    int rows = 0;
    bool header = false;
    while (std::getline(in, line)) {
      if (line[0] == '#') continue;
      if (!header) {
        header = true;
        continue;
      }
      ++rows;
    }
    EXPECT_EQ(rows, std::string(csv) == "radial_distribution.csv" ? 20 : 3) << csv;
  }
}

// Gravity comes from the stored scene's [simulation] gravity unless the options give one.
TEST_F(Analyze, GravityFromSceneOrOptions) {
  auto t = tiny_run();
  t.scene = "[simulation]\ndt = 1e-5\ngravity = [0, 0, -3]  # integers, as docs/scenes.md writes them\n";
  synth::write_synthetic_trajectory((dir_ / "trajectory.h5").string(), t);
  analyze_run(dir_.string(), quiet_numbers_only());
  const std::string h5 = (dir_ / "analysis" / "analysis.h5").string();
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  double g[3] = {0, 0, 0};
  const hid_t a = H5Aopen(f, "gravity", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_DOUBLE, g);
  H5Aclose(a);
  H5Fclose(f);
  EXPECT_DOUBLE_EQ(g[2], -3.0);
  AnalyzeOptions o = quiet_numbers_only();
  o.gravity = Vec3d{0, 0, 9.81};  // upside down: the angle changes sign
  const auto before = read_doubles(h5, "/angle_of_repose/all_deg");
  analyze_run(dir_.string(), o);
  const auto after = read_doubles(h5, "/angle_of_repose/all_deg");
  EXPECT_FALSE(std::isnan(before[0]));
  EXPECT_GT(std::abs(before[0] - after[0]), 1.0);
}

TEST_F(Analyze, ClearErrors) {
  EXPECT_THROW(analyze_run(dir_.string(), quiet_numbers_only()), Error);  // no trajectory.h5
  auto t = tiny_run();
  t.drum.reset();
  synth::write_synthetic_trajectory((dir_ / "trajectory.h5").string(), t);
  try {
    analyze_run(dir_.string(), quiet_numbers_only());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/drum"), std::string::npos) << e.what();
  }
  AnalyzeOptions o = quiet_numbers_only();
  o.drum = DrumGeometry{{0, 0, 0}, {0, 1, 0}, 0.05, 0.1};
  EXPECT_EQ(analyze_run(dir_.string(), o), 0);
}

// Plots need /usr/bin/python3 with numpy, matplotlib and h5py (Debian python3-matplotlib,
// python3-h5py); without them the test is skipped, since analyze_run then only warns.
TEST_F(Analyze, WritesPlotsWhenMatplotlibIsPresent) {
  const std::string missing = missing_python_packages("/usr/bin/python3");
  if (!missing.empty()) GTEST_SKIP() << "no plots possible: " << missing;
  if (locate_plot_script("").empty()) GTEST_SKIP() << "scripts/plot_analysis.py not found (set TUMBLER_SOURCE_DIR)";
  synth::write_synthetic_trajectory((dir_ / "trajectory.h5").string(), tiny_run());
  AnalyzeOptions o;
  o.verbose = false;
  EXPECT_EQ(analyze_run(dir_.string(), o), 0);
  for (const char* png : kPngs) {
    const fs::path p = dir_ / "analysis" / png;
    EXPECT_TRUE(fs::exists(p) && fs::file_size(p) > 1000) << png;
  }
}
