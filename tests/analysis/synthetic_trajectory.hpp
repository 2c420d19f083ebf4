// Test-only writer of trajectory.h5 files in the layout of docs/output.md, for synthetic
// configurations with known answers. It follows the document, not io/trajectory_writer, so a
// reader that passes these tests reads what the document promises.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace tumbler::synth {

struct SyntheticSpecies {
  std::string name;
  int shape = 0;
  std::array<double, 3> semi_axes{0.001, 0.001, 0.001};
  std::array<double, 2> blockiness{2, 2};
  double mass = 1e-5;
  std::string material = "glass";
};

struct SyntheticDrum {
  std::array<double, 3> center{0, 0, 0}, axis{0, 1, 0};
  double radius = 0.05, length = 0.1, angular_velocity = M_PI, start_time = 0;
};

struct SyntheticFrame {
  double time = 0;
  std::int64_t step = 0;
  double drum_angle = 0;
  std::vector<std::array<double, 3>> position;
  std::vector<std::int32_t> species;
  std::vector<std::array<double, 4>> orientation;  // empty: identity
};

struct SyntheticTrajectory {
  std::vector<SyntheticSpecies> species;
  std::optional<SyntheticDrum> drum = SyntheticDrum{};
  std::vector<SyntheticFrame> frames;
  std::string scene = "[simulation]\ndt = 1e-5\ngravity = [0.0, 0.0, -9.81]\n";
  bool fixed_length_strings = false;  // the reader must take both string kinds
  std::set<std::string> omit;         // names to leave out, e.g. "position" or "/drum"
};

namespace detail {

inline hid_t string_type(bool fixed, std::size_t len) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, fixed ? std::max<std::size_t>(1, len) : H5T_VARIABLE);
  return t;
}

