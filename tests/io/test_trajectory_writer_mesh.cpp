// Mesh walls in the trajectory (io/trajectory_writer.hpp, docs/output.md "Mesh walls"): the
// triangles and load-time vertices once in /walls, a moving mesh's vertices at every frame, an
// XDMF index whose time steps hold the particles and one Triangle grid per mesh, and --resume
// cutting the mesh frames back with the particle frames.
//
// The vertices of a frame are checked against the rigid motion written out by hand here
// (Rodrigues about the scene's axis and point, from start_time; v t for a translation), not
// against kernels/geometry/mesh_wall.hpp, to 1e-12 m: the coordinates are O(0.1 m), so this allows a few
// ulps of rounding in the rotation and nothing more.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/trajectory_reader.hpp"
#include "io/trajectory_writer.hpp"
#include "io/xdmf_check.hpp"

namespace {

namespace fs = std::filesystem;
using tumbler::MeshSpec;
using tumbler::Vec3d;
using tumbler::io::TrajectoryWriter;
using tumbler::test::check_xdmf_index;
using tumbler::test::XdmfStep;

std::string temp_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "tumbler_test_trajectory_writer_mesh" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::vector<TrajectoryWriter::Species> one_species() {
  TrajectoryWriter::Species a;
  a.name = "bead";
  a.material = "glass";
  a.semi_axes = {0.001, 0.001, 0.001};
  a.bounding_radius = 0.001;
  a.mass = 1e-5;
  return {a};
}

TrajectoryWriter::Metadata metadata() {
  TrajectoryWriter::Metadata m;
  m.backend = "serial";
  m.precision = "double";
  m.dt = 1e-5;
  return m;
}

// A static floor (two triangles), a paddle turning about a tilted axis through (0.1, 0, 0.05)
// from t = 0.05 s, and a plate sliding down from t = 0.
std::vector<MeshSpec> three_meshes() {
  MeshSpec floor;
  floor.name = "floor";
  floor.vertices = {{-0.1, -0.1, 0}, {0.1, -0.1, 0}, {0.1, 0.1, 0}, {-0.1, 0.1, 0}};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  MeshSpec paddle;
  paddle.name = "paddle";
  paddle.vertices = {{0.1, 0, 0.05}, {0.2, 0, 0.05}, {0.2, 0.01, 0.15}, {0.1, 0.01, 0.15}, {0.15, -0.02, 0.1}};
  paddle.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 4, 1}};
  paddle.motion = MeshSpec::Motion::Rotation;
  const double s = 1 / std::sqrt(3.0);
  paddle.axis = {s, -s, s};
  paddle.point = {0.1, 0, 0.05};
  paddle.angular_velocity = 7.5;
  paddle.start_time = 0.05;
  MeshSpec plate;
  plate.name = "plate";
  plate.vertices = {{0, 0, 0.3}, {0.05, 0, 0.3}, {0, 0.05, 0.3}};
  plate.triangles = {{0, 1, 2}};
  plate.motion = MeshSpec::Motion::Translation;
  plate.velocity = {0, 0.1, -0.5};
  return {floor, paddle, plate};
}

// Where vertex x of mesh m is at time t, from the scene's definition of the motion.
Vec3d expected_at(const MeshSpec& m, const Vec3d& x, double t) {
  const double tau = t >= m.start_time ? t - m.start_time : 0;
  if (m.motion == MeshSpec::Motion::Translation)
    return {x[0] + tau * m.velocity[0], x[1] + tau * m.velocity[1], x[2] + tau * m.velocity[2]};
  if (m.motion == MeshSpec::Motion::None) return x;
  const double a = m.angular_velocity * tau, c = std::cos(a), s = std::sin(a);
  const Vec3d& k = m.axis;
  const Vec3d r{x[0] - m.point[0], x[1] - m.point[1], x[2] - m.point[2]};
  const Vec3d kxr{k[1] * r[2] - k[2] * r[1], k[2] * r[0] - k[0] * r[2], k[0] * r[1] - k[1] * r[0]};
  const double kr = k[0] * r[0] + k[1] * r[1] + k[2] * r[2];
  Vec3d out;
  for (int d = 0; d < 3; ++d) out[d] = m.point[d] + c * r[d] + s * kxr[d] + (1 - c) * kr * k[d];
  return out;
}

tumbler::HostParticles particles(std::size_t n, int frame) {
  tumbler::HostParticles p;
  p.allocate(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.x(i, 0) = 0.01 * double(i);
    p.x(i, 2) = 0.01 * frame;
    p.q(i, 0) = 1;
    p.species(i) = 0;
    p.id(i) = std::int64_t(i);
  }
  return p;
}

