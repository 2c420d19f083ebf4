#include <filesystem>

#include "analysis/analyze.hpp"
#include "apps/commands.hpp"

namespace tumbler::app {

int cmd_analyze(const std::string& dir, int axial_bins, bool plots, int stride,
                const std::vector<double>& snapshot_times) {
  analysis::AnalyzeOptions o;
  o.snapshot_times = snapshot_times;
  o.axial_bins = axial_bins;
  o.plots = plots;
  o.frame_stride = stride;
  o.source_dir = TUMBLER_SOURCE_DIR;
  // An ensemble's output folder: every member, then the statistics across them.
  if (std::filesystem::exists(std::filesystem::path(dir) / "members.csv")) return analysis::analyze_ensemble(dir, o);
  return analysis::analyze_run(dir, o);
}

}  // namespace tumbler::app
