#include "io/trajectory_reader.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <type_traits>
#include <utility>

#include "core/error.hpp"

namespace tumbler::io {

static_assert(std::is_same_v<hid_t, std::int64_t>, "Trajectory stores a hid_t in an int64");

namespace {

// Silences HDF5's own error stack printing while a reader call runs; we report our own errors.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Owns one HDF5 identifier.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

std::string where(const std::string& file, const std::string& object) { return file + ":" + object; }

bool link_exists(hid_t loc, const std::string& name) {
  // H5Lexists on a path needs every intermediate link to exist; our names are single links.
  return H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0;
}

Handle open_group(hid_t loc, const std::string& name, const std::string& file, const std::string& full) {
  if (!link_exists(loc, name)) throw Error(where(file, full), "missing group", "the layout of docs/output.md");
  Handle g(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok()) throw Error(where(file, full), "cannot open group (not a group?)");
  return g;
}

// Reads a numeric attribute of n elements (HDF5 converts the stored type to T).
template <class T>
void read_attr(hid_t loc, const char* name, T* out, hsize_t n, const std::string& file, const std::string& obj) {
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>, "read_attr reads double or int64");
  const std::string w = where(file, obj + " attribute " + name);
  if (H5Aexists(loc, name) <= 0) throw Error(w, "missing attribute", "the layout of docs/output.md");
  Handle a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Handle s(H5Aget_space(a.get()), H5Sclose);
  const hssize_t count = H5Sget_simple_extent_npoints(s.get());
  if (count != static_cast<hssize_t>(n))
    throw Error(w, "has " + std::to_string(count) + " elements", std::to_string(n) + " elements");
  hid_t mem = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  if (H5Aread(a.get(), mem, out) < 0) throw Error(w, "cannot be read as a number");
}

std::string read_string_attr(hid_t loc, const char* name, const std::string& file, const std::string& obj) {
  const std::string w = where(file, obj + " attribute " + name);
  if (H5Aexists(loc, name) <= 0) throw Error(w, "missing attribute", "the layout of docs/output.md");
  Handle a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Handle t(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_STRING) throw Error(w, "is not a string");
  {
    // The reads below have room for one string: an array of them would overrun it.
    Handle s(H5Aget_space(a.get()), H5Sclose);
    const hssize_t count = H5Sget_simple_extent_npoints(s.get());
    if (count != 1) throw Error(w, "has " + std::to_string(count) + " elements", "one string");
  }
  if (H5Tis_variable_str(t.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a.get(), mem.get(), &p) < 0) throw Error(w, "cannot be read");
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  const size_t size = H5Tget_size(t.get());
  std::string buf(size, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), size);
  if (H5Aread(a.get(), mem.get(), buf.data()) < 0) throw Error(w, "cannot be read");
  return buf.substr(0, buf.find('\0'));
}

// Opens a dataset and checks its shape: rows x cols (cols = 0: rank 1).
Handle open_dataset(hid_t loc, const std::string& name, hsize_t rows_expected, hsize_t cols, bool check_rows,
                    hsize_t* rows_out, const std::string& file, const std::string& obj) {
  const std::string w = where(file, obj + "/" + name);
  if (!link_exists(loc, name)) throw Error(w, "missing dataset", "the layout of docs/output.md");
  Handle d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) throw Error(w, "cannot open dataset (not a dataset?)");
  Handle s(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  hsize_t dims[2] = {0, 0};
  const int want_rank = cols == 0 ? 1 : 2;
  if (rank != want_rank)
    throw Error(w, "has rank " + std::to_string(rank),
                cols == 0 ? "rank 1" : "rank 2 with " + std::to_string(cols) + " columns");
  H5Sget_simple_extent_dims(s.get(), dims, nullptr);
  if (cols != 0 && dims[1] != cols)
    throw Error(w, "has " + std::to_string(dims[1]) + " columns", std::to_string(cols) + " columns");
  if (check_rows && dims[0] != rows_expected)
    throw Error(w, "has " + std::to_string(dims[0]) + " rows",
                std::to_string(rows_expected) + " rows (as the other datasets)");
  // The declared shape must be backed by data in the file: a few bytes of header can declare
  // 2^40 rows (a chunked dataset never written), which must not become an allocation.
  Handle t(H5Dget_type(d.get()), H5Tclose);
  const hsize_t elem = H5Tis_variable_str(t.get()) > 0 ? 1 : H5Tget_size(t.get());
  hsize_t need = 0;
  if (__builtin_mul_overflow(dims[0], cols == 0 ? 1 : cols, &need) || __builtin_mul_overflow(need, elem, &need) ||
      H5Dget_storage_size(d.get()) < need)
    throw Error(w, "holds " + std::to_string(H5Dget_storage_size(d.get())) + " bytes of data, fewer than its " +
                       std::to_string(dims[0]) + " rows need (truncated or corrupt)",
                "a complete dataset as tumbler run writes it");
  if (rows_out) *rows_out = dims[0];
  return d;
}