// The dataset at `obj` (row-major), with its dimensions; empty when it does not exist.
template <class T>
std::vector<T> read_all(hid_t f, const std::string& obj, hid_t type, std::vector<hsize_t>* dims = nullptr) {
  if (H5Lexists(f, "frames", H5P_DEFAULT) <= 0) return {};
  for (std::size_t slash = obj.find('/', 1);; slash = obj.find('/', slash + 1)) {
    if (H5Lexists(f, obj.substr(0, slash).c_str(), H5P_DEFAULT) <= 0) return {};
    if (slash == std::string::npos) break;
  }
  const hid_t d = H5Dopen2(f, obj.c_str(), H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  std::vector<hsize_t> dd(std::size_t(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, dd.data(), nullptr);
  H5Sclose(s);
  hsize_t n = 1;
  for (hsize_t k : dd) n *= k;
  std::vector<T> v(n);
  if (n) H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  if (dims) *dims = dd;
  return v;
}

const double kTimes[] = {0, 0.05, 0.1, 0.2};

void write_frames(TrajectoryWriter& w, int from, int to) {
  for (int f = from; f < to; ++f) w.write_frame(particles(3 + std::size_t(f), f), kTimes[f], 5000 * f, 0);
}

// Every frame's moving-mesh vertices against expected_at; no per-frame data for the static mesh.
void expect_frames_match(const std::string& path, const std::vector<MeshSpec>& meshes, int frames) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (int k = 0; k < frames; ++k) {
    char fr[16];
    std::snprintf(fr, sizeof fr, "%06d", k);
    for (const MeshSpec& m : meshes) {
      SCOPED_TRACE(m.name + " frame " + fr);
      std::vector<hsize_t> dims;
      const auto v = read_all<double>(f, std::string("/frames/") + fr + "/walls/" + m.name + "/vertices",
                                      H5T_NATIVE_DOUBLE, &dims);
      if (m.motion == MeshSpec::Motion::None) {
        EXPECT_TRUE(v.empty()) << "a static mesh is stored once";
        continue;
      }
      ASSERT_EQ(dims, (std::vector<hsize_t>{m.vertices.size(), 3}));
      for (std::size_t i = 0; i < m.vertices.size(); ++i) {
        const Vec3d want = expected_at(m, m.vertices[i], kTimes[k]);
        for (int d = 0; d < 3; ++d) EXPECT_NEAR(v[3 * i + std::size_t(d)], want[std::size_t(d)], 1e-12) << i;
      }
    }
  }
  H5Fclose(f);
}

TEST(TrajectoryWriterMesh, WallsStoredOnceAndMovingVerticesEveryFrame) {
  const std::string dir = temp_dir("layout");
  const std::string path = dir + "/trajectory.h5";
  const auto meshes = three_meshes();
  {
    TrajectoryWriter w = TrajectoryWriter::create(path, metadata(), one_species(), tumbler::DrumSpec{}, meshes);
    ASSERT_EQ(w.meshes().size(), 3u);
    write_frames(w, 0, 4);
  }
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const MeshSpec& m : meshes) {
    SCOPED_TRACE(m.name);
    std::vector<hsize_t> dt, dv;
    const auto tri = read_all<int>(f, "/walls/" + m.name + "/triangles", H5T_NATIVE_INT, &dt);
    const auto v = read_all<double>(f, "/walls/" + m.name + "/vertices", H5T_NATIVE_DOUBLE, &dv);
    ASSERT_EQ(dt, (std::vector<hsize_t>{m.triangles.size(), 3}));
    ASSERT_EQ(dv, (std::vector<hsize_t>{m.vertices.size(), 3}));
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(tri[3 * t + std::size_t(c)], m.triangles[t][std::size_t(c)]);
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      for (int d = 0; d < 3; ++d) EXPECT_EQ(v[3 * i + std::size_t(d)], m.vertices[i][std::size_t(d)]);
  }
  H5Fclose(f);
  expect_frames_match(path, meshes, 4);
  // The paddle has turned by 7.5 rad/s x 0.15 s at the last frame: a real motion is checked.
  const Vec3d moved = expected_at(meshes[1], meshes[1].vertices[1], kTimes[3]);
  EXPECT_GT(std::abs(moved[0] - meshes[1].vertices[1][0]), 0.01);

  std::vector<XdmfStep> steps;
  ASSERT_EQ(check_xdmf_index(dir + "/trajectory.xdmf", &steps), "");
  ASSERT_EQ(steps.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(steps[k].time, kTimes[k]);
    EXPECT_EQ(steps[k].points, 3 + long(k));
    EXPECT_EQ(steps[k].triangles, (std::map<std::string, long long>{{"floor", 2}, {"paddle", 3}, {"plate", 1}}));
  }
}

TEST(TrajectoryWriterMesh, ParticleReaderIgnoresTheWalls) {
  const std::string dir = temp_dir("reader");
  const std::string path = dir + "/trajectory.h5";
  {
    TrajectoryWriter w = TrajectoryWriter::create(path, metadata(), one_species(), tumbler::DrumSpec{}, three_meshes());
    write_frames(w, 0, 2);
  }
  const tumbler::io::Trajectory t = tumbler::io::open_trajectory(path);
  ASSERT_EQ(t.frame_count(), 2);
  const tumbler::io::TrajectoryFrame fr = t.read_frame(1);
  EXPECT_EQ(fr.size(), 4u);
  EXPECT_EQ(fr.time, kTimes[1]);
}

