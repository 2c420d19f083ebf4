// Structure-aware mutation of HDF5 files for the trajectory and checkpoint fuzz targets (and the
// corpus regression test, tests/io/test_fuzz_corpus.cpp, which replays the same inputs).
//
// Why not raw bytes: the readers are Tumbler code, the HDF5 container decoder is not. Raw-byte
// mutation of a .h5 file mostly exercises libhdf5's own parser, and the Debian libhdf5 1.10.8
// crashes on corrupt metadata within seconds (e.g. an overflowing memcpy in H5HG_read, see
// tests/fuzz/README.md), which no change in io/ can fix. Instead an input is an edit script:
//
//   byte 0      which base file (a real trajectory/checkpoint from `tumbler run`, seeds/<target>/)
//   then ops    each an opcode byte and its operands, applied through the HDF5 API to a copy of
//               the base: delete, retype, reshape, re-layout or overwrite any object or
//               attribute, copy groups (extra frames), replace objects by groups/links, ...
//
// so every file the reader sees is well-formed HDF5 that HDF5 itself wrote, but with any
// Tumbler-level content: missing or extra objects, wrong types, wrong shapes, huge declared
// sizes without storage (chunked, never written), dangling links, odd values. Inputs that run
// out of bytes stop; HDF5 calls that fail are skipped. Deterministic: the same input gives the
// same file.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

namespace tumbler::fuzz {

// Reads operands from the input; past the end every read gives 0 and done() is true.
class Bytes {
 public:
  Bytes(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  bool done() const { return i_ >= n_; }
  std::uint8_t u8() { return i_ < n_ ? p_[i_++] : 0; }
  std::uint16_t u16() { return std::uint16_t(u8() | (u8() << 8)); }
  std::uint64_t u64() {
    std::uint64_t x = 0;
    for (int k = 0; k < 8; ++k) x |= std::uint64_t(u8()) << (8 * k);
    return x;
  }
  // Fills n bytes (zeros once the input is used up).
  void fill(void* out, std::size_t n) {
    auto* o = static_cast<std::uint8_t*>(out);
    const std::size_t take = std::min(n, n_ - std::min(i_, n_));
    if (take) std::memcpy(o, p_ + i_, take);
    std::memset(o + take, 0, n - take);
    i_ += take;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, i_ = 0;
};

class H5Edit {
 public:
  static constexpr int kMaxOps = 16;
  static constexpr std::size_t kMaxWriteBytes = 1 << 16;  // data actually written per object

  // Applies the ops in `in` (after its first byte, which the caller used to pick the base) to
  // the HDF5 file at `path` (a copy of the base). Returns false when the file cannot be opened.
  static bool apply(const std::string& path, Bytes& in) {
    Quiet quiet;
    std::vector<std::string> attr_names;
    // One open/close per op: libhdf5 1.10.8's metadata cache can fail to close a file after
    // H5Ocopy and deletes in one session ("can't remove tag info from list"), which leaves the
    // file ID open for good (and crashes at library shutdown).
    for (int op = 0; op < kMaxOps && !in.done(); ++op) {
      const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      if (f < 0) return false;
      {
        H5Edit e(f, in);
        e.attr_names_.swap(attr_names);
        e.step();
        e.attr_names_.swap(attr_names);
      }
      const herr_t closed = H5Fclose(f);
#ifdef TUMBLER_FUZZ_TRACE
      std::fprintf(stderr, "op %d: H5Fclose %d\n", op, int(closed));
      if (closed < 0) H5Eprint2(H5E_DEFAULT, stderr);
#endif
      if (closed < 0) return false;
    }
    return true;
  }

 private:
  struct Quiet {
    H5E_auto2_t func = nullptr;
    void* data = nullptr;
    Quiet() {
      H5Eget_auto2(H5E_DEFAULT, &func, &data);
      H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    }
    ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func, data); }
  };
  struct Id {  // closes with H5Idec_ref-like semantics per kind
    hid_t id;
    herr_t (*close)(hid_t);
    Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
    Id(const Id&) = delete;
    Id& operator=(const Id&) = delete;
    ~Id() {
      if (id >= 0) close(id);
    }
    operator hid_t() const { return id; }
    bool ok() const { return id >= 0; }
  };
  struct Object {
    std::string path;  // "/frames/000000"
    bool group;
  };
  struct Attr {
    std::string object, name;
  };

  H5Edit(hid_t f, Bytes& in) : f_(f), in_(in) {}

  hid_t f_;
  Bytes& in_;
  std::vector<Object> objects_;  // every object reachable by hard links, "/" first
  std::vector<Attr> attrs_;
  std::vector<std::string> attr_names_;  // every attribute name seen (for "add an attribute")

