// Tests the scene's given particles (io/scene_reader [[particle]], io/initial_state CSV): values
// as given, the documented defaults and conversions (axis-angle to quaternion, normalisation
// with a warning), and every bad input as a tumbler::Error naming the file, the line or key, the
// value and what is valid. Trajectory frames are covered end to end in tests/apps.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/initial_state.hpp"
#include "io/scene_reader.hpp"

namespace fs = std::filesystem;

namespace {

using tumbler::Error;
using tumbler::Scene;
using tumbler::io::parse_scene;

// Two sphere species and an ellipsoid in a drum of radius 0.05 m, length 0.1 m along y; no
// insertion, so the scene's particles are all it has.
const char* kHead = R"(
[simulation]
dt = 1e-5
end_time = 0.1

[[material]]
name = "glass"
youngs_modulus = 1e7

[[species]]
name = "small"
radius = 0.002

[[species]]
name = "large"
radius = 0.004

[[species]]
name = "egg"
shape = "superquadric"
semi_axes = [0.002, 0.002, 0.006]

[wall.drum]
radius = 0.05
length = 0.1
period = 2
)";

std::string with(const std::string& extra) { return std::string(kHead) + extra; }

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("tumbler_initial_state_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Writes `csv` next to a scene that reads it, parses the scene from that folder.
Scene scene_with_csv(const std::string& csv, const std::string& extra = "") {
  const fs::path d = scratch();
  std::ofstream(d / "pack.csv") << csv;
  return parse_scene(with("[initial_state]\nfile = \"pack.csv\"\n" + extra), (d / "scene.toml").string());
}

// The message of the Error the call throws ("" when it does not throw).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::string& msg, const std::vector<std::string>& parts) {
  ASSERT_FALSE(msg.empty()) << "no error";
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "missing \"" << p << "\" in: " << msg;
}

