// Small RAII and read/write helpers over the HDF5 C API, shared by the trajectory writer and
// the checkpoint. Every failure becomes a tumbler::Error naming the file and the object.
// Host-only; not part of the public io interface.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"

namespace tumbler::io::h5 {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer c) : id_(id), close_(c) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      close_ = o.close_;
    }
    return *this;
  }
  ~Handle() { reset(); }
  // Closes now; returns the close status (negative on failure), 0 when nothing was open.
  herr_t reset() {
    herr_t rc = 0;
    if (id_ >= 0 && close_) rc = close_(id_);
    id_ = -1;
    return rc;
  }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Turns off HDF5's automatic error-stack printing while alive (errors become tumbler::Error).
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Context for messages: "<file>: <object>".
struct Where {
  std::string file;
  std::string at(const std::string& object) const { return object.empty() ? file : file + ": " + object; }
};

inline hid_t check(hid_t id, const Where& w, const std::string& object, const std::string& what) {
  if (id < 0) throw Error(w.at(object), what);
  return id;
}
inline void check_status(herr_t rc, const Where& w, const std::string& object, const std::string& what) {
  if (rc < 0) throw Error(w.at(object), what);
}

inline Handle dataspace(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return {H5Screate(H5S_SCALAR), H5Sclose};
  return {H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose};
}

// Variable-length string type. Written with HDF5's default (ASCII) character set, which plain
// C readers (H5Tcopy(H5T_C_S1) + H5T_VARIABLE) can read; the bytes are UTF-8. HDF5 does not
// convert between character sets, so readers here take the set from the file's type.
inline Handle string_type(H5T_cset_t cset = H5T_CSET_ASCII) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, cset);
  return {t, H5Tclose};
}

inline Handle create_group(hid_t loc, const std::string& name, const Where& w) {
  return {check(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), w, name, "cannot create group"),
          H5Gclose};
}
inline Handle open_group(hid_t loc, const std::string& name, const Where& w) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0) throw Error(w.at(name), "group is missing");
  return {check(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), w, name, "cannot open group"), H5Gclose};
}
inline bool exists(hid_t loc, const std::string& name) { return H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0; }

// ---- attributes -----------------------------------------------------------------------------

inline void write_attr_raw(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                           const std::vector<hsize_t>& dims, const Where& w) {
  Handle space = dataspace(dims);
  if (H5Aexists(obj, name.c_str()) > 0) {
    // Overwrite in place when the shape and type class match (never a moment without the
    // attribute: /frames count is rewritten after every frame).
    Handle a{H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose};
    Handle old_space{H5Aget_space(a), H5Sclose};
    Handle old_type{H5Aget_type(a), H5Tclose};
    if (a.valid() && H5Sextent_equal(old_space, space) > 0 && H5Tequal(old_type, file_type) > 0) {
      check_status(H5Awrite(a, mem_type, data), w, name, "cannot write attribute");
      return;
    }
    a.reset();
    H5Adelete(obj, name.c_str());
  }
  Handle a{check(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), w, name,
                 "cannot create attribute"),
           H5Aclose};
  check_status(H5Awrite(a, mem_type, data), w, name, "cannot write attribute");
}
inline void write_attr(hid_t obj, const std::string& name, double x, const Where& w) {
  write_attr_raw(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &x, {}, w);
}
inline void write_attr(hid_t obj, const std::string& name, std::int64_t x, const Where& w) {
  write_attr_raw(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &x, {}, w);
}
inline void write_attr(hid_t obj, const std::string& name, std::uint64_t x, const Where& w) {
  write_attr_raw(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &x, {}, w);
}
inline void write_attr(hid_t obj, const std::string& name, std::int32_t x, const Where& w) {
  write_attr_raw(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &x, {}, w);
}
inline void write_attr(hid_t obj, const std::string& name, const std::string& s, const Where& w) {
  Handle t = string_type();
  const char* p = s.c_str();
  write_attr_raw(obj, name, t, t, &p, {}, w);
}
inline void write_attr(hid_t obj, const std::string& name, const std::vector<double>& v, const Where& w) {
  write_attr_raw(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), {hsize_t(v.size())}, w);
}

