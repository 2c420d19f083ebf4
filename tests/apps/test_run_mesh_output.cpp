// `tumbler run` writes its mesh walls into the trajectory (docs/output.md "Mesh walls"): a
// static floor and a paddle turning about z from t = 0.002 s, both from STL files; the file has
// both meshes' triangles, the paddle's vertices at each frame's time where the scene's rotation
// puts them (1e-12 m: a few ulps of O(0.1 m) coordinates), and an XDMF index that passes the
// reader-side checks. (Resume cutting mesh frames back: tests/io/test_trajectory_writer_mesh.cpp.)
#include <gtest/gtest.h>
#include <hdf5.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "../io/xdmf_check.hpp"
#include "tumbler_cli.hpp"

namespace {

namespace fs = std::filesystem;
using tumbler::test::fresh_dir;
using tumbler::test::run_tumbler;

const char* kScene = R"(
[simulation]
dt = 1e-5
end_time = 0.01

[[material]]
name = "steel"
youngs_modulus = 1e7

[[species]]
name = "bead"
shape = "sphere"
radius = 0.002
count = 0

[[particle]]
position = [0.03, 0.03, 0.01]

[[particle]]
position = [-0.03, 0.02, 0.02]

[[wall.mesh]]
name = "floor"
file = "floor.stl"

[[wall.mesh]]
name = "paddle"
file = "paddle.stl"
motion = "rotation"
axis = [0, 0, 1]
point = [0, 0, 0]
angular_velocity = 20.0
start_time = 0.002

[output]
every = 0.002
)";

// Facets of an ASCII STL (vertex order gives the outward normal; the stored one is a placeholder).
void write_stl(const fs::path& p, const std::vector<std::array<std::array<double, 3>, 3>>& facets) {
  std::ofstream out(p);
  out.precision(17);
  out << "solid s\n";
  for (const auto& f : facets) {
    out << " facet normal 0 0 1\n  outer loop\n";
    for (const auto& v : f) out << "   vertex " << v[0] << " " << v[1] << " " << v[2] << "\n";
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid s\n";
}

std::vector<double> read_doubles(hid_t f, const std::string& obj, std::vector<hsize_t>& dims) {
  dims.clear();
  if (H5Oexists_by_name(f, obj.c_str(), H5P_DEFAULT) <= 0) return {};
  const hid_t d = H5Dopen2(f, obj.c_str(), H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  dims.resize(std::size_t(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  H5Sclose(s);
  hsize_t n = 1;
  for (hsize_t k : dims) n *= k;
  std::vector<double> v(n);
  if (n) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  return v;
}

// The paddle's frame vertices against the scene's rotation of its load-time vertices; returns
// the number of frames checked.
int check_paddle_frames(const fs::path& h5) {
  const hid_t f = H5Fopen(h5.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  if (f < 0) return 0;
  std::vector<hsize_t> dims;
  const auto rest = read_doubles(f, "/walls/paddle/vertices", dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{4, 3}));
  read_doubles(f, "/walls/floor/triangles", dims);  // int32, read for its shape only
  EXPECT_EQ(dims, (std::vector<hsize_t>{2, 3}));
  long long count = 0;
  const hid_t g = H5Gopen2(f, "frames", H5P_DEFAULT);
  const hid_t a = H5Aopen(g, "count", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_LLONG, &count);
  H5Aclose(a);
  int checked = 0;
  for (long long k = 0; k < count; ++k) {
    char fr[32];
    std::snprintf(fr, sizeof fr, "%06lld", k);
    double t = 0;
    const hid_t gk = H5Gopen2(g, fr, H5P_DEFAULT);
    const hid_t at = H5Aopen(gk, "time", H5P_DEFAULT);
    H5Aread(at, H5T_NATIVE_DOUBLE, &t);
    H5Aclose(at);
    H5Gclose(gk);
    const auto v = read_doubles(f, std::string("/frames/") + fr + "/walls/paddle/vertices", dims);
    EXPECT_EQ(dims, (std::vector<hsize_t>{4, 3})) << fr;
    if (v.size() != rest.size()) continue;
    const double angle = t >= 0.002 ? 20.0 * (t - 0.002) : 0, c = std::cos(angle), s = std::sin(angle);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_NEAR(v[3 * i], c * rest[3 * i] - s * rest[3 * i + 1], 1e-12) << fr << " vertex " << i;
      EXPECT_NEAR(v[3 * i + 1], s * rest[3 * i] + c * rest[3 * i + 1], 1e-12) << fr << " vertex " << i;
      EXPECT_EQ(v[3 * i + 2], rest[3 * i + 2]) << fr << " vertex " << i;
    }
    EXPECT_LE(H5Lexists(f, (std::string("/frames/") + fr + "/walls/floor").c_str(), H5P_DEFAULT), 0);
    ++checked;
  }
  H5Gclose(g);
  H5Fclose(f);
  return checked;
}

TEST(RunMeshOutput, TrajectoryHasTheMeshesWhereTheyMoved) {
  const fs::path dir = fresh_dir("run_mesh_output", "run");
  write_stl(dir / "floor.stl",
            {{{{-0.1, -0.1, 0}, {0.1, -0.1, 0}, {0.1, 0.1, 0}}}, {{{-0.1, -0.1, 0}, {0.1, 0.1, 0}, {-0.1, 0.1, 0}}}});
  write_stl(dir / "paddle.stl",
            {{{{0.01, 0, 0}, {0.05, 0, 0}, {0.05, 0, 0.03}}}, {{{0.01, 0, 0}, {0.05, 0, 0.03}, {0.01, 0, 0.03}}}});
  std::ofstream(dir / "scene.toml") << kScene;
  const auto r = run_tumbler("run " + (dir / "scene.toml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(check_paddle_frames(dir / "out" / "trajectory.h5"), 6);  // t = 0, 0.002, ..., 0.01
  std::vector<tumbler::test::XdmfStep> steps;
  ASSERT_EQ(tumbler::test::check_xdmf_index(dir / "out" / "trajectory.xdmf", &steps), "");
  ASSERT_EQ(steps.size(), 6u);
  EXPECT_EQ(steps.back().points, 2);
  EXPECT_EQ(steps.back().triangles, (std::map<std::string, long long>{{"floor", 2}, {"paddle", 2}}));
}

}  // namespace