TEST(InitialState, ParticleKeysAsGivenAndDefaults) {
  const Scene s = parse_scene(with(R"(
[[particle]]
species = "large"
position = [0.01, -0.02, 0.0]
velocity = [0.5, 0, -1]
angular_velocity = [0, 20, 0]
orientation = [0, 0, 0, 1]

[[particle]]
species = "egg"
position = [-0.02, 0.0, 0.0]
rotation_axis = [0, 2, 0]
rotation_angle = 1.5707963267948966

[[particle]]
species = "small"
position = [0, 0.03, 0]
)"),
                              "s.toml");
  ASSERT_EQ(s.particles.size(), 3u);
  EXPECT_TRUE(s.warnings.empty());
  for (const auto& sp : s.species) EXPECT_EQ(sp.count, 0);  // count may be left out
  const auto& a = s.particles[0];
  EXPECT_EQ(a.species, 1);
  EXPECT_EQ(a.position, (tumbler::Vec3d{0.01, -0.02, 0.0}));
  EXPECT_EQ(a.velocity, (tumbler::Vec3d{0.5, 0, -1}));
  EXPECT_EQ(a.angular_velocity, (tumbler::Vec3d{0, 20, 0}));
  EXPECT_EQ(a.orientation, (std::array<double, 4>{0, 0, 0, 1}));
  EXPECT_NE(a.origin.find("s.toml:"), std::string::npos);
  EXPECT_NE(a.origin.find("particle[0]"), std::string::npos);
  // A quarter turn about y: [cos 45°, 0, sin 45°, 0] (the axis is normalised).
  const auto& b = s.particles[1];
  EXPECT_NEAR(b.orientation[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(b.orientation[1], 0, 1e-15);
  EXPECT_NEAR(b.orientation[2], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(b.orientation[3], 0, 1e-15);
  const auto& c = s.particles[2];
  EXPECT_EQ(c.velocity, (tumbler::Vec3d{0, 0, 0}));
  EXPECT_EQ(c.orientation, (std::array<double, 4>{1, 0, 0, 0}));
}

TEST(InitialState, NonUnitQuaternionIsNormalisedWithAWarning) {
  const Scene s = parse_scene(with("[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\norientation = [2, 0, 0, 2]\n"),
                              "s.toml");
  ASSERT_EQ(s.particles.size(), 1u);
  EXPECT_NEAR(s.particles[0].orientation[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(s.particles[0].orientation[3], std::sqrt(0.5), 1e-15);
  ASSERT_EQ(s.warnings.size(), 1u);
  expect_error(s.warnings[0], {"s.toml:", "particle[0].orientation", "[2, 0, 0, 2]", "length 2.828", "normalised"});
  // Rounding-level deviations (1e-7) are taken silently.
  const Scene t = parse_scene(with("[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\norientation = [1.0000001, 0, 0, 0]\n"),
                              "s.toml");
  EXPECT_TRUE(t.warnings.empty());
}

TEST(InitialState, CsvColumnsInAnyOrderWithDefaults) {
  const Scene s = scene_with_csv(
      "# a packing\n"
      "x, y, z, species, wy, qw, qx, qy, qz\n"
      "0.01, 0, 0, small, 3.5, 1, 0, 0, 0\n"
      "\n"
      "-0.01, 0.02, 0.0, egg, 0, 0, 1, 0, 0\n");
  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.initial_state.count, 2);
  EXPECT_EQ(s.particles[0].species, 0);
  EXPECT_EQ(s.particles[0].position, (tumbler::Vec3d{0.01, 0, 0}));
  EXPECT_EQ(s.particles[0].angular_velocity, (tumbler::Vec3d{0, 3.5, 0}));
  EXPECT_EQ(s.particles[0].velocity, (tumbler::Vec3d{0, 0, 0}));
  EXPECT_EQ(s.particles[1].species, 2);
  EXPECT_EQ(s.particles[1].orientation, (std::array<double, 4>{0, 1, 0, 0}));
  EXPECT_NE(s.particles[1].origin.find("pack.csv:5"), std::string::npos);
}

TEST(InitialState, FileParticlesComeFirstThenParticleTables) {
  const Scene s = scene_with_csv("species,x,y,z\nsmall,0.02,0,0\n", "[[particle]]\nspecies = \"large\"\nposition = [-0.02, 0, 0]\n");
  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.particles[0].species, 0);
  EXPECT_EQ(s.particles[1].species, 1);
}

TEST(InitialState, OverlapsBelowTheGuardLimitWarnWithTheDeepest) {
  // Spheres of 2 mm: 0.1 mm and 0.3 mm overlaps (5% and 15% of the radius, below the 20% limit).
  const Scene s = parse_scene(with(R"(
[[particle]]
species = "small"
position = [0, 0, 0]
[[particle]]
species = "small"
position = [0.0039, 0, 0]
[[particle]]
species = "small"
position = [0, 0, 0.0037]
)"),
                              "s.toml");
  const auto g = tumbler::io::given_particle_overlaps(s);
  EXPECT_EQ(g.pairs_touching, 2u);
  EXPECT_NEAR(g.pair_ratio, 0.15, 1e-12);
  EXPECT_NEAR(g.pair_depth, 3e-4, 1e-15);
  EXPECT_EQ(g.pair_a, 0u);
  EXPECT_EQ(g.pair_b, 2u);
  ASSERT_EQ(s.warnings.size(), 1u);
  expect_error(s.warnings[0], {"2 given particle pair(s) overlap", "particle[0]", "particle[2]", "15%"});
}

TEST(InitialState, SuperquadricOverlapUsesTheNarrowPhase) {
  // Two upright eggs (c = 6 mm along z) side by side 3.8 mm apart: 0.2 mm overlap across the
  // 2 mm semi-axes (10%); bounding spheres would claim 8.2 mm.
  const Scene s = parse_scene(with(R"(
[[particle]]
species = "egg"
position = [0, 0, 0]
[[particle]]
species = "egg"
position = [0.0038, 0, 0]
)"),
                              "s.toml");
  const auto g = tumbler::io::given_particle_overlaps(s);
  EXPECT_NEAR(g.pair_depth, 2e-4, 1e-9);
  EXPECT_NEAR(g.pair_ratio, 0.1, 1e-6);
}

TEST(InitialState, WallOverlapIsMeasuredAndReported) {
  // A 4 mm sphere 1 mm into the mantle (25% of its radius): above the guard's 20%.
  const std::string p = "[[particle]]\nspecies = \"large\"\nposition = [0, 0, -0.047]\n";
  expect_error(error_of([&] { parse_scene(with(p), "s.toml"); }),
               {"particle[0]", "the drum mantle", "25%", "guard_max_overlap = 0.2", "move the particle inwards"});
  // With the guard off it is a warning.
  const Scene s = parse_scene(with(p + "[numerics]\nguard = false\n"), "s.toml");
  ASSERT_EQ(s.warnings.size(), 1u);
  expect_error(s.warnings[0], {"wall overlap", "the drum mantle", "25%"});
}

struct Bad {
  const char* label;
  std::string extra;   // appended to kHead ([[particle]] / [initial_state])
  std::string csv;     // pack.csv, when non-empty
  std::vector<std::string> expect;
};

std::vector<Bad> bad_cases() {
  const std::string csv_scene = "[initial_state]\nfile = \"pack.csv\"\n";
  return {
      {"unknown_species", "[[particle]]\nspecies = \"smal\"\nposition = [0, 0, 0]\n", "",
       {"s.toml:", "particle[0].species", "\"smal\"", "did you mean \"small\"", "\"small\", \"large\", \"egg\""}},
      {"missing_species_many", "[[particle]]\nposition = [0, 0, 0]\n", "", {"particle[0].species", "required", "exactly one species"}},
      {"missing_position", "[[particle]]\nspecies = \"small\"\n", "", {"particle[0].position", "required", "(m)"}},
      {"unknown_key", "[[particle]]\nspecies = \"small\"\nposition = [0, 0, 0]\nspin = [0, 0, 1]\n", "",
       {"particle[0].spin", "unknown key", "angular_velocity"}},
      {"short_position", "[[particle]]\nspecies = \"small\"\nposition = [0, 0]\n", "", {"particle[0].position", "has 2 elements, expected 3"}},
      {"zero_quaternion", "[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\norientation = [0, 0, 0, 0]\n", "",
       {"particle[0].orientation", "zero length", "unit quaternion"}},
      {"quaternion_three", "[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\norientation = [1, 0, 0]\n", "",
       {"particle[0].orientation", "has 3 elements, expected 4"}},
      {"orientation_twice",
       "[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\norientation = [1, 0, 0, 0]\nrotation_axis = [0, 0, 1]\nrotation_angle = 1\n", "",
       {"particle[0].rotation_axis", "given twice", "rotation_angle (rad)"}},
      {"axis_without_angle", "[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\nrotation_axis = [0, 0, 1]\n", "",
       {"particle[0].rotation_axis", "go together"}},
      {"zero_axis", "[[particle]]\nspecies = \"egg\"\nposition = [0, 0, 0]\nrotation_axis = [0, 0, 0]\nrotation_angle = 1\n", "",
       {"particle[0].rotation_axis", "zero vector"}},
      {"outside_drum_radially", "[[particle]]\nspecies = \"small\"\nposition = [0, 0, 0.06]\n", "",
       {"particle[0]", "outside the drum", "distance from the axis 0.06", "radius = 0.05"}},
      {"outside_drum_axially", "[[particle]]\nspecies = \"small\"\nposition = [0, 0.07, 0]\n", "",
       {"particle[0]", "outside the drum", "axial offset 0.07", "length/2 = 0.05"}},
      {"behind_plane",
       "[[wall.plane]]\npoint = [0, 0, -0.01]\nnormal = [0, 0, 1]\n[[particle]]\nspecies = \"small\"\nposition = [0, 0, -0.02]\n", "",
       {"particle[0]", "behind wall.plane[0]", "normal points to"}},
      {"overlap_above_guard",
       "[[particle]]\nspecies = \"small\"\nposition = [0, 0, 0]\n[[particle]]\nspecies = \"large\"\nposition = [0.005, 0, 0]\n", "",
       {"s.toml:", "particle[0]: overlaps", "particle[1]", "by 0.001 m = 50%", "guard_max_overlap = 0.2", "move the particles apart"}},
      {"overlap_above_own_limit",
       "[numerics]\nguard_max_overlap = 0.05\n[[particle]]\nspecies = \"small\"\nposition = [0, 0, 0]\n[[particle]]\nspecies = "
       "\"small\"\nposition = [0.0038, 0, 0]\n", "",
       {"10%", "guard_max_overlap = 0.05"}},
      {"initial_state_no_file", "[initial_state]\nformat = \"csv\"\n", "", {"initial_state.file", "required"}},
      {"initial_state_unknown_format", "[initial_state]\nfile = \"pack.dat\"\n", "", {"initial_state.format", "required", "\"csv\" or \"trajectory\""}},
      {"initial_state_frame_with_csv", csv_scene + "frame = 2\n", "species,x,y,z\n", {"initial_state.frame", "not of a CSV file"}},
      {"initial_state_frame_and_time", "[initial_state]\nfile = \"run.h5\"\nframe = 2\ntime = 0.5\n", "", {"initial_state.time", "both frame and time"}},
      {"csv_missing_file", "[initial_state]\nfile = \"nothere.csv\"\n", "", {"initial_state.file", "cannot open", "nothere.csv"}},
      {"csv_unknown_column", csv_scene, "species,x,y,z,vz,omega\n", {"pack.csv:1", "unknown column \"omega\"", "wx, wy, wz"}},
      {"csv_missing_column", csv_scene, "species,x,y\nsmall,0,0\n", {"pack.csv:1", "required column \"z\" is missing"}},
      {"csv_repeated_column", csv_scene, "species,x,y,z,x\n", {"pack.csv:1", "\"x\" appears twice"}},
      {"csv_partial_quaternion", csv_scene, "species,x,y,z,qw,qx\n", {"pack.csv:1", "2 of the four orientation columns"}},
      {"csv_field_count", csv_scene, "species,x,y,z\nsmall,0,0,0\nsmall,0.01,0\n", {"pack.csv:3", "3 fields", "4 columns"}},
      {"csv_not_a_number", csv_scene, "species,x,y,z\nsmall,0,0,1e-3m\n", {"pack.csv:2 column z", "\"1e-3m\"", "finite number"}},
      {"csv_nan", csv_scene, "species,x,y,z\nsmall,0,nan,0\n", {"pack.csv:2 column y", "not a finite number"}},
      {"csv_unknown_species", csv_scene, "species,x,y,z\nsmall,0,0,0\nhuge,0.01,0,0\n",
       {"pack.csv:3 column species", "unknown species \"huge\"", "\"small\", \"large\", \"egg\""}},
      {"csv_zero_quaternion", csv_scene, "species,x,y,z,qw,qx,qy,qz\negg,0,0,0,0,0,0,0\n", {"pack.csv:2", "zero length"}},
      {"csv_empty", csv_scene, "# nothing\n", {"pack.csv", "no header line"}},
      {"csv_outside_drum", csv_scene, "species,x,y,z\nsmall,0.1,0,0\n", {"pack.csv:2", "outside the drum"}},
  };
}

class BadInitialState : public ::testing::TestWithParam<Bad> {};

TEST_P(BadInitialState, ThrowsErrorNamingWhereWhatAndValid) {
  const Bad& b = GetParam();
  const fs::path d = scratch();
  if (!b.csv.empty()) std::ofstream(d / "pack.csv") << b.csv;
  const std::string msg = error_of([&] { parse_scene(with(b.extra), (d / "s.toml").string()); });
  expect_error(msg, b.expect);
  if (!msg.empty() && b.csv.empty() && b.extra.find("[initial_state]") == std::string::npos) {
    EXPECT_NE(msg.find("s.toml"), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(InitialState, BadInitialState, ::testing::ValuesIn(bad_cases()),
                         [](const auto& info) { return std::string(info.param.label); });

}  // namespace
