// Trajectory writer: HDF5 layout of docs/output.md plus the XDMF 3 index.
#include "io/trajectory_writer.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "core/version.hpp"
#include "io/detail/hdf5.hpp"
#include "kernels/geometry/mesh_wall.hpp"

namespace tumbler::io {
namespace {

std::string frame_name(std::int64_t k) { return fmt::format("{:06d}", k); }

// What follows the last frame's grid in the XDMF index.
constexpr const char* kXdmfTail = "    </Grid>\n  </Domain>\n</Xdmf>\n";

// pwrite of all of `s` at `at`, retrying short writes; false (errno set) on failure.
bool write_all(int fd, const std::string& s, off_t at) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t w = ::pwrite(fd, s.data() + done, s.size() - done, at + off_t(done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      if (w == 0) errno = ENOSPC;
      return false;
    }
    done += std::size_t(w);
  }
  return true;
}

// Shortest text that reads back as the same double.
std::string exact(double x) { return fmt::format("{}", x); }

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// R diag(a, b, c) R^T for the unit quaternion (w, x, y, z) (normalised here), row-major.
void shape_tensor(const double q_in[4], const Vec3d& abc, double out[9]) {
  double w = q_in[0], x = q_in[1], y = q_in[2], z = q_in[3];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (n > 0)
    w /= n, x /= n, y /= n, z /= n;
  else
    w = 1, x = y = z = 0;
  const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += R[i][k] * abc[k] * R[j][k];
      out[3 * i + j] = s;
    }
}

// File access for the writer: a small, fixed metadata cache (256 KiB). HDF5's default cache
// grows to hold every frame's object headers, and each of the two flushes per frame walks all
// of them (H5C_set_slist_enabled), so a frame would cost more the more frames came before it
// (docs/output.md, "Cost of the output"). Writing a frame touches only /frames and the new
// frame's objects, which fit. (Evict-on-close would do as well, but then no other H5Fopen of
// the file in this process could succeed while the writer is open.)
h5::Handle writer_access(const h5::Where& w) {
  h5::Handle fapl{h5::check(H5Pcreate(H5P_FILE_ACCESS), w, "", "cannot create a file access list"), H5Pclose};
  H5AC_cache_config_t c;
  c.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  h5::check_status(H5Pget_mdc_config(fapl, &c), w, "", "cannot read the metadata cache configuration");
  c.set_initial_size = 1;
  c.initial_size = c.min_size = c.max_size = 256 * 1024;
  c.incr_mode = H5C_incr__off;
  c.flash_incr_mode = H5C_flash_incr__off;
  c.decr_mode = H5C_decr__off;
  h5::check_status(H5Pset_mdc_config(fapl, &c), w, "", "cannot configure the metadata cache");
  return fapl;
}

const char* motion_name(MeshSpec::Motion m) {
  return m == MeshSpec::Motion::Rotation ? "rotation" : m == MeshSpec::Motion::Translation ? "translation" : "none";
}

void write_vec3_attr(hid_t obj, const std::string& name, const Vec3d& v, const h5::Where& w) {
  h5::write_attr(obj, name, std::vector<double>(v.begin(), v.end()), w);
}

Vec3d read_vec3_attr(hid_t obj, const std::string& name, const h5::Where& w) {
  h5::Handle a = h5::open_attr(obj, name, w);
  if (h5::attr_elements(a) != 3) throw Error(w.at(name), "attribute does not have 3 elements");
  Vec3d v{};
  h5::check_status(H5Aread(a, H5T_NATIVE_DOUBLE, v.data()), w, name, "cannot read attribute");
  return v;
}

// The mesh's vertices (m) at time t, row-major V x 3, placed by the engine's pose.
std::vector<double> mesh_vertices_at(const MeshSpec& m, double t) {
  const MeshWall motion = mesh_wall_motion(m);
  const MeshPose pose = mesh_pose(motion, t);
  std::vector<double> out(3 * m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vec3<double> x = mesh_to_world(motion, pose, {m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]});
    for (int d = 0; d < 3; ++d) out[3 * i + std::size_t(d)] = x[d];
  }
  return out;
}

