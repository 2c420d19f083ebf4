// The subcommands of the tumbler program.
#pragma once

#include <string>
#include <vector>

#include "apps/driver/run_driver.hpp"

namespace tumbler::app {

using driver::RunOptions;

struct CompareOptions {
  std::string run_a, run_b;
  std::string out;  // "" = run_b
  double sigmas = 3;
  double divergence_threshold = 1e-3;
  bool allow_different_scenes = false;
  int axial_bins = 100;
};

int cmd_info();
int cmd_run(const RunOptions& o);
// ranks: rank counts whose decomposition is printed (those below 2 are skipped).
int cmd_check(const std::string& scene, const std::string& backend, int sample_steps, const std::vector<int>& ranks = {2, 4});
int cmd_analyze(const std::string& dir, int axial_bins, bool plots, int stride,
                const std::vector<double>& snapshot_times = {});
int cmd_compare(const CompareOptions& o);

// Exit codes.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;      // bad input, I/O failure
inline constexpr int kExitUnstable = driver::kRunUnstable;  // the guard stopped an unstable run
inline constexpr int kExitDiffer = 4;     // tumbler compare: a statistical check disagrees
inline constexpr int kExitInterrupted = driver::kRunInterrupted;

}  // namespace tumbler::app