inline Handle open_attr(hid_t obj, const std::string& name, const Where& w) {
  if (H5Aexists(obj, name.c_str()) <= 0) throw Error(w.at(name), "attribute is missing");
  return {check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), w, name, "cannot open attribute"), H5Aclose};
}
inline hssize_t attr_elements(hid_t a) {
  Handle s{H5Aget_space(a), H5Sclose};
  return H5Sget_simple_extent_npoints(s);
}
template <class T>
T read_attr_scalar(hid_t obj, const std::string& name, hid_t mem_type, const Where& w) {
  Handle a = open_attr(obj, name, w);
  if (attr_elements(a) != 1) throw Error(w.at(name), "attribute is not a scalar");
  Handle ft{H5Aget_type(a), H5Tclose};
  const H5T_class_t cls = H5Tget_class(ft), want = H5Tget_class(mem_type);
  if (cls != want) throw Error(w.at(name), "attribute has the wrong type");
  T x{};
  check_status(H5Aread(a, mem_type, &x), w, name, "cannot read attribute");
  return x;
}
inline double read_attr_double(hid_t obj, const std::string& name, const Where& w) {
  return read_attr_scalar<double>(obj, name, H5T_NATIVE_DOUBLE, w);
}
inline std::int64_t read_attr_int64(hid_t obj, const std::string& name, const Where& w) {
  return read_attr_scalar<std::int64_t>(obj, name, H5T_NATIVE_INT64, w);
}
inline std::uint64_t read_attr_uint64(hid_t obj, const std::string& name, const Where& w) {
  return read_attr_scalar<std::uint64_t>(obj, name, H5T_NATIVE_UINT64, w);
}
inline std::int32_t read_attr_int32(hid_t obj, const std::string& name, const Where& w) {
  return read_attr_scalar<std::int32_t>(obj, name, H5T_NATIVE_INT32, w);
}
inline std::string read_attr_string(hid_t obj, const std::string& name, const Where& w) {
  Handle a = open_attr(obj, name, w);
  Handle ft{H5Aget_type(a), H5Tclose};
  if (H5Tget_class(ft) != H5T_STRING || attr_elements(a) != 1) throw Error(w.at(name), "attribute is not a string");
  if (H5Tis_variable_str(ft) > 0) {
    Handle t = string_type(H5Tget_cset(ft));
    char* p = nullptr;
    check_status(H5Aread(a, t, &p), w, name, "cannot read attribute");
    std::string s = p ? p : "";
    if (p) H5free_memory(p);
    return s;
  }
  const std::size_t n = H5Tget_size(ft);
  std::string s(n, '\0');
  check_status(H5Aread(a, ft, s.data()), w, name, "cannot read attribute");
  s.resize(s.find('\0') == std::string::npos ? n : s.find('\0'));
  return s;
}

// ---- datasets -------------------------------------------------------------------------------

// Writes a contiguous dataset of shape `dims` (an empty one when any dimension is 0).
inline void write_dataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                          const std::vector<hsize_t>& dims, const Where& w) {
  Handle space = dataspace(dims);
  Handle d{check(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), w, name,
                 "cannot create dataset"),
           H5Dclose};
  hsize_t n = 1;
  for (hsize_t k : dims) n *= k;
  if (n > 0) check_status(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), w, name, "cannot write dataset");
}
inline void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v, const Where& w) {
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  Handle t = string_type();
  write_dataset(loc, name, t, t, p.data(), {hsize_t(v.size())}, w);
}

inline Handle open_dataset(hid_t loc, const std::string& name, const Where& w) {
  if (!exists(loc, name)) throw Error(w.at(name), "dataset is missing");
  return {check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), w, name, "cannot open dataset"), H5Dclose};
}
inline std::vector<hsize_t> dataset_dims(hid_t d) {
  Handle s{H5Dget_space(d), H5Sclose};
  const int rank = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  return dims;
}

// Reads a whole numeric dataset whose shape must be `dims` (a leading dimension of
// kAnyLength accepts any length, returned through `dims`). Returns the element count.
constexpr hsize_t kAnyLength = ~hsize_t(0);
template <class T>
std::vector<T> read_dataset(hid_t loc, const std::string& name, hid_t mem_type, std::vector<hsize_t>& dims,
                            const Where& w) {
  Handle d = open_dataset(loc, name, w);
  Handle ft{H5Dget_type(d), H5Tclose};
  if (H5Tget_class(ft) != H5Tget_class(mem_type)) throw Error(w.at(name), "dataset has the wrong type");
  const auto got = dataset_dims(d);
  bool ok = got.size() == dims.size();
  for (std::size_t k = 0; ok && k < dims.size(); ++k) ok = dims[k] == kAnyLength || dims[k] == got[k];
  if (!ok) {
    std::string g, e;
    for (auto x : got) g += (g.empty() ? "" : " x ") + std::to_string(x);
    for (auto x : dims) e += (e.empty() ? "" : " x ") + (x == kAnyLength ? std::string("n") : std::to_string(x));
    throw Error(w.at(name), "dataset has shape " + (g.empty() ? "scalar" : g) + ", expected " + e);
  }
  dims = got;
  // The declared shape must be backed by data in the file: a few bytes of header can declare
  // 2^40 elements (a chunked dataset never written), which must not become an allocation.
  hsize_t n = 1, need = 0;
  bool overflow = false;
  for (hsize_t k : got) overflow |= __builtin_mul_overflow(n, k, &n);
  overflow |= __builtin_mul_overflow(n, hsize_t(H5Tget_size(ft)), &need);
  if (overflow || H5Dget_storage_size(d) < need)
    throw Error(w.at(name), "dataset holds " + std::to_string(H5Dget_storage_size(d)) +
                                " bytes of data, fewer than its shape needs (truncated or corrupt)");
  std::vector<T> out(n);
  if (n > 0)
    check_status(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), w, name, "cannot read dataset");
  return out;
}

}  // namespace tumbler::io::h5
