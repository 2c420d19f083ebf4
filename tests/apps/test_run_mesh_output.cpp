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

// A drum made of a mesh: 12 facets round +y (vertices at R = 0.05 m, length 0.02 m, open ends),
// turning at 10 rad/s from t = 0, with two beads in it. `tumbler analyze` takes the drum from the
// rotating mesh (radius R, length 0.02 m) and cuts the mesh with each snapshot's plane (the
// drum's middle): every facet gives two segments (its two triangles), 24 in all, whose ends lie on
// the facet's edges at radius R or on its diagonal at R cos(pi / 12); in the cross-section they
// turn with the drum by 10 t. Tolerance 1e-12 m on lengths, 1e-9 rad on angles.
TEST(RunMeshOutput, AnalyzeCutsTheMeshDrumInItsSnapshots) {
  const fs::path dir = fresh_dir("run_mesh_output", "analyze");
  const int n = 12;
  const double R = 0.05, L = 0.02, pi = 3.141592653589793;
  std::vector<std::array<std::array<double, 3>, 3>> facets;
  for (int k = 0; k < n; ++k) {
    const double a0 = 2 * pi * k / n + pi / n, a1 = 2 * pi * (k + 1) / n + pi / n;
    const std::array<double, 3> p0{R * std::cos(a0), -0.5 * L, R * std::sin(a0)}, p1{R * std::cos(a1), -0.5 * L, R * std::sin(a1)};
    const std::array<double, 3> q0{p0[0], 0.5 * L, p0[2]}, q1{p1[0], 0.5 * L, p1[2]};
    facets.push_back({p0, q1, p1});  // normals towards the axis
    facets.push_back({p0, q0, q1});
  }
  write_stl(dir / "drum.stl", facets);
  std::ofstream(dir / "scene.toml") << R"(
[simulation]
dt = 1e-5
end_time = 0.02
gravity = [0, 0, -9.81]

[[material]]
name = "steel"
youngs_modulus = 1e7

[[species]]
name = "small"
shape = "sphere"
radius = 0.002
count = 0

[[species]]
name = "large"
shape = "sphere"
radius = 0.003
count = 0

[[particle]]
species = "small"
position = [0.0, 0.0, -0.04]

[[particle]]
species = "large"
position = [0.01, 0.0, -0.04]

[[wall.mesh]]
name = "drum"
file = "drum.stl"
motion = "rotation"
axis = [0, 1, 0]
point = [0, 0, 0]
angular_velocity = 10.0

[output]
every = 0.005
)";
  auto r = run_tumbler("run " + (dir / "scene.toml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  r = run_tumbler("analyze " + (dir / "out").string() + " --no-plots --snapshots 0,0.015");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("drum from /walls/drum: radius 0.05 m, length 0.02 m"), std::string::npos) << r.out;
  const hid_t f = H5Fopen((dir / "out" / "analysis" / "analysis.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const auto& [frame, t] : {std::pair<const char*, double>{"000000", 0.0}, {"000003", 0.015}}) {
    std::vector<hsize_t> dims;
    const auto seg = read_doubles(f, std::string("/snapshots/") + frame + "/wall_segments", dims);
    ASSERT_EQ(seg.size(), 4u * 2 * n) << frame;
    int on_edges = 0;
    for (std::size_t i = 0; i < seg.size(); i += 2) {
      const double rho = std::hypot(seg[i], seg[i + 1]);
      if (std::abs(rho - R) < 1e-12) {
        // A facet edge. Turning about +y by 10 t takes a world point at angle a (x = R cos a,
        // z = R sin a) to a − 10 t; seen from +y with x along e_up × axis = (−1, 0, 0) and
        // height z, world angle a shows at pi − a. So pi − (shown angle) + 10 t is a rest angle
        // (2k + 1) pi / n.
        const double a = pi - std::atan2(seg[i + 1], seg[i]) + 10.0 * t - pi / n;
        const double k = a / (2 * pi / n);
        EXPECT_NEAR(k, std::round(k), 1e-9 * n) << frame << " end " << i / 2;
        ++on_edges;
      } else {
        EXPECT_NEAR(rho, R * std::cos(pi / n), 1e-12) << frame << " end " << i / 2;
      }
    }
    EXPECT_EQ(on_edges, 2 * n) << frame;  // each facet: two ends on its edges, two on its diagonal
  }
  H5Fclose(f);
}

}  // namespace