  static herr_t visit_link(hid_t, const char* name, const H5L_info_t* info, void* data) {
    auto* self = static_cast<H5Edit*>(data);
    const std::string path = std::string("/") + name;
    if (info->type != H5L_TYPE_HARD) return 0;
    Id o(H5Oopen(self->f_, path.c_str(), H5P_DEFAULT), H5Oclose);
    if (!o.ok()) return 0;
    const H5I_type_t t = H5Iget_type(o);
    self->objects_.push_back({path, t == H5I_GROUP});
    return 0;
  }
  static herr_t visit_attr(hid_t, const char* name, const H5A_info_t*, void* data) {
    auto* v = static_cast<std::vector<std::string>*>(data);
    v->push_back(name);
    return 0;
  }

  void scan() {
    objects_.clear();
    attrs_.clear();
    objects_.push_back({"/", true});
    H5Lvisit(f_, H5_INDEX_NAME, H5_ITER_INC, visit_link, this);
    for (const auto& o : objects_) {
      Id h(H5Oopen(f_, o.path.c_str(), H5P_DEFAULT), H5Oclose);
      if (!h.ok()) continue;
      std::vector<std::string> names;
      hsize_t idx = 0;
      H5Aiterate2(h, H5_INDEX_NAME, H5_ITER_INC, &idx, visit_attr, &names);
      for (auto& n : names) {
        if (std::find(attr_names_.begin(), attr_names_.end(), n) == attr_names_.end()) attr_names_.push_back(n);
        attrs_.push_back({o.path, n});
      }
    }
  }

  static std::pair<std::string, std::string> split(const std::string& path) {
    const auto k = path.rfind('/');
    return {k == 0 ? "/" : path.substr(0, k), path.substr(k + 1)};
  }

  // ---- types, shapes, data ------------------------------------------------------------------

  Id make_type() {
    switch (in_.u8() % 14) {
      case 0: return {H5Tcopy(H5T_STD_I8LE), H5Tclose};
      case 1: return {H5Tcopy(H5T_STD_U8LE), H5Tclose};
      case 2: return {H5Tcopy(H5T_STD_I32LE), H5Tclose};
      case 3: return {H5Tcopy(H5T_STD_I32BE), H5Tclose};
      case 4: return {H5Tcopy(H5T_STD_I64LE), H5Tclose};
      case 5: return {H5Tcopy(H5T_STD_U64LE), H5Tclose};
      case 6: return {H5Tcopy(H5T_IEEE_F32LE), H5Tclose};
      case 7: return {H5Tcopy(H5T_IEEE_F64LE), H5Tclose};
      case 8: return {H5Tcopy(H5T_IEEE_F64BE), H5Tclose};
      case 9: {  // fixed-length string, any padding
        hid_t t = H5Tcopy(H5T_C_S1);
        H5Tset_size(t, 1 + in_.u8() % 64);
        H5Tset_strpad(t, H5T_str_t(in_.u8() % 3));
        return {t, H5Tclose};
      }
      case 10:
      case 11: {  // variable-length string, ASCII or UTF-8
        hid_t t = H5Tcopy(H5T_C_S1);
        H5Tset_size(t, H5T_VARIABLE);
        H5Tset_cset(t, in_.u8() % 2 ? H5T_CSET_UTF8 : H5T_CSET_ASCII);
        return {t, H5Tclose};
      }
      case 12: {  // compound {double, int32}
        hid_t t = H5Tcreate(H5T_COMPOUND, 12);
        H5Tinsert(t, "a", 0, H5T_IEEE_F64LE);
        H5Tinsert(t, "b", 8, H5T_STD_I32LE);
        return {t, H5Tclose};
      }
      default: {  // array of 3 doubles
        const hsize_t three = 3;
        return {H5Tarray_create2(H5T_IEEE_F64LE, 1, &three), H5Tclose};
      }
    }
  }

  // A dataspace; `big` allows dimensions far beyond what is written (chunked datasets only).
  Id make_space(bool big, std::vector<hsize_t>* dims_out, bool* unlimited) {
    const std::uint8_t r = in_.u8();
    if (r % 8 == 7) return {H5Screate(H5S_NULL), H5Sclose};
    const int rank = r % 8 == 6 ? 0 : (r % 8) % 3 + 1;  // scalar, or rank 1..3
    if (rank == 0) return {H5Screate(H5S_SCALAR), H5Sclose};
    std::vector<hsize_t> dims(rank), maxd(rank);
    *unlimited = big && (r & 0x80);
    for (int k = 0; k < rank; ++k) {
      const std::uint8_t b = in_.u8();
      dims[k] = (big && (b & 0x80)) ? hsize_t(1) << (16 + b % 47) : hsize_t(b % 20);
      maxd[k] = *unlimited ? H5S_UNLIMITED : dims[k];
    }
    *dims_out = dims;
    return {H5Screate_simple(rank, dims.data(), maxd.data()), H5Sclose};
  }

