// Checkpoint writer and reader (layout in io/checkpoint.hpp).
#include "io/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.hpp"
#include "io/detail/hdf5.hpp"

namespace tumbler::io {
namespace {

constexpr const char* kFormat = "tumbler-checkpoint";

// FNV-1a, 64 bit, over the bytes of every field in a fixed order: detects corruption that
// HDF5 itself does not (a flipped bit inside a dataset).
struct Fnv1a {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void pod(const T& x) {
    bytes(&x, sizeof x);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(std::uint64_t(v.size()));
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod(std::uint64_t(s.size()));
    bytes(s.data(), s.size());
  }
};

// Particle arrays as contiguous row-major vectors (Views may be longer than n).
struct FlatParticles {
  std::size_t n = 0;
  std::vector<double> x, v, omega, q;
  std::vector<std::int32_t> species;
  std::vector<std::int64_t> id;
};

FlatParticles flatten(const HostParticles& p, const std::string& path) {
  FlatParticles f;
  f.n = p.n;
  if (p.n == 0) return f;
  if (p.x.extent(0) < p.n || p.v.extent(0) < p.n || p.omega.extent(0) < p.n || p.q.extent(0) < p.n ||
      p.species.extent(0) < p.n || p.id.extent(0) < p.n)
    throw Error(path, "HostParticles views are shorter than n = " + std::to_string(p.n),
                "views allocated with HostParticles::allocate(n)");
  f.x.resize(3 * p.n);
  f.v.resize(3 * p.n);
  f.omega.resize(3 * p.n);
  f.q.resize(4 * p.n);
  f.species.resize(p.n);
  f.id.resize(p.n);
  for (std::size_t i = 0; i < p.n; ++i) {
    for (int k = 0; k < 3; ++k) {
      f.x[3 * i + k] = p.x(i, k);
      f.v[3 * i + k] = p.v(i, k);
      f.omega[3 * i + k] = p.omega(i, k);
    }
    for (int k = 0; k < 4; ++k) f.q[4 * i + k] = p.q(i, k);
    f.species[i] = p.species(i);
    f.id[i] = p.id(i);
  }
  return f;
}

std::uint64_t checksum(const RunState& s, const FlatParticles& p) {
  Fnv1a h;
  h.pod(s.step);
  h.pod(s.time);
  h.pod(s.drum_angle);
  h.pod(s.next_id);
  h.pod(s.inserted);
  h.vec(s.inserted_per_species);
  h.pod(s.rng_state);
  h.pod(s.frames_written);
  h.pod(s.next_frame_time);
  h.pod(s.next_checkpoint_time);
  h.pod(s.newton_fallbacks);
  h.pod(std::uint64_t(p.n));
  h.vec(p.x);
  h.vec(p.v);
  h.vec(p.omega);
  h.vec(p.q);
  h.vec(p.species);
  h.vec(p.id);
  h.vec(s.build_positions);
  h.vec(s.forces);
  h.vec(s.torques);
  h.pod(s.history.width);
  h.vec(s.history.owner_id);
  h.vec(s.history.partner_id);
  h.vec(s.history.values);
  h.str(s.scene_text);
  h.str(s.precision);
  return h.h;
}

template <class T>
void write_vec(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const std::vector<T>& v,
               std::vector<hsize_t> dims, const h5::Where& w) {
  h5::write_dataset(loc, name, file_type, mem_type, v.data(), dims, w);
}

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;  // best effort: durability, not correctness
  (void)::fsync(fd);
  ::close(fd);
}

void write_file(const std::string& file, const RunState& s) {
  const h5::Where w{file};
  const FlatParticles p = flatten(s.particles, file);
  h5::Handle f{h5::check(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), w, "",
                         "cannot create the checkpoint file"),
               H5Fclose};
  h5::write_attr(f, "format", std::string(kFormat), w);
  h5::write_attr(f, "version", std::int32_t(kCheckpointVersion), w);
  h5::write_attr(f, "checksum", checksum(s, p), w);
  {
    h5::Handle g = h5::create_group(f, "state", w);
    const h5::Where wg{file + ": /state"};
    h5::write_attr(g, "step", std::int64_t(s.step), wg);
    h5::write_attr(g, "time", s.time, wg);
    h5::write_attr(g, "drum_angle", s.drum_angle, wg);
    h5::write_attr(g, "next_id", std::int64_t(s.next_id), wg);
    h5::write_attr(g, "inserted", std::int64_t(s.inserted), wg);
    h5::write_attr(g, "rng_state", std::uint64_t(s.rng_state), wg);
    h5::write_attr(g, "frames_written", std::int64_t(s.frames_written), wg);
    h5::write_attr(g, "next_frame_time", s.next_frame_time, wg);
    h5::write_attr(g, "next_checkpoint_time", s.next_checkpoint_time, wg);
    h5::write_attr(g, "newton_fallbacks", std::int64_t(s.newton_fallbacks), wg);
    h5::write_attr(g, "precision", s.precision, wg);
    write_vec(g, "inserted_per_species", H5T_STD_I64LE, H5T_NATIVE_INT64, s.inserted_per_species,
              {hsize_t(s.inserted_per_species.size())}, wg);
    h5::write_dataset(g, "scene_text", H5T_STD_U8LE, H5T_NATIVE_UCHAR, s.scene_text.data(),
                      {hsize_t(s.scene_text.size())}, wg);
  }
  {
    h5::Handle g = h5::create_group(f, "particles", w);
    const h5::Where wg{file + ": /particles"};
    const hsize_t n = p.n;
    h5::write_attr(g, "n", std::int64_t(n), wg);
    write_vec(g, "x", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, p.x, {n, 3}, wg);
    write_vec(g, "v", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, p.v, {n, 3}, wg);
    write_vec(g, "omega", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, p.omega, {n, 3}, wg);
    write_vec(g, "q", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, p.q, {n, 4}, wg);
    write_vec(g, "species", H5T_STD_I32LE, H5T_NATIVE_INT32, p.species, {n}, wg);
    write_vec(g, "id", H5T_STD_I64LE, H5T_NATIVE_INT64, p.id, {n}, wg);
    write_vec(g, "build_positions", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.build_positions,
              {hsize_t(s.build_positions.size())}, wg);
    write_vec(g, "forces", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.forces, {hsize_t(s.forces.size())}, wg);
    write_vec(g, "torques", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.torques, {hsize_t(s.torques.size())}, wg);
  }
  {
    const auto& hst = s.history;
    if (hst.partner_id.size() != hst.owner_id.size() ||
        hst.values.size() != hst.owner_id.size() * std::size_t(hst.width < 0 ? 0 : hst.width))
      throw Error(file + ": /history",
                  "inconsistent contact history: " + std::to_string(hst.owner_id.size()) + " owners, " +
                      std::to_string(hst.partner_id.size()) + " partners, " + std::to_string(hst.values.size()) +
                      " values with width " + std::to_string(hst.width),
                  "partner_id.size() == owner_id.size() and values.size() == owner_id.size() * width");
    h5::Handle g = h5::create_group(f, "history", w);
    const h5::Where wg{file + ": /history"};
    h5::write_attr(g, "width", std::int32_t(hst.width), wg);
    write_vec(g, "owner_id", H5T_STD_I64LE, H5T_NATIVE_INT64, hst.owner_id, {hsize_t(hst.owner_id.size())}, wg);
    write_vec(g, "partner_id", H5T_STD_I64LE, H5T_NATIVE_INT64, hst.partner_id, {hsize_t(hst.partner_id.size())}, wg);
    write_vec(g, "values", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, hst.values, {hsize_t(hst.values.size())}, wg);
  }
  h5::check_status(H5Fflush(f, H5F_SCOPE_GLOBAL), w, "", "cannot flush the checkpoint file");
  h5::check_status(f.reset(), w, "", "cannot close the checkpoint file");
}

}  // namespace

