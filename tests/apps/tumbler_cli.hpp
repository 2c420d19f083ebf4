// End-to-end tests: run the real tumbler program (TUMBLER_EXE) and collect its exit code and
// output, and make a fresh scratch directory per test.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace tumbler::test {

struct Result { int rc; std::string out; };

// `tumbler ARGS` with OMP_NUM_THREADS=threads; stdout and stderr together.
inline Result run_tumbler(const std::string& args, int threads = 1) {
  const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " " + TUMBLER_EXE + " " + args + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), int(buf.size()), p)) r.out += buf.data();
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

// An empty directory under the system's temporary directory, unique to this process.
inline std::filesystem::path fresh_dir(const std::string& suite, const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("tumbler_" + suite + "_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace tumbler::test
