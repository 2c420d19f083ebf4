// The steps of `tumbler analyze` (analysis/analyze.hpp). analysis/analyze.cpp settles the run
// (drum, gravity, species roles, the frames to analyse) and collects the per-frame measures
// into series; analysis/analyze_reports.cpp writes them: analysis.h5 with its cross-section
// snapshots, one CSV per measure, the plots. Not part of the public analysis interface.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/analyze.hpp"
#include "analysis/drum_frame.hpp"
#include "analysis/lacey_index.hpp"
#include "analysis/radial_concentration.hpp"
#include "analysis/results_file.hpp"
#include "analysis/species_roles.hpp"
#include "io/trajectory_reader.hpp"

namespace tumbler::analysis::detail {

// What analyze_run settles before it reads a frame.
struct RunSetup {
  std::filesystem::path traj_path;  // DIR/trajectory.h5
  std::filesystem::path out_dir;    // DIR/analysis
  DrumGeometry drum;                // validated
  std::string drum_source;          // "options", or where in the trajectory it was found
  Vec3d gravity{0, 0, -1};
  std::string gravity_source;
  std::vector<std::string> species_names;
  std::vector<double> volumes, masses;  // per species (m^3, kg)
  SpeciesRoles roles;
  double omega = 0;                     // the drum's angular velocity (rad/s), 0 without one in the trajectory
  double start = 0;                     // the time it starts turning (s)
  double shared_radius = 0;             // the disc both species can reach (shared_reach_radius), m
  std::vector<std::int64_t> frames;     // analysed, in order
  std::vector<std::int64_t> snapshots;  // sorted, unique; the frames with a cross-section snapshot
};

// The measures, one entry per analysed frame (F of them); "F x M" is row-major with M axial
// bins, S species, K concentration radii or B radial distribution rings per frame.
struct Series {
  std::vector<std::int64_t> index, step, particles;
  std::vector<double> time, drum_angle, revolutions;
  std::vector<double> axial_ratio, small_per_length;           // F, F x M
  std::vector<double> axial_floor_mean, axial_floor_lo, axial_floor_hi;  // the axial ratio's random-mixture floor
  std::vector<double> large_fraction, total_mass, large_mass;  // F x M
  std::vector<double> angle_all, angle_species;                // F, F x S
  std::vector<double> radial_index, filled_area, filled_cells, gamma;
  // The random-mixture floor of the index (its mean and 95% band over shuffled labels), and the
  // index and floor over the disc both species can reach.
  std::vector<double> floor_mean, floor_lo, floor_hi;
  std::vector<double> shared_index, shared_floor_mean, shared_floor_lo, shared_floor_hi;
  std::vector<double> conc_small, conc_large, conc_fraction;                     // F x K
  std::vector<double> dist_small, dist_large, dist_small_area, dist_large_area;  // F x B
  std::vector<double> lacey, lacey_sigma2, lacey_sigma0_2, lacey_sigmar_2, lacey_p, lacey_mean, lacey_cells;
};

struct Measures {
  Series series;
  std::vector<AnnulusConcentration> annuli;  // the concentration annuli, as measured in the first frame
  std::vector<double> dist_edges;            // the radial distribution's B + 1 ring edges (m)
  std::optional<LaceyOptions> lacey;         // the Lacey cells used: the options', or chosen in the first frame
};

// "000042": a frame's name in trajectory.h5 and in analysis.h5's /snapshots.
std::string frame_name(std::int64_t k);

// ---- analysis/analyze_reports.cpp

// /snapshots/<frame>: the particles' ellipses in the cross-section at the drum's middle and the
// mesh walls cut by it. `f` is frame k, read with orientations and semi-axes; rev its revolutions.
void write_snapshot(ResultsFile& h5, const io::Trajectory& traj, const DrumFrame& frame, const RunSetup& run,
                    const AnalyzeOptions& opt, std::int64_t k, const io::TrajectoryFrame& f, double rev);

// The rest of analysis.h5: the run's description and every measure's series.
void write_results(ResultsFile& h5, const RunSetup& run, const DrumFrame& frame, const Measures& m,
                   const AnalyzeOptions& opt);

// One CSV per measure in run.out_dir.
void write_csv_files(const RunSetup& run, const Measures& m, const AnalyzeOptions& opt);

// The PNGs from scripts/plot_analysis.py; a failure is only a warning (with opt.verbose).
void write_plots(const RunSetup& run, const AnalyzeOptions& opt);

}  // namespace tumbler::analysis::detail