std::vector<double> flat(const std::vector<Vec3d>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const auto& x : v) out.insert(out.end(), x.begin(), x.end());
  return out;
}

}  // namespace

std::string xdmf_path_for(const std::string& h5_path) {
  std::filesystem::path p(h5_path);
  p.replace_extension(".xdmf");
  return p.string();
}

TrajectoryWriter::TrajectoryWriter(TrajectoryWriter&& o) noexcept
    : path_(std::move(o.path_)),
      xdmf_path_(std::move(o.xdmf_path_)),
      file_(std::exchange(o.file_, -1)),
      species_(std::move(o.species_)),
      meshes_(std::move(o.meshes_)),
      frames_(std::move(o.frames_)),
      xdmf_tail_at_(o.xdmf_tail_at_) {}

TrajectoryWriter& TrajectoryWriter::operator=(TrajectoryWriter&& o) noexcept {
  if (this != &o) {
    close();
    path_ = std::move(o.path_);
    xdmf_path_ = std::move(o.xdmf_path_);
    file_ = std::exchange(o.file_, -1);
    species_ = std::move(o.species_);
    meshes_ = std::move(o.meshes_);
    frames_ = std::move(o.frames_);
    xdmf_tail_at_ = o.xdmf_tail_at_;
  }
  return *this;
}

TrajectoryWriter::~TrajectoryWriter() { close(); }

void TrajectoryWriter::close() {
  if (file_ >= 0) {
    h5::QuietErrors quiet;
    H5Fclose(file_);
  }
  file_ = -1;
}

