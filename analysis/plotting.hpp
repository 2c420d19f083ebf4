// Runs scripts/plot_analysis.py on an analysis.h5 with a Python that has matplotlib and h5py
// (Debian's /usr/bin/python3 with python3-matplotlib and python3-h5py).
#pragma once

#include <string>
#include <vector>

namespace tumbler::analysis {

struct PlotResult {
  bool ok = false;
  std::string message;  // what went wrong (a missing package names its Debian package), or the script used
};

// The script, searched in order: $TUMBLER_SCRIPTS_DIR, <this executable's dir>/../../scripts,
// <source_dir>/scripts, $TUMBLER_SOURCE_DIR/scripts. Empty when none holds plot_analysis.py.
std::string locate_plot_script(const std::string& source_dir);
// The same search for any script of scripts/.
std::string locate_script(const std::string& name, const std::string& source_dir);

// Empty when python imports numpy, matplotlib and h5py; otherwise which Debian packages to install.
std::string missing_python_packages(const std::string& python);

// python script analysis_h5 --out out_dir, with MPLBACKEND=Agg. Never throws for a missing
// Python or package: it says so in the result.
PlotResult plot_analysis(const std::string& analysis_h5, const std::string& out_dir, const std::string& source_dir,
                         const std::string& python = "/usr/bin/python3");
// python scripts/NAME ARGS..., the same way.
PlotResult run_plot_script(const std::string& name, const std::vector<std::string>& args, const std::string& source_dir,
                           const std::string& python = "/usr/bin/python3");

}  // namespace tumbler::analysis
