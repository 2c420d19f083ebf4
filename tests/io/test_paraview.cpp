// A real-client test of the XDMF index: ParaView's pvpython opens the trajectory.xdmf of a
// small trajectory written here (tests/io/pv_check.py) and must see every frame, every
// particle, every documented array with its component count, and a working Tensor Glyph.
// Skipped, with the reason, when pvpython is not installed (Debian: python3-paraview).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <string>

#include "io/trajectory_writer.hpp"

namespace {

namespace fs = std::filesystem;
using tumbler::io::TrajectoryWriter;

std::string find_pvpython() {
  if (const char* env = std::getenv("TUMBLER_PVPYTHON")) return env;
  for (const char* p : {"/usr/bin/pvpython", "/usr/local/bin/pvpython"})
    if (fs::exists(p)) return p;
  return "";
}

std::string run(const std::string& cmd, int& rc) {
  std::string out;
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) {
    rc = -1;
    return out;
  }
  char buf[4096];
  while (std::fgets(buf, sizeof buf, f)) out += buf;
  const int st = pclose(f);
  rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

TEST(ParaView, OpensTheXdmfIndex) {
  const std::string pvpython = find_pvpython();
  if (pvpython.empty()) GTEST_SKIP() << "pvpython not found (install python3-paraview, or set TUMBLER_PVPYTHON)";
  // TUMBLER_SOURCE_DIR when set, else the folder of this source file.
  const char* src = std::getenv("TUMBLER_SOURCE_DIR");
  const std::string script =
      src ? std::string(src) + "/tests/io/pv_check.py" : (fs::path(__FILE__).parent_path() / "pv_check.py").string();
  ASSERT_TRUE(fs::exists(script)) << script;

  const fs::path dir = fs::absolute(fs::path(::testing::TempDir()) / "tumbler_test_paraview");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "trajectory.h5").string();
  std::vector<TrajectoryWriter::Species> species(2);
  species[0].name = "small";
  species[0].material = "glass";
  species[0].semi_axes = {0.001, 0.001, 0.001};
  species[1].name = "prolate";
  species[1].material = "glass";
  species[1].shape = tumbler::ShapeKind::Superquadric;
  species[1].semi_axes = {0.001, 0.002, 0.001};
  TrajectoryWriter::Metadata meta;
  meta.backend = "serial";
  meta.precision = "double";
  meta.dt = 1e-5;
  tumbler::DrumSpec drum;
  const std::vector<std::size_t> counts = {0, 3, 5, 8};  // the first frame is before insertion
  {
    TrajectoryWriter w = TrajectoryWriter::create(path, meta, species, drum);
    for (std::size_t f = 0; f < counts.size(); ++f) {
      tumbler::HostParticles p;
      p.allocate(counts[f]);
      for (std::size_t i = 0; i < counts[f]; ++i) {
        p.x(i, 0) = 0.003 * double(i);
        p.x(i, 1) = 0.001 * double(f);
        p.x(i, 2) = 0;
        p.q(i, 0) = std::cos(0.1 * double(i));
        p.q(i, 3) = std::sin(0.1 * double(i));
        p.species(i) = int(i % 2);
        p.id(i) = std::int64_t(i);
      }
      w.write_frame(p, 0.5 * double(f), std::int64_t(f) * 50000, 0);
    }
  }

  int rc = 0;
  const std::string out = run("timeout 120 " + pvpython + " --force-offscreen-rendering " + script + " " +
                                  dir.string() + "/trajectory.xdmf 2>&1",
                              rc);
  const auto at = out.find("PVCHECK ");
  ASSERT_NE(at, std::string::npos) << "pvpython (rc " << rc << ") printed no result:\n" << out;
  const std::string json = out.substr(at + 8, out.find('\n', at) - at - 8);
  SCOPED_TRACE(json);
  EXPECT_EQ(rc, 0);
  // Time steps and points per step.
  EXPECT_NE(json.find("\"times\": [0.0, 0.5, 1.0, 1.5]"), std::string::npos);
  EXPECT_NE(json.find("\"points\": [0, 3, 5, 8]"), std::string::npos);
  // Every documented array, with its component count.
  const std::map<std::string, int> arrays = {
      {"id", 1},          {"species", 1},   {"velocity", 3},   {"angular_velocity", 3},
      {"orientation", 4}, {"semi_axes", 3}, {"blockiness", 2}, {"shape_tensor", 9}};
  for (const auto& [name, comps] : arrays)
    EXPECT_NE(json.find("\"" + name + "\": " + std::to_string(comps)), std::string::npos) << name;
  // Tensor Glyph of the last frame produced geometry (8 particles x a sphere each).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"glyph_points\": (-?\\d+)")));
  EXPECT_GE(std::stol(m[1]), 8 * 10);
  EXPECT_NE(json.find("\"glyph_arrays\": [\"Normals\", \"species\"]"), std::string::npos)
      << "glyphs not coloured by species";
}

}  // namespace