TrajectoryWriter TrajectoryWriter::create(const std::string& path, const Metadata& meta,
                                          const std::vector<Species>& species, const DrumSpec& drum,
                                          const std::vector<MeshSpec>& meshes) {
  h5::QuietErrors quiet;
  const h5::Where w{path};
  TrajectoryWriter tw;
  tw.path_ = path;
  tw.xdmf_path_ = xdmf_path_for(path);
  tw.species_ = species;
  tw.file_ = h5::check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, writer_access(w)), w, "",
                       "cannot create the trajectory file");
  const hid_t f = tw.file_;
  {
    h5::Handle g = h5::create_group(f, "metadata", w);
    const h5::Where wg{path + ": /metadata"};
    h5::write_attr(g, "code_version", meta.code_version.empty() ? std::string(TUMBLER_VERSION) : meta.code_version, wg);
    h5::write_attr(g, "kokkos_version", meta.kokkos_version.empty() ? kokkos_version_string() : meta.kokkos_version,
                   wg);
    h5::write_attr(g, "backend", meta.backend, wg);
    h5::write_attr(g, "precision", meta.precision, wg);
    h5::write_attr(g, "dt", meta.dt, wg);
    h5::write_attr(g, "scene", meta.scene_text, wg);
  }
  {
    h5::Handle g = h5::create_group(f, "species", w);
    const h5::Where wg{path + ": /species"};
    const hsize_t S = species.size();
    std::vector<std::string> names, materials;
    std::vector<std::int32_t> shape;
    std::vector<double> axes, block, bound, mass;
    for (const auto& s : species) {
      names.push_back(s.name);
      materials.push_back(s.material);
      shape.push_back(s.shape == ShapeKind::Sphere ? 0 : 1);
      axes.insert(axes.end(), s.semi_axes.begin(), s.semi_axes.end());
      block.push_back(s.n1);
      block.push_back(s.n2);
      bound.push_back(s.bounding_radius);
      mass.push_back(s.mass);
    }
    h5::write_strings(g, "name", names, wg);
    h5::write_dataset(g, "shape", H5T_STD_I32LE, H5T_NATIVE_INT32, shape.data(), {S}, wg);
    h5::write_dataset(g, "semi_axes", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, axes.data(), {S, 3}, wg);
    h5::write_dataset(g, "blockiness", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, block.data(), {S, 2}, wg);
    h5::write_dataset(g, "bounding_radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, bound.data(), {S}, wg);
    h5::write_dataset(g, "mass", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, mass.data(), {S}, wg);
    h5::write_strings(g, "material", materials, wg);
  }
  if (drum.enabled) {
    h5::Handle g = h5::create_group(f, "drum", w);
    const h5::Where wg{path + ": /drum"};
    h5::write_attr(g, "center", std::vector<double>(drum.center.begin(), drum.center.end()), wg);
    h5::write_attr(g, "axis", std::vector<double>(drum.axis.begin(), drum.axis.end()), wg);
    h5::write_attr(g, "radius", drum.radius, wg);
    h5::write_attr(g, "length", drum.length, wg);
    h5::write_attr(g, "angular_velocity", drum.angular_velocity, wg);
    h5::write_attr(g, "start_time", drum.start_time, wg);
  }
  if (!meshes.empty()) {
    h5::Handle walls = h5::create_group(f, "walls", w);
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      const MeshSpec& m = meshes[i];
      if (m.name.empty() || m.name == "." || m.name == ".." || m.name.find_first_of("/:") != std::string::npos)
        throw Error(path, "mesh wall name '" + m.name + "' cannot name a group of the trajectory",
                    "a non-empty name without '/' or ':', other than '.' and '..'");
      MeshSpec kept;  // what append can read back
      kept.name = m.name;
      kept.motion = m.motion;
      kept.axis = m.axis;
      kept.point = m.point;
      kept.angular_velocity = m.angular_velocity;
      kept.velocity = m.velocity;
      kept.start_time = m.start_time;
      kept.vertices = m.vertices;
      kept.triangles = m.triangles;
      h5::Handle g = h5::create_group(walls, m.name, w);
      const h5::Where wg{path + ": /walls/" + m.name};
      h5::write_attr(g, "index", std::int32_t(i), wg);
      h5::write_attr(g, "motion", std::string(motion_name(m.motion)), wg);
      write_vec3_attr(g, "axis", m.axis, wg);
      write_vec3_attr(g, "point", m.point, wg);
      h5::write_attr(g, "angular_velocity", m.angular_velocity, wg);
      write_vec3_attr(g, "velocity", m.velocity, wg);
      h5::write_attr(g, "start_time", m.start_time, wg);
      const std::vector<double> v = flat(m.vertices);
      std::vector<std::int32_t> tri;
      for (const auto& t : m.triangles) tri.insert(tri.end(), t.begin(), t.end());
      h5::write_dataset(g, "vertices", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), {hsize_t(m.vertices.size()), 3},
                        wg);
      h5::write_dataset(g, "triangles", H5T_STD_I32LE, H5T_NATIVE_INT32, tri.data(), {hsize_t(m.triangles.size()), 3},
                        wg);
      tw.meshes_.push_back(std::move(kept));
    }
  }
  {
    h5::Handle g = h5::create_group(f, "frames", w);
    h5::write_attr(g, "count", std::int64_t(0), h5::Where{path + ": /frames"});
  }
  h5::check_status(H5Fflush(f, H5F_SCOPE_GLOBAL), w, "", "cannot flush the trajectory file");
  tw.write_xdmf();
  return tw;
}

