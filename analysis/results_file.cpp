#include "analysis/results_file.hpp"

#include <hdf5.h>

#include "core/error.hpp"

namespace tumbler::analysis {

namespace {
void check(herr_t rc, const std::string& path, const std::string& object, const std::string& what) {
  if (rc < 0) throw Error(path + ":" + object, what);
}

hid_t string_type() {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return t;
}

hid_t open_object(hid_t file, const std::string& object, const std::string& path) {
  const hid_t o = H5Oopen(file, object.c_str(), H5P_DEFAULT);
  if (o < 0) throw Error(path + ":" + object, "cannot open the object to attach an attribute");
  return o;
}

void write_attr(hid_t file, const std::string& path, const std::string& object, const std::string& name, hid_t mem,
                hid_t file_type, const void* data, hsize_t n, bool scalar) {
  const hid_t o = open_object(file, object, path);
  const hid_t s = scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate2(o, name.c_str(), file_type, s, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t rc = a < 0 ? -1 : H5Awrite(a, mem, data);
  if (a >= 0) H5Aclose(a);
  H5Sclose(s);
  H5Oclose(o);
  check(rc, path, object, "cannot write attribute " + name);
}
}  // namespace

ResultsFile::ResultsFile(const std::string& path) : path_(path) {
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw Error(path, "cannot create the HDF5 file", "a writable location");
}

ResultsFile::~ResultsFile() {
  if (file_ >= 0) H5Fclose(file_);
}

void ResultsFile::close() {
  if (file_ >= 0) check(H5Fclose(file_), path_, "/", "cannot close the file");
  file_ = -1;
}

void ResultsFile::group(const std::string& name) {
  const hid_t g = H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) throw Error(path_ + ":" + name, "cannot create group");
  H5Gclose(g);
}

void ResultsFile::write(const std::string& name, const std::vector<double>& data, std::size_t rows, std::size_t cols) {
  const hsize_t dims[2] = {rows, cols};
  if (data.size() != rows * (cols == 0 ? 1 : cols)) throw Error(path_ + ":" + name, "data size does not match shape");
  const hid_t s = H5Screate_simple(cols == 0 ? 1 : 2, dims, nullptr);
  const hid_t d = H5Dcreate2(file_, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t rc =
      d < 0 ? -1 : (data.empty() ? 0 : H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()));
  if (d >= 0) H5Dclose(d);
  H5Sclose(s);
  check(rc, path_, name, "cannot write dataset");
}

void ResultsFile::write(const std::string& name, const std::vector<std::int64_t>& data) {
  const hsize_t n = data.size();
  const hid_t s = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(file_, name.c_str(), H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t rc =
      d < 0 ? -1 : (data.empty() ? 0 : H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()));
  if (d >= 0) H5Dclose(d);
  H5Sclose(s);
  check(rc, path_, name, "cannot write dataset");
}

void ResultsFile::write(const std::string& name, const std::vector<std::string>& data) {
  const hsize_t n = data.size();
  std::vector<const char*> p(n);
  for (hsize_t i = 0; i < n; ++i) p[i] = data[i].c_str();
  const hid_t t = string_type();
  const hid_t s = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(file_, name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t rc = d < 0 ? -1 : (n == 0 ? 0 : H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()));
  if (d >= 0) H5Dclose(d);
  H5Sclose(s);
  H5Tclose(t);
  check(rc, path_, name, "cannot write dataset");
}

void ResultsFile::attribute(const std::string& object, const std::string& name, double value) {
  write_attr(file_, path_, object, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, &value, 1, true);
}
void ResultsFile::attribute(const std::string& object, const std::string& name, std::int64_t value) {
  write_attr(file_, path_, object, name, H5T_NATIVE_INT64, H5T_STD_I64LE, &value, 1, true);
}
void ResultsFile::attribute(const std::string& object, const std::string& name, const std::vector<double>& value) {
  write_attr(file_, path_, object, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, value.data(), value.size(), false);
}
void ResultsFile::attribute(const std::string& object, const std::string& name, const std::string& value) {
  const hid_t t = string_type();
  const char* p = value.c_str();
  try {
    write_attr(file_, path_, object, name, t, t, &p, 1, true);
  } catch (...) {
    H5Tclose(t);
    throw;
  }
  H5Tclose(t);
}

}  // namespace tumbler::analysis
