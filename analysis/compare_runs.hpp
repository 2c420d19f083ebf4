// `tumbler compare RUN_A RUN_B`: how two runs of one scene differ (docs/output.md, "Comparing
// two runs"). Early frames: per-particle divergence (matched by persistent id) against the
// smallest particle radius and a velocity scale, which should be round-off that chaos then
// amplifies. Late frames: the time means of kinetic energy, angle of repose and the
// segregation measures, which should agree within their temporal fluctuation.
#pragma once

#include <string>

namespace tumbler::analysis {

struct CompareOptions {
  std::string out_dir;                // compare.json and compare_frames.csv go here; "" = RUN_B
  double sigmas = 3;                  // k: tolerance = k sqrt(s_A^2/n_A + s_B^2/n_B) + floor
  double divergence_threshold = 1e-3; // max position difference / smallest radius that marks divergence
  bool allow_different_scenes = false;  // compare the statistics of two different scenes
  int axial_bins = 100;               // of the axial segregation ratio (as tumbler analyze)
  bool verbose = true;                // the table on stdout
};

struct CompareResult {
  bool agree = true;  // every statistical check agreed (or had nothing to compare)
  std::string json_path, csv_path;
};

// Throws tumbler::Error when a directory holds no readable trajectory, when the runs are of
// different scenes (unless allowed), or when they share no frame (matched by step).
CompareResult compare_runs(const std::string& run_a, const std::string& run_b, const CompareOptions& options = {});

}  // namespace tumbler::analysis