void write_checkpoint(const std::string& path, const RunState& state) {
  const std::string tmp = path + ".tmp";
  h5::QuietErrors quiet;
  try {
    write_file(tmp, state);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  fsync_path(tmp, false);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error(path, "cannot rename " + tmp + " to the checkpoint: " + why, "a writable output directory");
  }
  const auto dir = std::filesystem::path(path).parent_path();
  fsync_path(dir.empty() ? std::string(".") : dir.string(), true);
}

RunState read_checkpoint(const std::string& path) {
  const std::string valid = "a checkpoint.h5 written by `tumbler run` (format " + std::string(kFormat) + ", version " +
                            std::to_string(kCheckpointVersion) + ")";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path, "checkpoint file does not exist", valid);
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path, "checkpoint path is not a regular file", valid);
  h5::QuietErrors quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw Error(path, "not an HDF5 file (wrong file, or the checkpoint is corrupt)", valid);
  const h5::Where w{path};
  h5::Handle f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (!f.valid()) throw Error(path, "cannot open the HDF5 file (truncated or corrupt)", valid);

  RunState s;
  try {
    if (H5Aexists(f, "format") <= 0 || h5::read_attr_string(f, "format", w) != kFormat)
      throw Error(path, "HDF5 file is not a Tumbler checkpoint (no format = \"" + std::string(kFormat) + "\")", valid);
    const std::int32_t version = h5::read_attr_int32(f, "version", w);
    if (version != kCheckpointVersion)
      throw Error(path,
                  "checkpoint format version " + std::to_string(version) + "; this build reads version " +
                      std::to_string(kCheckpointVersion),
                  "a checkpoint written by a build with format version " + std::to_string(kCheckpointVersion) +
                      " (or restart the run from its scene)");
    const std::uint64_t stored_sum = h5::read_attr_uint64(f, "checksum", w);

    {
      h5::Handle g = h5::open_group(f, "state", w);
      const h5::Where wg{path + ": /state"};
      s.step = h5::read_attr_int64(g, "step", wg);
      s.time = h5::read_attr_double(g, "time", wg);
      s.drum_angle = h5::read_attr_double(g, "drum_angle", wg);
      s.next_id = h5::read_attr_int64(g, "next_id", wg);
      s.inserted = h5::read_attr_int64(g, "inserted", wg);
      s.rng_state = h5::read_attr_uint64(g, "rng_state", wg);
      s.frames_written = h5::read_attr_int64(g, "frames_written", wg);
      s.next_frame_time = h5::read_attr_double(g, "next_frame_time", wg);
      s.next_checkpoint_time = h5::read_attr_double(g, "next_checkpoint_time", wg);
      s.newton_fallbacks = h5::read_attr_int64(g, "newton_fallbacks", wg);
      s.precision = h5::read_attr_string(g, "precision", wg);
      std::vector<hsize_t> d1{h5::kAnyLength};
      s.inserted_per_species = h5::read_dataset<std::int64_t>(g, "inserted_per_species", H5T_NATIVE_INT64, d1, wg);
      d1 = {h5::kAnyLength};
      const auto text = h5::read_dataset<unsigned char>(g, "scene_text", H5T_NATIVE_UCHAR, d1, wg);
      s.scene_text.assign(text.begin(), text.end());
    }
    FlatParticles p;
    {
      h5::Handle g = h5::open_group(f, "particles", w);
      const h5::Where wg{path + ": /particles"};
      const std::int64_t n = h5::read_attr_int64(g, "n", wg);
      if (n < 0) throw Error(wg.at("n"), "negative particle count " + std::to_string(n), valid);
      p.n = std::size_t(n);
      const hsize_t hn = hsize_t(n);
      std::vector<hsize_t> d3{hn, 3}, d4{hn, 4}, d1{hn}, any{h5::kAnyLength};
      p.x = h5::read_dataset<double>(g, "x", H5T_NATIVE_DOUBLE, d3, wg);
      p.v = h5::read_dataset<double>(g, "v", H5T_NATIVE_DOUBLE, d3, wg);
      p.omega = h5::read_dataset<double>(g, "omega", H5T_NATIVE_DOUBLE, d3, wg);
      p.q = h5::read_dataset<double>(g, "q", H5T_NATIVE_DOUBLE, d4, wg);
      p.species = h5::read_dataset<std::int32_t>(g, "species", H5T_NATIVE_INT32, d1, wg);
      p.id = h5::read_dataset<std::int64_t>(g, "id", H5T_NATIVE_INT64, d1, wg);
      s.build_positions = h5::read_dataset<double>(g, "build_positions", H5T_NATIVE_DOUBLE, any, wg);
      any = {h5::kAnyLength};
      s.forces = h5::read_dataset<double>(g, "forces", H5T_NATIVE_DOUBLE, any, wg);
      any = {h5::kAnyLength};
      s.torques = h5::read_dataset<double>(g, "torques", H5T_NATIVE_DOUBLE, any, wg);
    }
    {
      h5::Handle g = h5::open_group(f, "history", w);
      const h5::Where wg{path + ": /history"};
      auto& hst = s.history;
      hst.width = h5::read_attr_int32(g, "width", wg);
      std::vector<hsize_t> any{h5::kAnyLength};
      hst.owner_id = h5::read_dataset<std::int64_t>(g, "owner_id", H5T_NATIVE_INT64, any, wg);
      std::vector<hsize_t> same{hsize_t(hst.owner_id.size())};
      hst.partner_id = h5::read_dataset<std::int64_t>(g, "partner_id", H5T_NATIVE_INT64, same, wg);
      std::vector<hsize_t> vals{hsize_t(hst.owner_id.size()) * hsize_t(hst.width < 0 ? 0 : hst.width)};
      hst.values = h5::read_dataset<double>(g, "values", H5T_NATIVE_DOUBLE, vals, wg);
    }
    if (checksum(s, p) != stored_sum) throw Error(path, "checksum mismatch: the checkpoint is corrupt", valid);

    auto& hp = s.particles;
    hp.allocate(p.n);
    for (std::size_t i = 0; i < p.n; ++i) {
      for (int k = 0; k < 3; ++k) {
        hp.x(i, k) = p.x[3 * i + k];
        hp.v(i, k) = p.v[3 * i + k];
        hp.omega(i, k) = p.omega[3 * i + k];
      }
      for (int k = 0; k < 4; ++k) hp.q(i, k) = p.q[4 * i + k];
      hp.species(i) = p.species[i];
      hp.id(i) = p.id[i];
    }
  } catch (const Error& e) {
    // Errors from the helpers name the object but not what to do about it.
    if (!e.valid().empty()) throw;
    throw Error(e.where().empty() ? path : e.where(), e.problem() + " (the checkpoint is incomplete or corrupt)",
                valid);
  }
  return s;
}

}  // namespace tumbler::io
