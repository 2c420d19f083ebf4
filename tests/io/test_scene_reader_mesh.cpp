// Tests the [[wall.mesh]] keys of io/scene_reader: the file is read relative to the scene, the
// load-time transform and the motion are as documented (docs/scenes.md), the STL reader's
// warnings become scene warnings, and every bad key or value is an Error naming the key and what
// would be valid.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/scene_reader.hpp"

namespace {

namespace fs = std::filesystem;
using tumbler::Error;
using tumbler::MeshSpec;
using tumbler::Scene;
const double kPi = 3.141592653589793238462643383279502884;

const char* const kHead =
    "[simulation]\ndt = 1e-5\nend_time = 1.0\n"
    "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e8\n"
    "[[material]]\nname = \"steel\"\nyoungs_modulus = 2e11\n"
    "[[species]]\nname = \"s\"\nradius = 0.002\nmaterial = \"glass\"\ncount = 0\n";

// A folder with one open triangle (mm) and a file that is not an STL.
fs::path folder() {
  static const fs::path dir = [] {
    // One folder per process: ctest runs this file's tests as parallel processes.
    const fs::path d = fs::temp_directory_path() / ("tumbler_test_scene_mesh_" + std::to_string(::getpid()));
    fs::create_directories(d / "meshes");
    std::ofstream(d / "meshes" / "tri.stl") << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 10 0 0\n"
                                               "vertex 0 10 0\nendloop\nendfacet\nendsolid t\n";
    std::ofstream(d / "bad.stl") << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0\nendloop\n";
    return d;
  }();
  return dir;
}

Scene load(const std::string& mesh_table, const std::string& head = kHead) {
  const fs::path p = folder() / "scene.toml";
  std::ofstream(p) << head << mesh_table;
  return tumbler::io::load_scene(p.string());
}

std::string error_of(const std::string& mesh_table, const std::string& head = kHead) {
  try {
    load(mesh_table, head);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SceneReaderMesh, ReadsPlacementMotionAndWarnings) {
  const Scene s = load(
      "[[wall.mesh]]\nname = \"lid\"\nfile = \"meshes/tri.stl\"\nmaterial = \"steel\"\nscale = 0.001\n"
      "offset = [0, 0, 0.5]\nrotation = { axis = [0, 0, 1], angle_deg = 90 }\n"
      "motion = \"rotation\"\naxis = [0, 2, 0]\npoint = [0, 0, 0.1]\nrpm = 30\nstart_time = 0.25\n");
  ASSERT_EQ(s.meshes.size(), 1u);
  const MeshSpec& m = s.meshes[0];
  EXPECT_EQ(m.name, "lid");
  EXPECT_EQ(m.material, "steel");
  EXPECT_EQ(m.path, (folder() / "meshes/tri.stl").string());
  EXPECT_EQ(m.motion, MeshSpec::Motion::Rotation);
  EXPECT_DOUBLE_EQ(m.angular_velocity, 30 * 2 * kPi / 60);
  EXPECT_DOUBLE_EQ(m.axis[1], 1.0);  // normalised
  EXPECT_DOUBLE_EQ(m.point[2], 0.1);
  EXPECT_DOUBLE_EQ(m.start_time, 0.25);
  ASSERT_EQ(m.triangles.size(), 1u);
  ASSERT_EQ(m.vertices.size(), 3u);
  // (10 mm, 0, 0) scaled to 0.01 m, turned 90° about z to (0, 0.01, 0), lifted by 0.5 m.
  EXPECT_NEAR(m.vertices[1][0], 0.0, 1e-15);
  EXPECT_NEAR(m.vertices[1][1], 0.01, 1e-15);
  EXPECT_NEAR(m.vertices[1][2], 0.5, 1e-15);
  // One open triangle: the reader's open-edge warning, named by the scene key.
  bool warned = false;
  for (const auto& w : s.warnings)
    warned = warned || (w.find("wall.mesh[0]") != std::string::npos && w.find("open") != std::string::npos);
  EXPECT_TRUE(warned);
}

TEST(SceneReaderMesh, DefaultsAndTranslation) {
  const Scene s = load(
      "[[wall.mesh]]\nfile = \"meshes/tri.stl\"\nmaterial = \"glass\"\n"
      "[[wall.mesh]]\nfile = \"meshes/tri.stl\"\nmaterial = \"glass\"\nmotion = \"translation\"\n"
      "velocity = [0.1, 0, 0]\n");
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0].name, "mesh0");
  EXPECT_EQ(s.meshes[0].motion, MeshSpec::Motion::None);
  EXPECT_DOUBLE_EQ(s.meshes[0].scale, 1.0);
  EXPECT_DOUBLE_EQ(s.meshes[0].vertices[1][0], 10.0);
  EXPECT_EQ(s.meshes[1].motion, MeshSpec::Motion::Translation);
  EXPECT_DOUBLE_EQ(s.meshes[1].velocity[0], 0.1);
}