template <class T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
}

// Reads a numeric dataset of rows x C elements of T into a vector of Elem (T or std::array<T, C>).
template <class Elem, class T, std::size_t C>
std::vector<Elem> read_numeric(hid_t loc, const std::string& name, hsize_t* rows, bool check_rows,
                               const std::string& file, const std::string& obj) {
  hsize_t n = 0;
  Handle d = open_dataset(loc, name, *rows, C == 1 ? 0 : C, check_rows, &n, file, obj);
  std::vector<Elem> out(n);
  if (n > 0 && H5Dread(d.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error(where(file, obj + "/" + name), "cannot be read as numbers");
  *rows = n;
  return out;
}

std::vector<std::string> read_strings(hid_t loc, const std::string& name, hsize_t rows, bool check_rows,
                                      const std::string& file, const std::string& obj) {
  const std::string w = where(file, obj + "/" + name);
  hsize_t n = 0;
  Handle d = open_dataset(loc, name, rows, 0, check_rows, &n, file, obj);
  Handle t(H5Dget_type(d.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_STRING) throw Error(w, "is not a string dataset");
  std::vector<std::string> out(n);
  if (n == 0) return out;
  if (H5Tis_variable_str(t.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    std::vector<char*> p(n, nullptr);
    if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) < 0) throw Error(w, "cannot be read");
    for (hsize_t i = 0; i < n; ++i) out[i] = p[i] ? p[i] : "";
    Handle s(H5Dget_space(d.get()), H5Sclose);
    H5Dvlen_reclaim(mem.get(), s.get(), H5P_DEFAULT, p.data());
    return out;
  }
  const size_t size = H5Tget_size(t.get());
  std::vector<char> buf(size * n);
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), size);
  if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) throw Error(w, "cannot be read");
  for (hsize_t i = 0; i < n; ++i) {
    std::string s(buf.data() + i * size, size);
    out[i] = s.substr(0, s.find('\0'));
  }
  return out;
}

// The names of the links in group g (obj, for messages).
std::vector<std::string> member_names(hid_t g, const std::string& path, const std::string& obj) {
  H5G_info_t info;
  if (H5Gget_info(g, &info) < 0) throw Error(where(path, obj), "cannot list the group");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) throw Error(where(path, obj), "cannot list the group");
    std::string name(std::size_t(len) + 1, '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
    name.resize(std::size_t(len));
    names.push_back(std::move(name));
  }
  return names;
}

