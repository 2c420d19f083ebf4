// A real-client test of the XDMF index: ParaView's pvpython opens the trajectory.xdmf of a
// small trajectory written here (tests/io/pv_check.py) and must see every frame, every
// particle, every documented array with its component count, and a working Tensor Glyph;
// with mesh walls, the particles and each mesh as blocks of the last time step, a moving mesh
// where its motion puts it.
// Skipped, with the reason, when pvpython is not installed (Debian: python3-paraview).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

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

// TUMBLER_SOURCE_DIR when set, else the folder of this source file.
std::string pv_check_script() {
  const char* src = std::getenv("TUMBLER_SOURCE_DIR");
  return src ? std::string(src) + "/tests/io/pv_check.py" : (fs::path(__FILE__).parent_path() / "pv_check.py").string();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::absolute(fs::path(::testing::TempDir()) / name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// pv_check.py on dir/trajectory.xdmf: its JSON line, or "" (with a failure) when it printed none.
std::string pv_check(const std::string& pvpython, const fs::path& dir, int& rc) {
  const std::string out = run("timeout 120 " + pvpython + " --force-offscreen-rendering " + pv_check_script() + " " +
                                  dir.string() + "/trajectory.xdmf 2>&1",
                              rc);
  const auto at = out.find("PVCHECK ");
  if (at == std::string::npos) {
    ADD_FAILURE() << "pvpython (rc " << rc << ") printed no result:\n" << out;
    return "";
  }
  return out.substr(at + 8, out.find('\n', at) - at - 8);
}

TEST(ParaView, OpensTheXdmfIndex) {
  const std::string pvpython = find_pvpython();
  if (pvpython.empty()) GTEST_SKIP() << "pvpython not found (install python3-paraview, or set TUMBLER_PVPYTHON)";
  ASSERT_TRUE(fs::exists(pv_check_script())) << pv_check_script();

  const fs::path dir = fresh_dir("tumbler_test_paraview");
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
  const std::string json = pv_check(pvpython, dir, rc);
  ASSERT_FALSE(json.empty());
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

// One block of pv_check.py's last time step: points, cells, bounds (xmin, xmax, ymin, ...).
struct Block {
  long points = -1, cells = -1;
  std::vector<double> bounds;
};
Block block(const std::string& json, const std::string& name) {
  Block b;
  std::smatch m;
  const std::regex re("\\{\"name\": \"" + name +
                      "\", \"points\": (\\d+), \"cells\": (\\d+), \"bounds\": \\[([^\\]]*)\\]\\}");
  if (!std::regex_search(json, m, re)) return b;
  b.points = std::stol(m[1]);
  b.cells = std::stol(m[2]);
  std::stringstream in(m[3].str());
  for (std::string x; std::getline(in, x, ',');) b.bounds.push_back(std::stod(x));
  return b;
}

// A static floor and a paddle turning a quarter turn about z in the 1 s of the run: at the last
// time step ParaView shows the particles, both meshes with their triangles, and the paddle
// turned from the x axis onto the y axis.
TEST(ParaView, ShowsMeshWallsBesideTheParticles) {
  const std::string pvpython = find_pvpython();
  if (pvpython.empty()) GTEST_SKIP() << "pvpython not found (install python3-paraview, or set TUMBLER_PVPYTHON)";
  const fs::path dir = fresh_dir("tumbler_test_paraview_mesh");
  std::vector<TrajectoryWriter::Species> species(1);
  species[0].name = "bead";
  species[0].material = "glass";
  species[0].semi_axes = {0.001, 0.001, 0.001};
  TrajectoryWriter::Metadata meta;
  meta.backend = "serial";
  meta.precision = "double";
  meta.dt = 1e-5;
  tumbler::MeshSpec floor;
  floor.name = "floor";
  floor.vertices = {{-0.3, -0.3, -0.01}, {0.3, -0.3, -0.01}, {0.3, 0.3, -0.01}, {-0.3, 0.3, -0.01}};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  tumbler::MeshSpec paddle;
  paddle.name = "paddle";
  paddle.vertices = {{0.1, 0, 0}, {0.2, 0, 0}, {0.2, 0, 0.1}, {0.1, 0, 0.1}};
  paddle.triangles = {{0, 1, 2}, {0, 2, 3}};
  paddle.motion = tumbler::MeshSpec::Motion::Rotation;
  paddle.axis = {0, 0, 1};
  paddle.point = {0, 0, 0};
  paddle.angular_velocity = M_PI / 2;  // rad/s: a quarter turn by t = 1 s
  {
    TrajectoryWriter w =
        TrajectoryWriter::create((dir / "trajectory.h5").string(), meta, species, tumbler::DrumSpec{}, {floor, paddle});
    for (int f = 0; f < 3; ++f) {
      tumbler::HostParticles p;
      p.allocate(std::size_t(2 + f));
      for (int i = 0; i < 2 + f; ++i) {
        p.x(std::size_t(i), 0) = 0.01 * i;
        p.q(std::size_t(i), 0) = 1;
        p.id(std::size_t(i)) = i;
      }
      w.write_frame(p, 0.5 * f, 50000 * f, 0);
    }
  }
  int rc = 0;
  const std::string json = pv_check(pvpython, dir, rc);
  ASSERT_FALSE(json.empty());
  SCOPED_TRACE(json);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(json.find("\"times\": [0.0, 0.5, 1.0]"), std::string::npos);
  const Block particles = block(json, "particles"), f = block(json, "floor"), p = block(json, "paddle");
  EXPECT_EQ(particles.points, 4);
  EXPECT_EQ(f.cells, 2);
  EXPECT_EQ(f.points, 4);
  EXPECT_EQ(p.cells, 2);
  ASSERT_EQ(p.bounds.size(), 6u);
  // (0.1..0.2, 0, 0..0.1) turned by +90 degrees about z: (0, 0.1..0.2, 0..0.1).
  const double want[6] = {0, 0, 0.1, 0.2, 0, 0.1};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(p.bounds[std::size_t(k)], want[k], 1e-9) << k;
}

}  // namespace