// A scene without [wall.drum] whose first rotating mesh is a drum: the reader gives analysis that
// mesh's cylinder (TrajectoryDrum::source): its motion's axis, point, rate and start, the largest
// distance of a vertex from the axis as radius, the vertices' extent along the axis as length
// (centred). Expected values computed here from the mesh's vertices; tolerance 1e-15 m (a few
// roundings of lengths of 0.1 m). Without a rotating mesh there is no drum.
TEST(TrajectoryWriterMesh, FirstRotatingMeshIsTheDrumForAnalysis) {
  const std::string dir = temp_dir("mesh_drum");
  const std::vector<MeshSpec> meshes = three_meshes();
  {
    TrajectoryWriter w = TrajectoryWriter::create(dir + "/turning.h5", metadata(), one_species(), tumbler::DrumSpec{}, meshes);
    write_frames(w, 0, 1);
    TrajectoryWriter still = TrajectoryWriter::create(dir + "/still.h5", metadata(), one_species(), tumbler::DrumSpec{},
                                                      {meshes[0], meshes[2]});
    write_frames(still, 0, 1);
  }
  const tumbler::io::Trajectory t = tumbler::io::open_trajectory(dir + "/turning.h5");
  ASSERT_TRUE(t.drum().has_value());
  const tumbler::io::TrajectoryDrum& d = *t.drum();
  const MeshSpec& paddle = meshes[1];
  EXPECT_EQ(d.source, "/walls/paddle");
  double lo = 1e300, hi = -1e300, rmax = 0;
  for (const auto& v : paddle.vertices) {
    double r[3], along = 0;
    for (int k = 0; k < 3; ++k) r[k] = v[k] - paddle.point[k];
    for (int k = 0; k < 3; ++k) along += r[k] * paddle.axis[k];
    lo = std::min(lo, along);
    hi = std::max(hi, along);
    double p2 = 0;
    for (int k = 0; k < 3; ++k) p2 += (r[k] - along * paddle.axis[k]) * (r[k] - along * paddle.axis[k]);
    rmax = std::max(rmax, std::sqrt(p2));
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(d.axis[k], paddle.axis[k], 1e-15);
    EXPECT_NEAR(d.center[k], paddle.point[k] + 0.5 * (lo + hi) * paddle.axis[k], 1e-15);
  }
  EXPECT_NEAR(d.radius, rmax, 1e-15);
  EXPECT_NEAR(d.length, hi - lo, 1e-15);
  EXPECT_EQ(d.angular_velocity, paddle.angular_velocity);
  EXPECT_EQ(d.start_time, paddle.start_time);
  EXPECT_FALSE(tumbler::io::open_trajectory(dir + "/still.h5").drum().has_value());
}

TEST(TrajectoryWriterMesh, AppendReadsTheMeshesBackAndCutsTheirFrames) {
  const std::string dir = temp_dir("append");
  const std::string path = dir + "/trajectory.h5";
  const auto meshes = three_meshes();
  {
    TrajectoryWriter w = TrajectoryWriter::create(path, metadata(), one_species(), tumbler::DrumSpec{}, meshes);
    write_frames(w, 0, 4);
  }
  {
    // The checkpoint was taken after 2 frames.
    TrajectoryWriter w = TrajectoryWriter::append(path, 2);
    ASSERT_EQ(w.meshes().size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      const MeshSpec& a = w.meshes()[i];
      const MeshSpec& b = meshes[i];
      EXPECT_EQ(a.name, b.name);
      EXPECT_EQ(a.motion, b.motion);
      EXPECT_EQ(a.axis, b.axis);
      EXPECT_EQ(a.point, b.point);
      EXPECT_EQ(a.angular_velocity, b.angular_velocity);
      EXPECT_EQ(a.velocity, b.velocity);
      EXPECT_EQ(a.start_time, b.start_time);
      EXPECT_EQ(a.vertices, b.vertices);
      EXPECT_EQ(a.triangles, b.triangles);
    }
    std::vector<XdmfStep> steps;
    ASSERT_EQ(check_xdmf_index(dir + "/trajectory.xdmf", &steps), "");
    EXPECT_EQ(steps.size(), 2u);
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT_TRUE(read_all<double>(f, "/frames/000002/walls/paddle/vertices", H5T_NATIVE_DOUBLE).empty());
    H5Fclose(f);
    write_frames(w, 2, 4);
  }
  expect_frames_match(path, meshes, 4);
  std::vector<XdmfStep> steps;
  ASSERT_EQ(check_xdmf_index(dir + "/trajectory.xdmf", &steps), "");
  EXPECT_EQ(steps.size(), 4u);
}

TEST(TrajectoryWriterMesh, NameThatCannotNameAGroupIsAnError) {
  const std::string dir = temp_dir("bad_name");
  auto meshes = three_meshes();
  meshes[0].name = "walls/floor";
  EXPECT_THROW(TrajectoryWriter::create(dir + "/trajectory.h5", metadata(), one_species(), tumbler::DrumSpec{}, meshes),
               tumbler::Error);
}

}  // namespace
