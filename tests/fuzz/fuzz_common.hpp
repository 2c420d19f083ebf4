// Shared by the fuzz targets: a per-process scratch file for the HDF5 readers (which take a
// path) and the checks that turn a silent problem into a crash libFuzzer reports.
#pragma once

#include <hdf5.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "core/error.hpp"

namespace tumbler::fuzz {

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// A file in a per-process directory under /dev/shm (RAM; $TMPDIR or /tmp when there is none),
// removed at exit.
class ScratchFile {
 public:
  explicit ScratchFile(const char* name) {
    const char* base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    std::string templ = std::string(base) + "/tumbler-fuzz-XXXXXX";
    if (!mkdtemp(templ.data())) fail("cannot create a scratch directory under " + std::string(base));
    dir_ = templ;
    path_ = dir_ + "/" + name;
  }
  ~ScratchFile() {
    std::remove(path_.c_str());
    rmdir(dir_.c_str());
  }
  const std::string& path() const { return path_; }
  void write(const std::uint8_t* data, std::size_t size) const {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f) fail("cannot write " + path_);
    if (size > 0 && std::fwrite(data, 1, size, f) != size) fail("short write to " + path_);
    std::fclose(f);
  }

 private:
  std::string dir_, path_;
};

// tests/fuzz/seeds/<target>: the base files the HDF5 targets edit (TUMBLER_FUZZ_SEEDS overrides
// the directory compiled in).
inline std::string seeds_dir(const char* target) {
  const char* env = getenv("TUMBLER_FUZZ_SEEDS");
  const std::string dir = std::string(env ? env : TUMBLER_FUZZ_SEEDS) + "/" + target;
  if (access(dir.c_str(), R_OK) != 0) fail("no seed directory " + dir);
  return dir;
}

// A reader must close every HDF5 object it opened, on success and on every error path.
inline void expect_no_open_hdf5_objects(const char* after) {
  const ssize_t n = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (n != 0) fail(std::to_string(n) + " HDF5 objects left open after " + after);
}

// A tumbler::Error for bad input must say something and name the file.
inline void expect_good_error(const Error& e, const std::string& file) {
  const std::string what = e.what();
  if (what.empty()) fail("tumbler::Error with an empty message");
  if (what.find(file) == std::string::npos) fail("tumbler::Error does not name the file " + file + ": " + what);
}

}  // namespace tumbler::fuzz
