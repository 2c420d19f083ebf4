#include "analysis/compare_runs.hpp"
#include "apps/commands.hpp"

namespace tumbler::app {

int cmd_compare(const CompareOptions& o) {
  analysis::CompareOptions c;
  c.out_dir = o.out;
  c.sigmas = o.sigmas;
  c.divergence_threshold = o.divergence_threshold;
  c.allow_different_scenes = o.allow_different_scenes;
  c.axial_bins = o.axial_bins;
  return analysis::compare_runs(o.run_a, o.run_b, c).agree ? kExitOk : kExitDiffer;
}

}  // namespace tumbler::app