TrajectoryWriter TrajectoryWriter::append(const std::string& path, std::int64_t frames_written) {
  h5::QuietErrors quiet;
  const h5::Where w{path};
  const std::string valid = "the trajectory.h5 written by the run that produced the checkpoint";
  if (!std::filesystem::exists(path)) throw Error(path, "trajectory file to append to does not exist", valid);
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error(path, "not an HDF5 file (corrupt or wrong file)", valid);
  TrajectoryWriter tw;
  tw.path_ = path;
  tw.xdmf_path_ = xdmf_path_for(path);
  tw.file_ = H5Fopen(path.c_str(), H5F_ACC_RDWR, writer_access(w));
  if (tw.file_ < 0) throw Error(path, "cannot open the trajectory for appending (corrupt, or open elsewhere?)", valid);
  const hid_t f = tw.file_;
  {
    h5::Handle g = h5::open_group(f, "species", w);
    const h5::Where wg{path + ": /species"};
    std::vector<hsize_t> d1{h5::kAnyLength};
    const auto shape = h5::read_dataset<std::int32_t>(g, "shape", H5T_NATIVE_INT32, d1, wg);
    const hsize_t S = d1[0];
    std::vector<hsize_t> d3{S, 3}, d2{S, 2}, ds{S};
    const auto axes = h5::read_dataset<double>(g, "semi_axes", H5T_NATIVE_DOUBLE, d3, wg);
    const auto block = h5::read_dataset<double>(g, "blockiness", H5T_NATIVE_DOUBLE, d2, wg);
    const auto bound = h5::read_dataset<double>(g, "bounding_radius", H5T_NATIVE_DOUBLE, ds, wg);
    const auto mass = h5::read_dataset<double>(g, "mass", H5T_NATIVE_DOUBLE, ds, wg);
    // Names and materials: variable-length strings.
    auto read_strings = [&](const char* name) {
      h5::Handle d = h5::open_dataset(g, name, wg);
      h5::Handle ft{H5Dget_type(d), H5Tclose};
      if (H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) <= 0)
        throw Error(wg.at(name), "dataset is not variable-length strings", valid);
      h5::Handle t = h5::string_type(H5Tget_cset(ft));
      std::vector<char*> p(S, nullptr);
      if (S > 0) h5::check_status(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), wg, name, "cannot read");
      std::vector<std::string> out;
      for (char* c : p) {
        out.emplace_back(c ? c : "");
        if (c) H5free_memory(c);
      }
      return out;
    };
    const auto names = read_strings("name");
    const auto materials = read_strings("material");
    for (hsize_t i = 0; i < S; ++i) {
      Species s;
      s.name = names[i];
      s.material = materials[i];
      s.shape = shape[i] == 0 ? ShapeKind::Sphere : ShapeKind::Superquadric;
      s.semi_axes = {axes[3 * i], axes[3 * i + 1], axes[3 * i + 2]};
      s.n1 = block[2 * i];
      s.n2 = block[2 * i + 1];
      s.bounding_radius = bound[i];
      s.mass = mass[i];
      tw.species_.push_back(s);
    }
  }
  if (h5::exists(f, "walls")) {
    h5::Handle walls = h5::open_group(f, "walls", w);
    H5G_info_t info{};
    h5::check_status(H5Gget_info(walls, &info), w, "walls", "cannot list the group");
    std::vector<std::pair<std::int32_t, MeshSpec>> found;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len = H5Lget_name_by_idx(walls, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0) throw Error(path + ": /walls", "cannot list the group", valid);
      std::string name(std::size_t(len) + 1, '\0');
      H5Lget_name_by_idx(walls, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
      name.resize(std::size_t(len));
      h5::Handle g = h5::open_group(walls, name, w);
      const h5::Where wg{path + ": /walls/" + name};
      MeshSpec m;
      m.name = name;
      const std::string motion = h5::read_attr_string(g, "motion", wg);
      m.motion = motion == "rotation"      ? MeshSpec::Motion::Rotation
                 : motion == "translation" ? MeshSpec::Motion::Translation
                                           : MeshSpec::Motion::None;
      m.axis = read_vec3_attr(g, "axis", wg);
      m.point = read_vec3_attr(g, "point", wg);
      m.angular_velocity = h5::read_attr_double(g, "angular_velocity", wg);
      m.velocity = read_vec3_attr(g, "velocity", wg);
      m.start_time = h5::read_attr_double(g, "start_time", wg);
      std::vector<hsize_t> dv{h5::kAnyLength, 3}, dt{h5::kAnyLength, 3};
      const auto v = h5::read_dataset<double>(g, "vertices", H5T_NATIVE_DOUBLE, dv, wg);
      const auto t = h5::read_dataset<std::int32_t>(g, "triangles", H5T_NATIVE_INT32, dt, wg);
      for (hsize_t k = 0; k < dv[0]; ++k) m.vertices.push_back({v[3 * k], v[3 * k + 1], v[3 * k + 2]});
      for (hsize_t k = 0; k < dt[0]; ++k) m.triangles.push_back({t[3 * k], t[3 * k + 1], t[3 * k + 2]});
      found.emplace_back(h5::read_attr_int32(g, "index", wg), std::move(m));
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [index, m] : found) tw.meshes_.push_back(std::move(m));
  }
  h5::Handle frames = h5::open_group(f, "frames", w);
  const h5::Where wf{path + ": /frames"};
  const std::int64_t count = h5::read_attr_int64(frames, "count", wf);
  if (frames_written < 0 || frames_written > count)
    throw Error(path,
                fmt::format("the checkpoint expects {} frames but the trajectory has {} complete frames",
                            frames_written, count),
                valid);
  for (std::int64_t k = 0; k < frames_written; ++k) {
    const std::string name = frame_name(k);
    h5::Handle g = h5::open_group(frames, name, wf);
    const h5::Where wg{path + ": /frames/" + name};
    FrameRecord r;
    r.time = h5::read_attr_double(g, "time", wg);
    h5::Handle d = h5::open_dataset(g, "id", wg);
    const auto dims = h5::dataset_dims(d);
    if (dims.size() != 1) throw Error(wg.at("id"), "dataset is not one-dimensional", valid);
    r.n = std::int64_t(dims[0]);
    tw.frames_.push_back(r);
  }
  // Frames after the checkpoint (complete or not) are written again by the resumed run.
  for (std::int64_t k = frames_written;; ++k) {
    const std::string name = frame_name(k);
    if (!h5::exists(frames, name)) break;
    h5::check_status(H5Ldelete(frames, name.c_str(), H5P_DEFAULT), wf, name, "cannot remove a stale frame");
  }
  h5::write_attr(frames, "count", std::int64_t(frames_written), wf);
  h5::check_status(H5Fflush(f, H5F_SCOPE_GLOBAL), w, "", "cannot flush the trajectory file");
  tw.write_xdmf();
  return tw;
}