// The cylinder that holds the first rotating mesh wall under /walls (TrajectoryDrum::source),
// or nothing when no mesh wall rotates.
std::optional<TrajectoryDrum> drum_from_rotating_mesh(hid_t file, const std::string& path) {
  Handle walls = open_group(file, "walls", path, "/walls");
  // By the index attribute (the scene's order), not by name.
  std::vector<std::pair<std::int64_t, std::string>> rotating;
  for (const std::string& name : member_names(walls.get(), path, "/walls")) {
    const std::string obj = "/walls/" + name;
    Handle g = open_group(walls.get(), name.c_str(), path, obj);
    if (read_string_attr(g.get(), "motion", path, obj) != "rotation") continue;
    std::int64_t index = 0;  // stored as int32; HDF5 converts
    read_attr(g.get(), "index", &index, 1, path, obj);
    rotating.emplace_back(index, name);
  }
  if (rotating.empty()) return std::nullopt;
  std::sort(rotating.begin(), rotating.end());
  const std::string& name = rotating.front().second;
  const std::string obj = "/walls/" + name;
  Handle g = open_group(walls.get(), name.c_str(), path, obj);
  std::array<double, 3> axis{}, point{};
  TrajectoryDrum d;
  read_attr(g.get(), "axis", axis.data(), 3, path, obj);
  read_attr(g.get(), "point", point.data(), 3, path, obj);
  read_attr(g.get(), "angular_velocity", &d.angular_velocity, 1, path, obj);
  read_attr(g.get(), "start_time", &d.start_time, 1, path, obj);
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(n > 0)) throw Error(where(path, obj + " attribute axis"), "is a zero vector", "a nonzero direction");
  for (double& c : axis) c /= n;
  hsize_t rows = 0;
  const auto v = read_numeric<std::array<double, 3>, double, 3>(g.get(), "vertices", &rows, false, path, obj);
  if (v.empty()) throw Error(where(path, obj + "/vertices"), "is empty", "the mesh's vertices");
  double lo = INFINITY, hi = -INFINITY, r2 = 0;
  for (const auto& x : v) {
    const double r[3] = {x[0] - point[0], x[1] - point[1], x[2] - point[2]};
    const double s = r[0] * axis[0] + r[1] * axis[1] + r[2] * axis[2];
    lo = std::min(lo, s);
    hi = std::max(hi, s);
    const double p[3] = {r[0] - s * axis[0], r[1] - s * axis[1], r[2] - s * axis[2]};
    r2 = std::max(r2, p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  }
  const double mid = 0.5 * (lo + hi);
  for (int k = 0; k < 3; ++k) d.center[k] = point[k] + mid * axis[k];
  d.axis = axis;
  d.radius = std::sqrt(r2);
  d.length = hi - lo;
  d.source = obj;
  return d;
}

// Every mesh wall under /walls, in the order of their index attributes.
std::vector<TrajectoryMesh> read_meshes(hid_t file, const std::string& path) {
  Handle walls = open_group(file, "walls", path, "/walls");
  std::vector<std::pair<std::int64_t, TrajectoryMesh>> found;
  for (const std::string& name : member_names(walls.get(), path, "/walls")) {
    const std::string obj = "/walls/" + name;
    Handle g = open_group(walls.get(), name.c_str(), path, obj);
    TrajectoryMesh m;
    m.name = name;
    m.motion = read_string_attr(g.get(), "motion", path, obj);
    std::int64_t index = 0;
    read_attr(g.get(), "index", &index, 1, path, obj);
    hsize_t rows = 0;
    m.vertices = read_numeric<std::array<double, 3>, double, 3>(g.get(), "vertices", &rows, false, path, obj);
    rows = 0;
    m.triangles = read_numeric<std::array<std::int32_t, 3>, std::int32_t, 3>(g.get(), "triangles", &rows, false, path, obj);
    for (const auto& t : m.triangles)
      for (std::int32_t v : t)
        if (v < 0 || std::size_t(v) >= m.vertices.size())
          throw Error(where(path, obj + "/triangles"), "refers to vertex " + std::to_string(v),
                      "0 to " + std::to_string(m.vertices.size()) + " - 1 (rows of vertices)");
    found.emplace_back(index, std::move(m));
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<TrajectoryMesh> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

std::string frame_name(std::int64_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(k));
  return buf;
}

}  // namespace

double TrajectorySpecies::volume() const { return 4.0 / 3.0 * M_PI * semi_axes[0] * semi_axes[1] * semi_axes[2]; }

Trajectory::Trajectory(Trajectory&& o) noexcept
    : path_(std::move(o.path_)),
      file_(std::exchange(o.file_, -1)),
      metadata_(std::move(o.metadata_)),
      species_(std::move(o.species_)),
      drum_(std::move(o.drum_)) {}

Trajectory& Trajectory::operator=(Trajectory&& o) noexcept {
  if (this != &o) {
    if (file_ >= 0) H5Fclose(file_);
    path_ = std::move(o.path_);
    file_ = std::exchange(o.file_, -1);
    metadata_ = std::move(o.metadata_);
    species_ = std::move(o.species_);
    drum_ = std::move(o.drum_);
  }
  return *this;
}

Trajectory::~Trajectory() {
  if (file_ >= 0) H5Fclose(file_);
}

