// Replays the fuzz corpus (tests/fuzz/corpus/<target>, found by scripts/fuzz) through the
// readers in the normal build: every input must either be read or give a tumbler::Error whose
// message names the file; any other exception (or a crash) is a regression. The HDF5 inputs
// are edit scripts applied to the real files in tests/fuzz/seeds/ (tests/fuzz/hdf5_edit.hpp);
// those seed files themselves must be read without error.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "fuzz/hdf5_edit.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "io/trajectory_reader.hpp"

namespace {

namespace fs = std::filesystem;
using tumbler::Error;

fs::path fuzz_dir() {
  const char* src = std::getenv("TUMBLER_SOURCE_DIR");
  const fs::path root = src ? fs::path(src) : fs::path(__FILE__).parent_path().parent_path().parent_path();
  return root / "tests" / "fuzz";
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs `read`; passes when it returns or throws a tumbler::Error naming `file`.
void expect_read_or_error(const std::function<void()>& read, const std::string& file, const std::string& input) {
  try {
    read();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_FALSE(what.empty()) << input << ": empty error message";
    EXPECT_NE(what.find(file), std::string::npos) << input << ": error does not name " << file << ": " << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << input << ": threw a non-tumbler exception: " << e.what();
  } catch (...) {
    ADD_FAILURE() << input << ": threw something that is not a std::exception";
  }
}

TEST(FuzzCorpus, SceneInputsParseOrThrowErrorNamingTheFile) {
  const auto files = files_in(fuzz_dir() / "corpus" / "scene");
  ASSERT_FALSE(files.empty()) << "no scene corpus in " << fuzz_dir();
  for (const auto& p : files) {
    const std::string name = "corpus/scene/" + p.filename().string();
    const std::string text = bytes_of(p);
    expect_read_or_error([&] { (void)tumbler::io::parse_scene(text, name); }, name, name);
  }
}

// Feeds every corpus input of an HDF5 target to `read` on the file it stands for.
void replay_hdf5(const std::string& target, const std::function<void(const std::string&)>& read) {
  const auto bases = tumbler::fuzz::load_bases((fuzz_dir() / "seeds" / target).string());
  ASSERT_FALSE(bases.empty()) << "no seed files in " << fuzz_dir() / "seeds" / target;
  const std::string path = ::testing::TempDir() + "tumbler_fuzz_corpus_" + target + ".h5";
  // The seeds themselves: real files, read without error.
  for (std::size_t i = 0; i < bases.size(); ++i) {
    const std::uint8_t pick = std::uint8_t(i);
    tumbler::fuzz::write_input_file(path, bases, &pick, 1);
    EXPECT_NO_THROW(read(path)) << "seed " << i << " of " << target;
  }
  const auto files = files_in(fuzz_dir() / "corpus" / target);
  ASSERT_FALSE(files.empty()) << "no " << target << " corpus in " << fuzz_dir();
  for (const auto& p : files) {
    const std::string bytes = bytes_of(p);
    tumbler::fuzz::write_input_file(path, bases, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const std::string input = "corpus/" + target + "/" + p.filename().string();
    expect_read_or_error([&] { read(path); }, path, input);
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0) << input << ": HDF5 objects left open";
  }
  std::remove(path.c_str());
}

TEST(FuzzCorpus, TrajectoryInputsReadOrThrowErrorNamingTheFile) {
  replay_hdf5("trajectory", [](const std::string& path) {
    const auto t = tumbler::io::open_trajectory(path);
    const std::int64_t count = t.frame_count();
    for (std::int64_t k = 0; k < std::min<std::int64_t>(count, 3); ++k) (void)t.read_frame(k);
  });
}

TEST(FuzzCorpus, CheckpointInputsReadOrThrowErrorNamingTheFile) {
  replay_hdf5("checkpoint", [](const std::string& path) { (void)tumbler::io::read_checkpoint(path); });
}

}  // namespace
