// Tests io/trajectory_reader.hpp against the synthetic writer, which follows docs/output.md.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/trajectory_reader.hpp"
#include "io/trajectory_writer.hpp"
#include "synthetic_trajectory.hpp"

using namespace tumbler;
namespace fs = std::filesystem;

namespace {

class TrajectoryReader : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tumbler_reader_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const char* name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

synth::SyntheticTrajectory two_frames() {
  synth::SyntheticTrajectory t;
  t.species = synth::binary_spheres();
  t.species[1].shape = 1;
  t.species[1].semi_axes = {0.003, 0.006, 0.003};
  t.species[1].blockiness = {2, 4};
  for (int k = 0; k < 2; ++k) {
    synth::SyntheticFrame f;
    f.time = 0.5 * k;
    f.step = 50000 * k;
    f.drum_angle = M_PI * 0.5 * k;
    for (int i = 0; i < 5 + k; ++i) {
      f.position.push_back({0.001 * i, 0.002 * k, -0.01});
      f.species.push_back(i % 2);
      f.orientation.push_back({std::cos(0.1 * i), std::sin(0.1 * i), 0, 0});
    }
    t.frames.push_back(f);
  }
  return t;
}

void expect_round_trip(const std::string& path, const synth::SyntheticTrajectory& t) {
  const io::Trajectory tr = io::open_trajectory(path);
  EXPECT_EQ(tr.path(), path);
  EXPECT_EQ(tr.metadata().backend, "serial");
  EXPECT_EQ(tr.metadata().precision, "double");
  EXPECT_EQ(tr.metadata().scene, t.scene);
  EXPECT_DOUBLE_EQ(tr.metadata().dt, 1e-5);
  ASSERT_EQ(tr.species().size(), 2u);
  EXPECT_EQ(tr.species()[0].name, "small");
  EXPECT_EQ(tr.species()[1].name, "large");
  EXPECT_EQ(tr.species()[1].shape, 1);
  EXPECT_EQ(tr.species()[1].material, "glass");
  EXPECT_DOUBLE_EQ(tr.species()[1].semi_axes[1], 0.006);
  EXPECT_DOUBLE_EQ(tr.species()[1].blockiness[1], 4);
  EXPECT_DOUBLE_EQ(tr.species()[1].bounding_radius, 0.006);
  EXPECT_DOUBLE_EQ(tr.species()[0].mass, t.species[0].mass);
  EXPECT_NEAR(tr.species()[1].volume(), 4.0 / 3.0 * M_PI * 0.003 * 0.006 * 0.003, 1e-20);
  ASSERT_TRUE(tr.drum().has_value());
  EXPECT_DOUBLE_EQ(tr.drum()->radius, 0.05);
  EXPECT_DOUBLE_EQ(tr.drum()->axis[1], 1.0);
  EXPECT_DOUBLE_EQ(tr.drum()->angular_velocity, M_PI);
  ASSERT_EQ(tr.frame_count(), 2);
  for (int k = 0; k < 2; ++k) {
    const io::TrajectoryFrame f = tr.read_frame(k);
    const auto& src = t.frames[k];
    EXPECT_EQ(f.index, k);
    EXPECT_DOUBLE_EQ(f.time, src.time);
    EXPECT_EQ(f.step, src.step);
    EXPECT_DOUBLE_EQ(f.drum_angle, src.drum_angle);
    ASSERT_EQ(f.size(), src.position.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      EXPECT_EQ(f.id[i], static_cast<std::int64_t>(1000 + i));
      EXPECT_EQ(f.species[i], src.species[i]);
      EXPECT_EQ(f.position[i], src.position[i]);
      EXPECT_DOUBLE_EQ(f.velocity[i][0], 0.01 * i);
      EXPECT_DOUBLE_EQ(f.angular_velocity[i][2], -0.5 * i);
      EXPECT_EQ(f.orientation[i], src.orientation[i]);
      EXPECT_EQ(f.semi_axes[i], t.species[src.species[i]].semi_axes);
      EXPECT_EQ(f.blockiness[i], t.species[src.species[i]].blockiness);
    }
  }
}

// Expects fn to throw tumbler::Error whose message holds every one of the parts.
template <class Fn>
void expect_error(Fn fn, std::initializer_list<std::string> parts) {
  try {
    fn();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

}  // namespace

// Bit-exact round trip of every field: the reader converts nothing it does not have to.
TEST_F(TrajectoryReader, RoundTripVariableLengthStrings) {
  const auto t = two_frames();
  synth::write_synthetic_trajectory(file("t.h5"), t);
  expect_round_trip(file("t.h5"), t);
}

TEST_F(TrajectoryReader, RoundTripFixedLengthStrings) {
  auto t = two_frames();
  t.fixed_length_strings = true;
  synth::write_synthetic_trajectory(file("t.h5"), t);
  expect_round_trip(file("t.h5"), t);
}

TEST_F(TrajectoryReader, SelectedFieldsOnlyAndNoDrum) {
  auto t = two_frames();
  t.drum.reset();
  synth::write_synthetic_trajectory(file("t.h5"), t);
  const io::Trajectory tr = io::open_trajectory(file("t.h5"));
  EXPECT_FALSE(tr.drum().has_value());
  const io::TrajectoryFrame f = tr.read_frame(1, io::kPosition | io::kSpecies);
  EXPECT_EQ(f.position.size(), 6u);
  EXPECT_EQ(f.species.size(), 6u);
  EXPECT_TRUE(f.id.empty());
  EXPECT_TRUE(f.orientation.empty());
  EXPECT_EQ(f.size(), 6u);
  EXPECT_DOUBLE_EQ(tr.read_frame(1, 0).time, 0.5);  // attributes only
  expect_error([&] { tr.read_frame(2); }, {file("t.h5"), "frame 2", "0 to 1"});
}

TEST_F(TrajectoryReader, MissingFile) {
  expect_error([&] { io::open_trajectory(file("nothing.h5")); }, {file("nothing.h5"), "no such file"});
}

TEST_F(TrajectoryReader, NotHdf5) {
  std::ofstream(file("text.h5")) << "this is not HDF5\n";
  expect_error([&] { io::open_trajectory(file("text.h5")); }, {file("text.h5"), "not an HDF5 file"});
}

TEST_F(TrajectoryReader, MissingDatasetInFrame) {
  auto t = two_frames();
  t.omit = {"position"};
  synth::write_synthetic_trajectory(file("t.h5"), t);
  const io::Trajectory tr = io::open_trajectory(file("t.h5"));
  expect_error([&] { tr.read_frame(0); }, {file("t.h5"), "/frames/000000/position", "missing dataset"});
  EXPECT_NO_THROW(tr.read_frame(0, io::kSpecies));
}

TEST_F(TrajectoryReader, MissingSpeciesDatasetGroupOrCount) {
  auto t = two_frames();
  t.omit = {"mass"};
  synth::write_synthetic_trajectory(file("a.h5"), t);
  expect_error([&] { io::open_trajectory(file("a.h5")); }, {file("a.h5"), "/species/mass", "missing dataset"});
  t.omit = {"/metadata"};
  synth::write_synthetic_trajectory(file("b.h5"), t);
  expect_error([&] { io::open_trajectory(file("b.h5")); }, {file("b.h5"), "/metadata", "missing group"});
  t.omit = {"count"};
  synth::write_synthetic_trajectory(file("c.h5"), t);
  expect_error([&] { io::open_trajectory(file("c.h5")); }, {file("c.h5"), "/frames attribute count", "missing"});
}

// Caught by the trajectory fuzz target (ASan): a string attribute holding several strings was
// read into room for one, overrunning the stack (variable-length) or heap (fixed-length) buffer.
TEST_F(TrajectoryReader, StringAttributeWithSeveralStringsIsAnError) {
  for (const bool fixed : {false, true}) {
    auto t = two_frames();
    t.fixed_length_strings = fixed;
    const std::string path = file(fixed ? "fixed.h5" : "vlen.h5");
    synth::write_synthetic_trajectory(path, t);
    {
      const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      ASSERT_GE(f, 0);
      const hid_t m = H5Gopen2(f, "metadata", H5P_DEFAULT);
      H5Adelete(m, "backend");
      const hid_t type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, fixed ? 8 : H5T_VARIABLE);
      const hsize_t n = 3;
      const hid_t space = H5Screate_simple(1, &n, nullptr);
      const hid_t a = H5Acreate2(m, "backend", type, space, H5P_DEFAULT, H5P_DEFAULT);
      const char* v[3] = {"serial", "openmp", "cuda"};
      const char fx[3][8] = {"serial", "openmp", "cuda"};
      if (fixed)
        H5Awrite(a, type, fx);
      else
        H5Awrite(a, type, v);
      H5Aclose(a);
      H5Sclose(space);
      H5Tclose(type);
      H5Gclose(m);
      H5Fclose(f);
    }
    expect_error([&] { io::open_trajectory(path); }, {path, "/metadata attribute backend", "3 elements", "one string"});
  }
}

// Shown by an edit script run through the trajectory fuzz target (ASan out-of-memory): a dataset can
// declare 2^36 rows in a few bytes (chunked, never written); the reader allocated them.
TEST_F(TrajectoryReader, DatasetShapeWithoutDataIsAnError) {
  const auto t = two_frames();
  synth::write_synthetic_trajectory(file("t.h5"), t);
  {
    const hid_t f = H5Fopen(file("t.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    H5Ldelete(f, "/frames/000000/position", H5P_DEFAULT);
    const hsize_t dims[2] = {hsize_t(1) << 36, 3}, chunk[2] = {16, 3};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 2, chunk);
    const hid_t d = H5Dcreate2(f, "/frames/000000/position", H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Fclose(f);
  }
  const io::Trajectory tr = io::open_trajectory(file("t.h5"));
  expect_error([&] { tr.read_frame(0, io::kPosition); },
               {file("t.h5"), "/frames/000000/position", "fewer than its 68719476736 rows need"});
}

// The real writer (io/trajectory_writer) and this reader follow docs/output.md independently:
// what one writes the other reads back bit-exactly.
TEST_F(TrajectoryReader, ReadsWhatTheTrajectoryWriterWrites) {
  io::TrajectoryWriter::Metadata meta;
  meta.backend = "serial";
  meta.precision = "double";
  meta.dt = 1e-5;
  meta.scene_text = "[simulation]\ngravity = [0.0, -9.81, 0.0]\n";
  io::TrajectoryWriter::Species a, b;
  a.name = "small";
  a.material = "glass";
  a.semi_axes = {0.001, 0.001, 0.001};
  a.bounding_radius = 0.001;
  a.mass = 1e-5;
  b = a;
  b.name = "prolate";
  b.shape = ShapeKind::Superquadric;
  b.semi_axes = {0.003, 0.006, 0.003};
  b.bounding_radius = 0.006;
  b.mass = 8e-5;
  DrumSpec drum;
  drum.enabled = true;
  drum.center = {0.1, 0.2, 0.3};
  drum.axis = {0, 0, 1};
  drum.radius = 0.07;
  drum.length = 0.14;
  drum.angular_velocity = M_PI;
  drum.start_time = 0.25;
  {
    auto w = io::TrajectoryWriter::create(file("w.h5"), meta, {a, b}, drum);
    HostParticles p;
    p.allocate(4);
    for (int i = 0; i < 4; ++i) {
      for (int c = 0; c < 3; ++c) {
        p.x(i, c) = 0.01 * i + 0.001 * c;
        p.v(i, c) = -0.1 * i;
        p.omega(i, c) = 0.5 * c;
      }
      p.q(i, 0) = 1;
      p.q(i, 1) = p.q(i, 2) = p.q(i, 3) = 0;
      p.species(i) = i % 2;
      p.id(i) = 7 + i;
    }
    w.write_frame(p, 0.5, 50000, 0.25 * M_PI);
    w.write_frame(p, 1.0, 100000, 0.75 * M_PI);
    w.close();
  }
  const io::Trajectory tr = io::open_trajectory(file("w.h5"));
  EXPECT_EQ(tr.metadata().scene, meta.scene_text);
  ASSERT_EQ(tr.species().size(), 2u);
  EXPECT_EQ(tr.species()[1].name, "prolate");
  EXPECT_EQ(tr.species()[1].shape, 1);
  EXPECT_DOUBLE_EQ(tr.species()[1].semi_axes[1], 0.006);
  ASSERT_TRUE(tr.drum().has_value());
  EXPECT_DOUBLE_EQ(tr.drum()->center[2], 0.3);
  EXPECT_DOUBLE_EQ(tr.drum()->axis[2], 1.0);
  EXPECT_DOUBLE_EQ(tr.drum()->length, 0.14);
  EXPECT_DOUBLE_EQ(tr.drum()->start_time, 0.25);
  ASSERT_EQ(tr.frame_count(), 2);
  const io::TrajectoryFrame f = tr.read_frame(1);
  EXPECT_DOUBLE_EQ(f.time, 1.0);
  EXPECT_EQ(f.step, 100000);
  EXPECT_DOUBLE_EQ(f.drum_angle, 0.75 * M_PI);
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f.id[3], 10);
  EXPECT_EQ(f.species[3], 1);
  EXPECT_DOUBLE_EQ(f.position[3][2], 0.032);
  EXPECT_DOUBLE_EQ(f.velocity[2][1], -0.2);
  EXPECT_DOUBLE_EQ(f.angular_velocity[1][2], 1.0);
  EXPECT_DOUBLE_EQ(f.semi_axes[1][1], 0.006);
  EXPECT_DOUBLE_EQ(f.orientation[0][0], 1.0);
}