TEST(SceneReaderMesh, BadInputsNameTheKey) {
  const std::string ok = "[[wall.mesh]]\nfile = \"meshes/tri.stl\"\nmaterial = \"glass\"\n";
  const struct {
    const char* label;
    std::string text;
    std::vector<std::string> expect;
  } cases[] = {
      {"unknown key", ok + "scael = 2\n", {"wall.mesh[0].scael", "did you mean 'scale'"}},
      {"missing file key", "[[wall.mesh]]\nmaterial = \"glass\"\n", {"wall.mesh[0].file", "missing"}},
      {"file not found",
       "[[wall.mesh]]\nfile = \"nope.stl\"\nmaterial = \"glass\"\n",
       {"wall.mesh[0].file", "does not exist"}},
      {"bad STL", "[[wall.mesh]]\nfile = \"bad.stl\"\nmaterial = \"glass\"\n", {"wall.mesh[0].file", "bad.stl"}},
      {"unknown material",
       "[[wall.mesh]]\nfile = \"meshes/tri.stl\"\nmaterial = \"glas\"\n",
       {"wall.mesh[0].material", "glass"}},
      {"scale", ok + "scale = 0\n", {"wall.mesh[0].scale", "> 0"}},
      {"offset", ok + "offset = [1, 2]\n", {"wall.mesh[0].offset", "3 numbers"}},
      {"rotation zero axis", ok + "rotation = { axis = [0, 0, 0], angle_deg = 10 }\n", {"rotation.axis", "zero"}},
      {"rotation no angle", ok + "rotation = { axis = [0, 0, 1] }\n", {"rotation.angle_deg", "missing"}},
      {"rotation unknown key", ok + "rotation = { axis = [0, 0, 1], angle = 3 }\n", {"rotation.angle", "angle_deg"}},
      {"unknown motion", ok + "motion = \"spin\"\n", {"wall.mesh[0].motion", "\"rotation\""}},
      {"speed twice", ok + "motion = \"rotation\"\naxis = [0, 1, 0]\nperiod = 2\nrpm = 30\n", {"rpm", "twice"}},
      {"speed missing", ok + "motion = \"rotation\"\naxis = [0, 1, 0]\n", {"wall.mesh[0].period", "missing"}},
      {"axis missing", ok + "motion = \"rotation\"\nperiod = 2\n", {"wall.mesh[0].axis", "missing"}},
      {"zero motion axis", ok + "motion = \"rotation\"\naxis = [0, 0, 0]\nperiod = 2\n", {"wall.mesh[0].axis", "zero"}},
      {"period <= 0", ok + "motion = \"rotation\"\naxis = [0, 1, 0]\nperiod = -1\n", {"wall.mesh[0].period", "> 0"}},
      {"rotation key without rotation", ok + "rpm = 10\n", {"wall.mesh[0].rpm", "only used with motion"}},
      {"velocity without translation", ok + "velocity = [1, 0, 0]\n", {"wall.mesh[0].velocity", "translation"}},
      {"translation without velocity", ok + "motion = \"translation\"\n", {"wall.mesh[0].velocity", "missing"}},
      {"start_time of a still mesh", ok + "start_time = 1\n", {"wall.mesh[0].start_time", "moving"}},
      {"duplicate name", ok + "name = \"a\"\n" + ok + "name = \"a\"\n", {"wall.mesh[1].name", "duplicate"}},
      {"name with a slash", ok + "name = \"a/b\"\n", {"wall.mesh[0].name", "'/'"}},
      {"name '.'", ok + "name = \".\"\n", {"wall.mesh[0].name", "trajectory"}},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    for (const auto& e : c.expect)
      EXPECT_NE(msg.find(e), std::string::npos) << c.label << ": '" << e << "' not in: " << msg;
  }
}

}  // namespace