Trajectory open_trajectory(const std::string& path) {
  QuietHdf5 quiet;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path, "no such file", "a trajectory.h5 written by tumbler run");
  if (std::filesystem::is_directory(path, ec))
    throw Error(path, "is a directory", "a trajectory.h5 file (the run directory holds one)");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error(path, "not an HDF5 file", "a trajectory.h5 written by tumbler run");

  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_file_locking(fapl.get(), false, true);  // a running simulation may hold the file open
  Trajectory t;
  t.path_ = path;
  t.file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get());
  if (t.file_ < 0) throw Error(path, "cannot open the HDF5 file for reading");

  {
    Handle m = open_group(t.file_, "metadata", path, "/metadata");
    auto& md = t.metadata_;
    md.code_version = read_string_attr(m.get(), "code_version", path, "/metadata");
    md.kokkos_version = read_string_attr(m.get(), "kokkos_version", path, "/metadata");
    md.backend = read_string_attr(m.get(), "backend", path, "/metadata");
    md.precision = read_string_attr(m.get(), "precision", path, "/metadata");
    read_attr(m.get(), "dt", &md.dt, 1, path, "/metadata");
    md.scene = read_string_attr(m.get(), "scene", path, "/metadata");
  }
  {
    const std::string obj = "/species";
    Handle g = open_group(t.file_, "species", path, obj);
    // "name" fixes S; every other dataset must have S rows.
    auto names = read_strings(g.get(), "name", 0, false, path, obj);
    const hsize_t s = names.size();
    hsize_t rows = s;
    auto shape = read_numeric<std::int32_t, std::int32_t, 1>(g.get(), "shape", &rows, true, path, obj);
    auto semi = read_numeric<std::array<double, 3>, double, 3>(g.get(), "semi_axes", &rows, true, path, obj);
    auto block = read_numeric<std::array<double, 2>, double, 2>(g.get(), "blockiness", &rows, true, path, obj);
    auto brad = read_numeric<double, double, 1>(g.get(), "bounding_radius", &rows, true, path, obj);
    auto mass = read_numeric<double, double, 1>(g.get(), "mass", &rows, true, path, obj);
    auto mat = read_strings(g.get(), "material", s, true, path, obj);
    t.species_.resize(s);
    for (hsize_t i = 0; i < s; ++i) {
      auto& sp = t.species_[i];
      sp.name = names[i];
      sp.shape = shape[i];
      sp.semi_axes = semi[i];
      sp.blockiness = block[i];
      sp.bounding_radius = brad[i];
      sp.mass = mass[i];
      sp.material = mat[i];
    }
  }
  if (link_exists(t.file_, "drum")) {
    const std::string obj = "/drum";
    Handle g = open_group(t.file_, "drum", path, obj);
    TrajectoryDrum d;
    read_attr(g.get(), "center", d.center.data(), 3, path, obj);
    read_attr(g.get(), "axis", d.axis.data(), 3, path, obj);
    read_attr(g.get(), "radius", &d.radius, 1, path, obj);
    read_attr(g.get(), "length", &d.length, 1, path, obj);
    read_attr(g.get(), "angular_velocity", &d.angular_velocity, 1, path, obj);
    read_attr(g.get(), "start_time", &d.start_time, 1, path, obj);
    const double n = std::sqrt(d.axis[0] * d.axis[0] + d.axis[1] * d.axis[1] + d.axis[2] * d.axis[2]);
    if (!(n > 0)) throw Error(where(path, "/drum attribute axis"), "is a zero vector", "a nonzero direction");
    for (double& c : d.axis) c /= n;
    t.drum_ = d;
  } else if (link_exists(t.file_, "walls")) {
    t.drum_ = drum_from_rotating_mesh(t.file_, path);
  }
  if (link_exists(t.file_, "walls")) t.meshes_ = read_meshes(t.file_, path);
  t.frame_count();  // checks /frames and its count now, so a broken file fails at open
  return t;
}

std::int64_t Trajectory::frame_count() const {
  QuietHdf5 quiet;
  Handle g = open_group(file_, "frames", path_, "/frames");
  std::int64_t count = 0;
  read_attr(g.get(), "count", &count, 1, path_, "/frames");
  if (count < 0) throw Error(where(path_, "/frames attribute count"), "is negative", "count >= 0");
  return count;
}

