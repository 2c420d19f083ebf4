// The steps of `tumbler compare` (analysis/compare_runs.hpp): what analysis/compare_runs.cpp
// measures of two runs (per-frame divergence early, time statistics late) and the writers of
// its reports in analysis/compare_reports.cpp (compare_frames.csv, compare.json, the table on
// stdout). Not part of the public analysis interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "analysis/compare_runs.hpp"
#include "analysis/frame_measures.hpp"
#include "io/trajectory_reader.hpp"

namespace tumbler::analysis::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A run directory and its frames by step.
struct Run {
  std::string dir;
  io::Trajectory traj;
  std::map<std::int64_t, std::int64_t> frame_of_step;  // step -> frame index
  std::map<std::int64_t, double> time_of_step;
};

// One common frame's per-particle differences (matched by persistent id), positions over the
// smallest bounding radius and velocities over the velocity scale.
struct Divergence {
  std::int64_t step = 0;
  double time = 0;
  std::size_t matched = 0, unmatched = 0;
  double max_pos = 0, rms_pos = 0, max_vel = 0, rms_vel = 0;
};

// Mean, standard deviation and effective sample size of one quantity in one run.
struct Stats {
  double mean = kNaN, std = kNaN, n_eff = 0;
  std::size_t n = 0;
};

// One quantity's time statistics in both runs and whether they agree.
struct Check {
  std::string name, unit, floor_what;
  Stats a, b;
  double difference = kNaN, tolerance = kNaN, floor = kNaN;
  std::string verdict;  // "agree", "DIFFER", "n/a"
};

// What compare_runs found, for the reports.
struct Comparison {
  std::vector<std::string> scene_differences;  // empty: the same scene
  std::vector<std::int64_t> steps;             // the common frames, by step
  double r_min = 0;                            // smallest bounding radius (m): the length scale
  double v_scale = 0;                          // the velocity scale (m/s)
  std::string v_scale_what;                    // how v_scale is set
  std::size_t late_begin = 0;                  // index into steps: the statistical window's first frame
  std::vector<Divergence> divergence;          // per common frame
  std::vector<FrameMeasures> per_a, per_b;     // per common frame
  std::vector<Check> checks;
  bool agree = true;
  // Indices into steps, -1 for none: the first frame above the divergence threshold, the first
  // decorrelated one (rms position difference >= 1 radius), the first with unmatched particles.
  std::ptrdiff_t first_div = -1, first_decor = -1, first_unmatched = -1;
};

// "%.10g", "nan" for NaN: the numbers of the CSV and of option messages.
std::string cnum(double v);

// ---- analysis/compare_reports.cpp

void write_frames_csv(const std::string& path, const Run& a, const Run& b, const Comparison& c);
void write_json(const std::string& path, const Run& a, const Run& b, const Comparison& c, const CompareOptions& opt);
void print_report(const Run& a, const Run& b, const Comparison& c, const CompareOptions& opt, const CompareResult& res);

}  // namespace tumbler::analysis::detail
