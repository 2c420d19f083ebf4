// `tumbler analyze DIR`: every segregation measure of a run, as numbers and plots.
// Reads DIR/trajectory.h5; writes DIR/analysis/analysis.h5, one CSV per measure and, with
// plots on, PNGs from scripts/plot_analysis.py (docs/analysis.md lists every file).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "analysis/angle_of_repose.hpp"
#include "analysis/drum_frame.hpp"
#include "analysis/lacey_index.hpp"
#include "analysis/radial_concentration.hpp"
#include "analysis/radial_segregation.hpp"

namespace tumbler::analysis {

struct AnalyzeOptions {
  int axial_bins = 100;                            // axial ratio and space-time maps
  std::vector<double> radii_fractions{0.64, 1.0};  // r / R of the concentration annuli
  double annulus_width_fraction = 0.1;             // annulus width / R
  RadialOrigin radial_origin = RadialOrigin::DrumAxis;
  int radial_distribution_bins = 20;
  std::vector<double> snapshot_times;  // s, the nearest frame each; empty: first and last frame
  double snapshot_slab_width = 0;      // m around the drum's middle; 0: every particle
  int small_species = -1;              // -1: the species of smallest particle volume
  int large_species = -1;              // -1: the species of largest particle volume
  bool plots = true;
  std::optional<Vec3d> gravity;      // unset: [simulation] gravity of the stored scene, else (0, 0, -1)
  std::optional<DrumGeometry> drum;  // unset: the trajectory's /drum
  FreeSurfaceOptions free_surface;
  RadialSegregationOptions radial_segregation;
  int floor_draws = 200;  // shuffled-label mixtures per frame for the radial index's and axial ratio's floors (0: none)
  std::optional<LaceyOptions> lacey;  // unset: lacey_auto_cells from the first frame
  int frame_stride = 1;               // analyse every k-th frame (the last is always included)
  std::string source_dir;             // checkout holding scripts/plot_analysis.py (last place searched)
  std::string python = "/usr/bin/python3";
  bool verbose = true;  // a summary on stdout, warnings on stderr
};

// Returns 0 when the numbers are written (missing plots are only a warning on stderr).
// Throws tumbler::Error when the trajectory cannot be read or the outputs cannot be written.
int analyze_run(const std::string& run_dir, const AnalyzeOptions& options = {});

// Per frame, the measures an ensemble's statistics are made of (analysed frames in order).
struct RunSeries {
  std::vector<double> time, revolutions;
  std::vector<double> angle_all;     // dynamic angle of repose of the whole bed (deg)
  std::vector<double> radial_index;  // radial segregation index (thesis eq. 4.2)
  std::vector<double> radial_floor;  // its random-mixture floor (Monte Carlo mean)
  std::vector<double> radial_shared, radial_shared_floor;  // the index and floor over the disc both species reach
  std::vector<double> axial_ratio;   // axial segregation ratio (thesis eq. 4.1)
  std::vector<double> axial_floor;   // its random-mixture floor (Monte Carlo mean)
  std::vector<double> lacey;         // Lacey mixing index
};
// analyze_run, handing back the series too.
int analyze_run(const std::string& run_dir, const AnalyzeOptions& options, RunSeries* series);

// An ensemble's output folder (members.csv, member_NNN/, as `tumbler run` writes it): every
// member analysed as a run (DIR/member_NNN/analysis/, without per-member plots), then every
// measure across members into DIR/ensemble_analysis/ (docs/analysis.md): per member its mean
// over the second half of the run, per parameter set the mean and standard error over its
// replicas, per set the series' mean and standard error frame by frame, and plots.
int analyze_ensemble(const std::string& dir, const AnalyzeOptions& options = {});

}  // namespace tumbler::analysis