  static hsize_t elements(hid_t space) {
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    return n < 0 ? 0 : hsize_t(n);
  }

  // Writes data of `type` into an attribute (is_attr) or dataset, from the input bytes.
  void write_data(hid_t obj, hid_t type, hid_t space, bool is_attr) {
    const hsize_t n = elements(space);
    if (n == 0) return;
    if (H5Tis_variable_str(type) > 0) {
      if (n > 4096) return;
      std::vector<std::string> s(n);
      std::vector<const char*> p(n);
      for (hsize_t i = 0; i < n; ++i) {
        s[i].resize(in_.u8() % 24);
        in_.fill(s[i].data(), s[i].size());
        for (char& c : s[i])
          if (c == 0) c = ' ';
        p[i] = s[i].c_str();
      }
      if (is_attr)
        H5Awrite(obj, type, p.data());
      else
        H5Dwrite(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
      return;
    }
    const std::size_t size = H5Tget_size(type);
    if (size == 0 || n > kMaxWriteBytes / size) return;
    std::vector<std::uint8_t> buf(n * size);
    in_.fill(buf.data(), buf.size());
    if (is_attr)
      H5Awrite(obj, type, buf.data());
    else
      H5Dwrite(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  }

  // ---- ops --------------------------------------------------------------------------------

  const Object* pick_object(bool not_root) {
    if (objects_.size() <= (not_root ? 1u : 0u)) return nullptr;
    const std::size_t first = not_root ? 1 : 0;
    return &objects_[first + in_.u16() % (objects_.size() - first)];
  }
  const Attr* pick_attr() { return attrs_.empty() ? nullptr : &attrs_[in_.u16() % attrs_.size()]; }

  void create_attr(hid_t obj, const std::string& name) {
    Id t = make_type();
    std::vector<hsize_t> dims;
    bool unlimited = false;
    Id s = make_space(false, &dims, &unlimited);
    if (!t.ok() || !s.ok()) return;
    H5Adelete(obj, name.c_str());
    Id a(H5Acreate2(obj, name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (a.ok()) write_data(a, t, s, true);
  }

  void create_dataset(hid_t loc, const std::string& name) {
    Id t = make_type();
    const std::uint8_t layout = in_.u8() % 3;  // contiguous, chunked, compact
    std::vector<hsize_t> dims;
    bool unlimited = false;
    Id s = make_space(layout == 1, &dims, &unlimited);
    if (!t.ok() || !s.ok()) return;
    Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (layout == 1 && !dims.empty()) {
      std::vector<hsize_t> chunk(dims.size());
      for (std::size_t k = 0; k < dims.size(); ++k) chunk[k] = std::clamp<hsize_t>(dims[k], 1, 16);
      H5Pset_chunk(dcpl, int(chunk.size()), chunk.data());
    } else if (layout == 2) {
      H5Pset_layout(dcpl, H5D_COMPACT);
    }
    Id d(H5Dcreate2(loc, name.c_str(), t, s, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
    if (d.ok() && !(in_.u8() & 1)) write_data(d, t, s, false);  // else: never written (fill values)
  }

  void step() {
    scan();
    const std::uint8_t op = in_.u8() % 11;
    switch (op) {
      case 0: {  // delete an object
        if (const Object* o = pick_object(true)) H5Ldelete(f_, o->path.c_str(), H5P_DEFAULT);
        break;
      }
      case 1: {  // delete an attribute
        if (const Attr* a = pick_attr()) H5Adelete_by_name(f_, a->object.c_str(), a->name.c_str(), H5P_DEFAULT);
        break;
      }
      case 2: {  // replace an attribute: new type, shape and value
        if (const Attr* a = pick_attr()) {
          Id o(H5Oopen(f_, a->object.c_str(), H5P_DEFAULT), H5Oclose);
          if (o.ok()) create_attr(o, a->name);
        }
        break;
      }
      case 3:
      case 4: {  // replace an object by a dataset of any type, shape and layout
        if (const Object* o = pick_object(true)) {
          const auto [parent, name] = split(o->path);
          Id g(H5Gopen2(f_, parent.c_str(), H5P_DEFAULT), H5Gclose);
          if (g.ok() && H5Ldelete(g, name.c_str(), H5P_DEFAULT) >= 0) create_dataset(g, name);
        }
        break;
      }
      case 5: {  // a new value for an attribute, keeping its type and shape
        // Recreated rather than written in place: H5Awrite on an attribute added in an earlier
        // session overran HDF5's buffer for it (ASan, inside H5O__attr_write of libhdf5 1.10.8).
        if (const Attr* a = pick_attr()) {
          Id t(-1, H5Tclose), s(-1, H5Sclose);
          {
            Id at(H5Aopen_by_name(f_, a->object.c_str(), a->name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
            if (!at.ok()) break;
            t.id = H5Aget_type(at);
            s.id = H5Aget_space(at);
          }
          if (!t.ok() || !s.ok() || H5Adelete_by_name(f_, a->object.c_str(), a->name.c_str(), H5P_DEFAULT) < 0) break;
          Id at(H5Acreate_by_name(f_, a->object.c_str(), a->name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose);
          if (at.ok()) write_data(at, t, s, true);
        }
        break;
      }
      case 6: {  // overwrite a dataset's values, keeping its type and shape
        if (const Object* o = pick_object(true)) {
          if (o->group) break;
          Id d(H5Dopen2(f_, o->path.c_str(), H5P_DEFAULT), H5Dclose);
          if (!d.ok()) break;
          Id t(H5Dget_type(d), H5Tclose);
          Id s(H5Dget_space(d), H5Sclose);
          if (t.ok() && s.ok()) write_data(d, t, s, false);
        }
        break;
      }
      case 7: {  // copy an object to a sibling with a frame-like or arbitrary name
        if (const Object* o = pick_object(true)) {
          const auto [parent, name] = split(o->path);
          char buf[16];
          std::snprintf(buf, sizeof buf, "%06u", unsigned(in_.u16()) % 1000);
          const std::string to = (parent == "/" ? "" : parent) + "/" + buf;
          H5Ocopy(f_, o->path.c_str(), f_, to.c_str(), H5P_DEFAULT, H5P_DEFAULT);
        }
        break;
      }
      case 8: {  // replace an object by a link: soft to another object or dangling, or hard
        const Object* o = pick_object(true);
        const Object* target = pick_object(false);
        if (!o || !target) break;
        const std::string path = o->path, to = target->path;
        const std::uint8_t kind = in_.u8() % 3;
        if (H5Ldelete(f_, path.c_str(), H5P_DEFAULT) < 0) break;
        if (kind == 0)
          H5Lcreate_soft(to.c_str(), f_, path.c_str(), H5P_DEFAULT, H5P_DEFAULT);
        else if (kind == 1)
          H5Lcreate_soft("/no/such/object", f_, path.c_str(), H5P_DEFAULT, H5P_DEFAULT);
        else
          H5Lcreate_hard(f_, to.c_str(), f_, path.c_str(), H5P_DEFAULT, H5P_DEFAULT);
        break;
      }
      case 9: {  // add (or replace) an attribute with a known name on any object
        const Object* o = pick_object(false);
        if (!o || attr_names_.empty()) break;
        const std::string name = attr_names_[in_.u16() % attr_names_.size()];
        Id h(H5Oopen(f_, o->path.c_str(), H5P_DEFAULT), H5Oclose);
        if (h.ok()) create_attr(h, name);
        break;
      }
      default: {  // replace an object by an empty group
        if (const Object* o = pick_object(true)) {
          if (H5Ldelete(f_, o->path.c_str(), H5P_DEFAULT) >= 0) {
            Id g(H5Gcreate2(f_, o->path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
          }
        }
        break;
      }
    }
  }
};

// The base files of a target: every *.h5 in `dir`, sorted by name, as bytes.
inline std::vector<std::string> load_bases(const std::string& dir) {
  std::vector<std::string> names, out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".h5") names.push_back(e.path().string());
  std::sort(names.begin(), names.end());
  for (const auto& n : names) {
    std::ifstream in(n, std::ios::binary);
    out.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return out;
}

// Writes the file an input stands for to `path`: the base its first byte picks, edited by the
// rest. An empty input gives the first base unchanged.
inline void write_input_file(const std::string& path, const std::vector<std::string>& bases, const std::uint8_t* data,
                             std::size_t size) {
  if (bases.empty()) {
    std::fprintf(stderr, "no base .h5 files to edit\n");
    std::abort();
  }
  Bytes in(data, size);
  const std::string& base = bases[in.u8() % bases.size()];
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(base.data(), std::streamsize(base.size()));
  }
  if (!in.done()) H5Edit::apply(path, in);
}

}  // namespace tumbler::fuzz