inline void attr_string(hid_t loc, const char* name, const std::string& v, bool fixed) {
  const hid_t t = string_type(fixed, v.size() + 1);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(loc, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = v.c_str();
  if (fixed) {
    std::string buf = v;
    buf.resize(v.size() + 1, '\0');
    H5Awrite(a, t, buf.data());
  } else {
    H5Awrite(a, t, &p);
  }
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}

template <class T>
inline void attr(hid_t loc, const char* name, const T* v, hsize_t n, hid_t mem, hid_t file_type) {
  const hid_t s = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate2(loc, name, file_type, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, mem, v);
  H5Aclose(a);
  H5Sclose(s);
}
inline void attr_d(hid_t loc, const char* name, double v) { attr(loc, name, &v, 1, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE); }
inline void attr_i(hid_t loc, const char* name, std::int64_t v) {
  attr(loc, name, &v, 1, H5T_NATIVE_INT64, H5T_STD_I64LE);
}
inline void attr_v3(hid_t loc, const char* name, const std::array<double, 3>& v) {
  attr(loc, name, v.data(), 3, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE);
}

inline void dataset(hid_t loc, const char* name, const void* data, hsize_t rows, hsize_t cols, hid_t mem,
                    hid_t file_type) {
  const hsize_t dims[2] = {rows, cols};
  const hid_t s = H5Screate_simple(cols == 0 ? 1 : 2, dims, nullptr);
  const hid_t d = H5Dcreate2(loc, name, file_type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (rows > 0) H5Dwrite(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(s);
}
inline void dataset_d(hid_t loc, const char* name, const std::vector<double>& v, hsize_t rows, hsize_t cols) {
  dataset(loc, name, v.data(), rows, cols, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE);
}

inline void dataset_strings(hid_t loc, const char* name, const std::vector<std::string>& v, bool fixed) {
  std::size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size() + 1);
  const hid_t t = string_type(fixed, len);
  const hsize_t n = v.size();
  const hid_t s = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(loc, name, t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (fixed) {
    std::vector<char> buf(len * n, '\0');
    for (hsize_t i = 0; i < n; ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + i * len);
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  } else {
    std::vector<const char*> p(n);
    for (hsize_t i = 0; i < n; ++i) p[i] = v[i].c_str();
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
  }
  H5Dclose(d);
  H5Sclose(s);
  H5Tclose(t);
}

// Rotation matrix of (w, x, y, z), row-major.
inline std::array<double, 9> rotation(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

}  // namespace detail

// Writes t to path (truncating). Throws std::runtime_error if the file cannot be created.
inline void write_synthetic_trajectory(const std::string& path, const SyntheticTrajectory& t) {
  using namespace detail;
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create " + path);
  const bool fx = t.fixed_length_strings;
  auto keep = [&](const std::string& n) { return t.omit.count(n) == 0; };

  if (keep("/metadata")) {
    const hid_t g = H5Gcreate2(f, "metadata", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    attr_string(g, "code_version", "0.1.0-synthetic", fx);
    attr_string(g, "kokkos_version", "4.0.0", fx);
    attr_string(g, "backend", "serial", fx);
    attr_string(g, "precision", "double", fx);
    attr_d(g, "dt", 1e-5);
    attr_string(g, "scene", t.scene, fx);
    H5Gclose(g);
  }
  if (keep("/species")) {
    const hid_t g = H5Gcreate2(f, "species", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t S = t.species.size();
    std::vector<std::string> names, mats;
    std::vector<std::int32_t> shape;
    std::vector<double> semi, block, brad, mass;
    for (const auto& s : t.species) {
      names.push_back(s.name);
      mats.push_back(s.material);
      shape.push_back(s.shape);
      semi.insert(semi.end(), s.semi_axes.begin(), s.semi_axes.end());
      block.insert(block.end(), s.blockiness.begin(), s.blockiness.end());
      brad.push_back(std::max({s.semi_axes[0], s.semi_axes[1], s.semi_axes[2]}));
      mass.push_back(s.mass);
    }
    dataset_strings(g, "name", names, fx);
    dataset(g, "shape", shape.data(), S, 0, H5T_NATIVE_INT32, H5T_STD_I32LE);
    dataset_d(g, "semi_axes", semi, S, 3);
    dataset_d(g, "blockiness", block, S, 2);
    dataset_d(g, "bounding_radius", brad, S, 0);
    if (keep("mass")) dataset_d(g, "mass", mass, S, 0);
    dataset_strings(g, "material", mats, fx);
    H5Gclose(g);
  }
  if (t.drum && keep("/drum")) {
    const hid_t g = H5Gcreate2(f, "drum", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    attr_v3(g, "center", t.drum->center);
    attr_v3(g, "axis", t.drum->axis);
    attr_d(g, "radius", t.drum->radius);
    attr_d(g, "length", t.drum->length);
    attr_d(g, "angular_velocity", t.drum->angular_velocity);
    attr_d(g, "start_time", t.drum->start_time);
    H5Gclose(g);
  }
  if (keep("/frames")) {
    const hid_t frames = H5Gcreate2(f, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    for (std::size_t k = 0; k < t.frames.size(); ++k) {
      const SyntheticFrame& fr = t.frames[k];
      char name[32];
      std::snprintf(name, sizeof name, "%06zu", k);
      const hid_t g = H5Gcreate2(frames, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      attr_d(g, "time", fr.time);
      attr_i(g, "step", fr.step);
      attr_d(g, "drum_angle", fr.drum_angle);
      const hsize_t N = fr.position.size();
      std::vector<std::int64_t> id(N);
      std::vector<double> pos, vel(3 * N), omega(3 * N), q, semi, block, tensor;
      for (hsize_t i = 0; i < N; ++i) {
        id[i] = static_cast<std::int64_t>(1000 + i);
        pos.insert(pos.end(), fr.position[i].begin(), fr.position[i].end());
        vel[3 * i] = 0.01 * i;  // distinct values for the round trip
        omega[3 * i + 2] = -0.5 * i;
        const std::array<double, 4> qi = fr.orientation.empty() ? std::array<double, 4>{1, 0, 0, 0} : fr.orientation[i];
        q.insert(q.end(), qi.begin(), qi.end());
        const auto& s = t.species.at(fr.species.at(i));
        semi.insert(semi.end(), s.semi_axes.begin(), s.semi_axes.end());
        block.insert(block.end(), s.blockiness.begin(), s.blockiness.end());
        const auto R = rotation(qi);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            double v = 0;
            for (int c = 0; c < 3; ++c) v += R[3 * a + c] * s.semi_axes[c] * R[3 * b + c];
            tensor.push_back(v);
          }
      }
      if (keep("id")) dataset(g, "id", id.data(), N, 0, H5T_NATIVE_INT64, H5T_STD_I64LE);
      if (keep("species")) dataset(g, "species", fr.species.data(), N, 0, H5T_NATIVE_INT32, H5T_STD_I32LE);
      if (keep("position")) dataset_d(g, "position", pos, N, 3);
      dataset_d(g, "velocity", vel, N, 3);
      dataset_d(g, "angular_velocity", omega, N, 3);
      dataset_d(g, "orientation", q, N, 4);
      dataset_d(g, "semi_axes", semi, N, 3);
      dataset_d(g, "blockiness", block, N, 2);
      dataset_d(g, "shape_tensor", tensor, N, 9);
      H5Gclose(g);
    }
    if (keep("count")) attr_i(frames, "count", static_cast<std::int64_t>(t.frames.size()));
    H5Gclose(frames);
  }
  H5Fclose(f);
}

// Two sphere species, radii r_small and r_large, density 2500: the usual binary test mixture.
inline std::vector<SyntheticSpecies> binary_spheres(double r_small = 0.001, double r_large = 0.002) {
  auto sphere = [](const char* name, double r) {
    SyntheticSpecies s;
    s.name = name;
    s.semi_axes = {r, r, r};
    s.mass = 2500 * 4.0 / 3.0 * M_PI * r * r * r;
    return s;
  };
  return {sphere("small", r_small), sphere("large", r_large)};
}

}  // namespace tumbler::synth
