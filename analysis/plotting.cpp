#include "analysis/plotting.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <utility>
#include <vector>

namespace tumbler::analysis {

namespace fs = std::filesystem;

namespace {
// Runs argv[0] with argv, waits, returns its exit status (-1 when it could not start).
int run_process(const std::vector<std::string>& argv, bool quiet) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    setenv("MPLBACKEND", "Agg", 1);
    if (quiet) {
      // Discard the child's output: a failed import is reported by us, not by a traceback.
      FILE* devnull = std::fopen("/dev/null", "w");
      if (devnull) {
        dup2(fileno(devnull), 1);
        dup2(fileno(devnull), 2);
      }
    }
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string self_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}
}  // namespace

std::string locate_plot_script(const std::string& source_dir) { return locate_script("plot_analysis.py", source_dir); }

std::string locate_script(const std::string& name, const std::string& source_dir) {
  std::vector<fs::path> dirs;
  if (const char* e = std::getenv("TUMBLER_SCRIPTS_DIR")) dirs.emplace_back(e);
  const std::string self = self_dir();
  if (!self.empty()) dirs.push_back(fs::path(self) / ".." / ".." / "scripts");
  if (!source_dir.empty()) dirs.push_back(fs::path(source_dir) / "scripts");
  if (const char* e = std::getenv("TUMBLER_SOURCE_DIR")) dirs.push_back(fs::path(e) / "scripts");
  for (const auto& d : dirs) {
    std::error_code ec;
    const fs::path p = d / name;
    if (fs::is_regular_file(p, ec)) return fs::weakly_canonical(p, ec).string();
  }
  return {};
}

std::string missing_python_packages(const std::string& python) {
  std::error_code ec;
  if (!fs::exists(python, ec)) return python + " not found (apt-get install python3 python3-matplotlib python3-h5py)";
  if (run_process({python, "-c", "import numpy, matplotlib, h5py"}, true) == 0) return "";
  std::string missing;
  const std::pair<const char*, const char*> mods[] = {
      {"numpy", "python3-numpy"}, {"matplotlib", "python3-matplotlib"}, {"h5py", "python3-h5py"}};
  for (const auto& [mod, pkg] : mods)
    if (run_process({python, "-c", std::string("import ") + mod}, true) != 0)
      missing += (missing.empty() ? "" : " ") + std::string(pkg);
  return missing.empty() ? "" : python + " lacks Debian package(s): " + missing + " (apt-get install " + missing + ")";
}

PlotResult plot_analysis(const std::string& analysis_h5, const std::string& out_dir, const std::string& source_dir,
                         const std::string& python) {
  return run_plot_script("plot_analysis.py", {analysis_h5, "--out", out_dir}, source_dir, python);
}

PlotResult run_plot_script(const std::string& name, const std::vector<std::string>& args, const std::string& source_dir,
                           const std::string& python) {
  PlotResult r;
  const std::string script = locate_script(name, source_dir);
  if (script.empty()) {
    r.message = "scripts/" + name + " not found (set TUMBLER_SCRIPTS_DIR, or TUMBLER_SOURCE_DIR to the source checkout)";
    return r;
  }
  const std::string missing = missing_python_packages(python);
  if (!missing.empty()) {
    r.message = missing;
    return r;
  }
  std::vector<std::string> argv{python, script};
  argv.insert(argv.end(), args.begin(), args.end());
  const int rc = run_process(argv, false);
  r.ok = rc == 0;
  r.message = r.ok ? script : script + " exited with status " + std::to_string(rc);
  return r;
}

}  // namespace tumbler::analysis