void TrajectoryWriter::write_frame(const HostParticles& p, double time, std::int64_t step, double drum_angle) {
  if (file_ < 0) throw Error(path_, "write_frame on a closed trajectory writer");
  h5::QuietErrors quiet;
  const std::int64_t k = frames_written();
  const std::string name = frame_name(k);
  const h5::Where w{path_};
  const h5::Where wg{path_ + ": /frames/" + name};
  const std::size_t n = p.n;
  if (n > 0 && (p.x.extent(0) < n || p.v.extent(0) < n || p.omega.extent(0) < n || p.q.extent(0) < n ||
                p.species.extent(0) < n || p.id.extent(0) < n))
    throw Error(wg.file, "HostParticles views are shorter than n = " + std::to_string(n));
  std::vector<double> pos(3 * n), vel(3 * n), omg(3 * n), quat(4 * n), axes(3 * n), block(2 * n), tensor(9 * n);
  std::vector<std::int64_t> id(n);
  std::vector<std::int32_t> sp(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int s = p.species(i);
    if (s < 0 || std::size_t(s) >= species_.size())
      throw Error(wg.file, fmt::format("particle {} (id {}) has species index {}", i, p.id(i), s),
                  fmt::format("an index into the {} species of the trajectory", species_.size()));
    const Species& spec = species_[std::size_t(s)];
    id[i] = p.id(i);
    sp[i] = s;
    double q[4];
    for (int c = 0; c < 3; ++c) {
      pos[3 * i + c] = p.x(i, c);
      vel[3 * i + c] = p.v(i, c);
      omg[3 * i + c] = p.omega(i, c);
      axes[3 * i + c] = spec.semi_axes[c];
    }
    for (int c = 0; c < 4; ++c) quat[4 * i + c] = q[c] = p.q(i, c);
    block[2 * i] = spec.n1;
    block[2 * i + 1] = spec.n2;
    shape_tensor(q, spec.semi_axes, &tensor[9 * i]);
  }
  {
    h5::Handle frames = h5::open_group(file_, "frames", w);
    if (h5::exists(frames, name)) H5Ldelete(frames, name.c_str(), H5P_DEFAULT);  // left by a failed attempt
    h5::Handle g = h5::create_group(frames, name, wg);
    h5::write_attr(g, "time", time, wg);
    h5::write_attr(g, "step", std::int64_t(step), wg);
    h5::write_attr(g, "drum_angle", drum_angle, wg);
    const hsize_t N = n;
    h5::write_dataset(g, "id", H5T_STD_I64LE, H5T_NATIVE_INT64, id.data(), {N}, wg);
    h5::write_dataset(g, "species", H5T_STD_I32LE, H5T_NATIVE_INT32, sp.data(), {N}, wg);
    h5::write_dataset(g, "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, pos.data(), {N, 3}, wg);
    h5::write_dataset(g, "velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, vel.data(), {N, 3}, wg);
    h5::write_dataset(g, "angular_velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, omg.data(), {N, 3}, wg);
    h5::write_dataset(g, "orientation", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, quat.data(), {N, 4}, wg);
    h5::write_dataset(g, "semi_axes", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, axes.data(), {N, 3}, wg);
    h5::write_dataset(g, "blockiness", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, block.data(), {N, 2}, wg);
    h5::write_dataset(g, "shape_tensor", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, tensor.data(), {N, 9}, wg);
    // Moving meshes: their vertices at this frame's time.
    h5::Handle walls;
    for (const MeshSpec& m : meshes_) {
      if (m.motion == MeshSpec::Motion::None) continue;
      if (!walls.valid()) walls = h5::create_group(g, "walls", wg);
      h5::Handle gm = h5::create_group(walls, m.name, wg);
      const h5::Where wm{wg.file + "/walls/" + m.name};
      const std::vector<double> v = mesh_vertices_at(m, time);
      h5::write_dataset(gm, "vertices", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), {hsize_t(m.vertices.size()), 3},
                        wm);
    }
    // The frame is complete: flush its data before the count that publishes it, then the count.
    h5::check_status(H5Fflush(file_, H5F_SCOPE_GLOBAL), w, "", "cannot flush the trajectory file");
    h5::write_attr(frames, "count", std::int64_t(k + 1), h5::Where{path_ + ": /frames"});
  }
  h5::check_status(H5Fflush(file_, H5F_SCOPE_GLOBAL), w, "", "cannot flush the trajectory file");
  frames_.push_back({time, std::int64_t(n)});
  append_xdmf_frame();
}

std::string TrajectoryWriter::xdmf_grid(std::int64_t k) const {
  const std::string h5_name = xml_escape(std::filesystem::path(path_).filename().string());
  const std::string fr = frame_name(k);
  const std::int64_t n = frames_[std::size_t(k)].n;
  // Without meshes a time step is the particle grid itself; with meshes, a spatial collection
  // of the particle grid and the meshes' grids, two levels deeper.
  const bool collection = !meshes_.empty();
  const std::string pad = collection ? "  " : "";
  auto item = [&](const std::string& where, const std::string& dims, const char* type, int prec) {
    return fmt::format(
        "{}          <DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{}:{}"
        "</DataItem>\n",
        pad, dims, type, prec, h5_name, where);
  };
  auto attribute = [&](const std::string& ds, const char* kind, int cols, const char* type, int prec) {
    const std::string dims = cols == 1 ? std::to_string(n) : fmt::format("{} {}", n, cols);
    return fmt::format("{}        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Node\">\n", pad, ds, kind) +
           item("/frames/" + fr + "/" + ds, dims, type, prec) + pad + "        </Attribute>\n";
  };
  const std::string time = fmt::format("        <Time Value=\"{}\"/>\n", exact(frames_[std::size_t(k)].time));
  std::string x;
  x.reserve(2600 + meshes_.size() * 800);
  if (collection) {
    x += fmt::format("      <Grid Name=\"frame_{}\" GridType=\"Collection\" CollectionType=\"Spatial\">\n", fr);
    x += time;
    x += "        <Grid Name=\"particles\" GridType=\"Uniform\">\n";
  } else {
    x += fmt::format("      <Grid Name=\"frame_{}\" GridType=\"Uniform\">\n", fr);
    x += time;
  }
  x += fmt::format("{}        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\"/>\n",
                   pad, n);
  x += pad + "        <Geometry GeometryType=\"XYZ\">\n";
  x += item("/frames/" + fr + "/position", fmt::format("{} 3", n), "Float", 8);
  x += pad + "        </Geometry>\n";
  x += attribute("id", "Scalar", 1, "Int", 8);
  x += attribute("species", "Scalar", 1, "Int", 4);
  x += attribute("velocity", "Vector", 3, "Float", 8);
  x += attribute("angular_velocity", "Vector", 3, "Float", 8);
  x += attribute("orientation", "Matrix", 4, "Float", 8);
  x += attribute("semi_axes", "Vector", 3, "Float", 8);
  x += attribute("blockiness", "Matrix", 2, "Float", 8);
  x += attribute("shape_tensor", "Tensor", 9, "Float", 8);
  if (collection) {
    x += "        </Grid>\n";
    for (const MeshSpec& m : meshes_) {
      const std::string name = xml_escape(m.name);
      const std::string vertices = m.motion == MeshSpec::Motion::None
                                       ? "/walls/" + name + "/vertices"
                                       : "/frames/" + fr + "/walls/" + name + "/vertices";
      x += fmt::format("        <Grid Name=\"{}\" GridType=\"Uniform\">\n", name);
      x += fmt::format("          <Topology TopologyType=\"Triangle\" NumberOfElements=\"{}\">\n", m.triangles.size());
      x += item("/walls/" + name + "/triangles", fmt::format("{} 3", m.triangles.size()), "Int", 4);
      x += "          </Topology>\n";
      x += "          <Geometry GeometryType=\"XYZ\">\n";
      x += item(vertices, fmt::format("{} 3", m.vertices.size()), "Float", 8);
      x += "          </Geometry>\n";
      x += "        </Grid>\n";
    }
  }
  x += "      </Grid>\n";
  return x;
}

void TrajectoryWriter::write_xdmf() {
  const std::string h5_name = xml_escape(std::filesystem::path(path_).filename().string());
  std::string x;
  x.reserve(1024 + frames_.size() * 2600);
  x += "<?xml version=\"1.0\" ?>\n";
  x += "<!-- Index of the complete frames of " + h5_name + " (written by Tumbler; docs/output.md) -->\n";
  x += "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n";
  x += "  <Domain>\n";
  x += "    <Grid Name=\"trajectory\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < frames_.size(); ++k) x += xdmf_grid(std::int64_t(k));
  const std::int64_t tail_at = std::int64_t(x.size());
  x += kXdmfTail;

  const std::string tmp = xdmf_path_ + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << x;
    out.flush();
    if (!out) throw Error(tmp, "cannot write the XDMF index", "a writable output directory");
  }
  if (std::rename(tmp.c_str(), xdmf_path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error(xdmf_path_, "cannot rename " + tmp + " over the XDMF index: " + why, "a writable output directory");
  }
  xdmf_tail_at_ = tail_at;
}

void TrajectoryWriter::append_xdmf_frame() {
  const std::string grid = xdmf_grid(frames_written() - 1);
  const std::string tail(kXdmfTail);
  const off_t at = off_t(xdmf_tail_at_);
  const int fd = ::open(xdmf_path_.c_str(), O_WRONLY | O_CLOEXEC);
  struct stat st {};
  // The file is not the one this writer left (removed, replaced or edited): write it whole.
  if (fd < 0 || ::fstat(fd, &st) != 0 || st.st_size != at + off_t(tail.size())) {
    if (fd >= 0) ::close(fd);
    write_xdmf();
    return;
  }
  // One write puts the frame over the old closing tags and the tags after it.
  const std::string x = grid + tail;
  const bool ok = write_all(fd, x, at);
  if (!ok) {
    // Disk full or similar: put the closing tags back so the earlier frames stay indexed.
    const std::string why = std::strerror(errno);
    const bool restored = write_all(fd, tail, at) && ::ftruncate(fd, at + off_t(tail.size())) == 0;
    ::close(fd);
    throw Error(xdmf_path_,
                "cannot add frame " + frame_name(frames_written() - 1) + " to the XDMF index: " + why +
                    (restored ? "" : " (the index may now be incomplete XML)"),
                "a writable output directory with free space");
  }
  if (::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    throw Error(xdmf_path_, "cannot write the XDMF index: " + why, "a writable output directory with free space");
  }
  xdmf_tail_at_ += std::int64_t(grid.size());
}

}  // namespace tumbler::io