TrajectoryFrame Trajectory::read_frame(std::int64_t k, unsigned fields) const {
  QuietHdf5 quiet;
  const std::int64_t count = frame_count();
  if (k < 0 || k >= count)
    throw Error(path_, "frame " + std::to_string(k) + " requested",
                count > 0 ? "0 to " + std::to_string(count - 1) : "none: the file has no complete frames");
  const std::string name = frame_name(k);
  const std::string obj = "/frames/" + name;
  Handle frames = open_group(file_, "frames", path_, "/frames");
  Handle g = open_group(frames.get(), name, path_, obj);
  TrajectoryFrame f;
  f.index = k;
  read_attr(g.get(), "time", &f.time, 1, path_, obj);
  read_attr(g.get(), "step", &f.step, 1, path_, obj);
  read_attr(g.get(), "drum_angle", &f.drum_angle, 1, path_, obj);

  // The first dataset read fixes N; the others must agree.
  hsize_t n = 0;
  bool have_n = false;
  auto read_one = [&](unsigned bit, auto& out, const char* dname, auto tag) {
    if (!(fields & bit)) return;
    using Elem = typename std::decay_t<decltype(out)>::value_type;
    using T = typename decltype(tag)::first_type;
    constexpr std::size_t C = decltype(tag)::second_type::value;
    out = read_numeric<Elem, T, C>(g.get(), dname, &n, have_n, path_, obj);
    have_n = true;
  };
  using one = std::integral_constant<std::size_t, 1>;
  using two = std::integral_constant<std::size_t, 2>;
  using three = std::integral_constant<std::size_t, 3>;
  using four = std::integral_constant<std::size_t, 4>;
  read_one(kId, f.id, "id", std::pair<std::int64_t, one>{});
  read_one(kSpecies, f.species, "species", std::pair<std::int32_t, one>{});
  read_one(kPosition, f.position, "position", std::pair<double, three>{});
  read_one(kVelocity, f.velocity, "velocity", std::pair<double, three>{});
  read_one(kAngularVelocity, f.angular_velocity, "angular_velocity", std::pair<double, three>{});
  read_one(kOrientation, f.orientation, "orientation", std::pair<double, four>{});
  read_one(kSemiAxes, f.semi_axes, "semi_axes", std::pair<double, three>{});
  read_one(kBlockiness, f.blockiness, "blockiness", std::pair<double, two>{});

  const auto s = static_cast<std::int32_t>(species_.size());
  for (std::size_t i = 0; i < f.species.size(); ++i)
    if (f.species[i] < 0 || f.species[i] >= s)
      throw Error(where(path_, obj + "/species"),
                  "particle " + std::to_string(i) + " has species " + std::to_string(f.species[i]),
                  "0 to " + std::to_string(s - 1) + " (rows of /species)");
  return f;
}

std::vector<std::array<double, 3>> Trajectory::mesh_vertices(std::size_t m, std::int64_t k) const {
  QuietHdf5 quiet;
  if (m >= meshes_.size())
    throw Error(path_, "mesh wall " + std::to_string(m) + " requested",
                meshes_.empty() ? "none: the scene has no mesh walls" : "0 to " + std::to_string(meshes_.size() - 1));
  const TrajectoryMesh& mesh = meshes_[m];
  if (mesh.motion == "none") return mesh.vertices;
  const std::int64_t count = frame_count();
  if (k < 0 || k >= count)
    throw Error(path_, "frame " + std::to_string(k) + " requested",
                count > 0 ? "0 to " + std::to_string(count - 1) : "none: the file has no complete frames");
  const std::string obj = "/frames/" + frame_name(k) + "/walls/" + mesh.name;
  Handle frames = open_group(file_, "frames", path_, "/frames");
  Handle g = open_group(frames.get(), frame_name(k), path_, "/frames/" + frame_name(k));
  Handle w = open_group(g.get(), "walls", path_, "/frames/" + frame_name(k) + "/walls");
  Handle gm = open_group(w.get(), mesh.name, path_, obj);
  hsize_t rows = mesh.vertices.size();
  return read_numeric<std::array<double, 3>, double, 3>(gm.get(), "vertices", &rows, true, path_, obj);
}

}  // namespace tumbler::io
