// `tumbler analyze`: settles the run (drum, gravity, species roles, the frames to analyse),
// collects every measure of every analysed frame into series, and hands them to the reports
// (analysis/analyze_reports.cpp).
#include "analysis/analyze.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "analysis/axial_segregation.hpp"
#include "analysis/detail/analyze_run.hpp"
#include "analysis/frame_measures.hpp"
#include "analysis/results_file.hpp"
#include "analysis/space_time_map.hpp"
#include "analysis/species_roles.hpp"
#include "core/error.hpp"
#include "io/trajectory_reader.hpp"

namespace tumbler::analysis {

namespace fs = std::filesystem;

namespace detail {

std::string frame_name(std::int64_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(k));
  return buf;
}

}  // namespace detail

namespace {

using detail::Measures;
using detail::RunSetup;
using detail::Series;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class T>
void append(std::vector<double>& dst, const std::vector<T>& src) {
  dst.insert(dst.end(), src.begin(), src.end());
}

void check_options(const AnalyzeOptions& opt) {
  if (opt.axial_bins < 1) throw Error("axial bins", "is " + std::to_string(opt.axial_bins), ">= 1");
  if (opt.frame_stride < 1) throw Error("frame stride", "is " + std::to_string(opt.frame_stride), ">= 1");
  if (opt.radial_distribution_bins < 1) throw Error("radial distribution bins", "must be >= 1");
}

// The drum: the options', else the trajectory's (/drum, or the cylinder holding a rotating mesh).
void choose_drum(RunSetup& run, const io::Trajectory& traj, const AnalyzeOptions& opt) {
  run.drum_source = "options";
  if (opt.drum) {
    run.drum = *opt.drum;
  } else if (traj.drum()) {
    const auto& d = *traj.drum();
    run.drum = DrumGeometry{d.center, d.axis, d.radius, d.length};
    run.drum_source = d.source;
  } else {
    throw Error(run.traj_path.string(), "has no drum (no /drum group and no rotating mesh wall under /walls)",
                "a trajectory of a scene with a [wall.drum] or a rotating [[wall.mesh]], or the drum geometry "
                "given in AnalyzeOptions::drum");
  }
  if (opt.verbose && run.drum_source != "/drum")
    fmt::print("tumbler analyze: drum from {}: radius {:.6g} m, length {:.6g} m (the cylinder holding the mesh)\n",
               run.drum_source, run.drum.radius, run.drum.length);
  run.drum = validated(run.drum);
  const auto& drum_info = traj.drum();
  run.omega = drum_info ? drum_info->angular_velocity : 0.0;
  run.start = drum_info ? drum_info->start_time : 0.0;
}

// Gravity: the options', else the stored scene's [simulation] gravity, else (0, 0, -1).
void choose_gravity(RunSetup& run, const io::Trajectory& traj, const AnalyzeOptions& opt) {
  run.gravity = {0, 0, -1};
  run.gravity_source = "default (0, 0, -1)";
  if (opt.gravity) {
    run.gravity = *opt.gravity;
    run.gravity_source = "options";
  } else if (auto g = gravity_from_scene(traj.metadata().scene)) {
    run.gravity = *g;
    run.gravity_source = "scene [simulation] gravity";
  }
}

void choose_species_roles(RunSetup& run, const io::Trajectory& traj, const AnalyzeOptions& opt) {
  const auto& species = traj.species();
  const int S = static_cast<int>(species.size());
  run.species_names.resize(S);
  run.volumes.resize(S);
  run.masses.resize(S);
  for (int s = 0; s < S; ++s) {
    run.species_names[s] = species[s].name;
    run.volumes[s] = species[s].volume();
    run.masses[s] = species[s].mass;
  }
  run.roles = species_roles(run.volumes, opt.small_species, opt.large_species);
  // The disc both species can reach: a centre comes no nearer the mantle than the smallest
  // semi-axis (a sphere's radius).
  if (run.roles.binary()) {
    auto closest = [&](int s) {
      const auto& a = species[std::size_t(s)].semi_axes;
      return std::min({a[0], a[1], a[2]});
    };
    run.shared_radius = shared_reach_radius(run.drum.radius, closest(run.roles.small), closest(run.roles.large));
  }
  if (opt.verbose && !run.roles.binary())
    fmt::print(stderr, "tumbler analyze: warning: fewer than two species; segregation measures are NaN\n");
}

// Frames analysed (every frame_stride-th and the last), and the snapshot frames (nearest time to
// each requested time; first and last when none is requested).
void choose_frames(RunSetup& run, const io::Trajectory& traj, const AnalyzeOptions& opt) {
  const std::int64_t count = traj.frame_count();
  if (count == 0) throw Error(run.traj_path.string(), "has no complete frames", "a trajectory with at least one frame");
  for (std::int64_t k = 0; k < count; k += opt.frame_stride) run.frames.push_back(k);
  if (run.frames.back() != count - 1) run.frames.push_back(count - 1);
  std::vector<std::int64_t>& snapshots = run.snapshots;
  if (opt.snapshot_times.empty()) {
    snapshots = {0, count - 1};
  } else {
    std::vector<double> times(count);
    for (std::int64_t k = 0; k < count; ++k) times[k] = traj.read_frame(k, 0).time;
    for (double t : opt.snapshot_times) {
      std::int64_t best = 0;
      for (std::int64_t k = 1; k < count; ++k)
        if (std::abs(times[k] - t) < std::abs(times[best] - t)) best = k;
      snapshots.push_back(best);
    }
  }
  std::sort(snapshots.begin(), snapshots.end());
  snapshots.erase(std::unique(snapshots.begin(), snapshots.end()), snapshots.end());
}

// Appends frame k's measures (every series of Series) to m.
void measure_one_frame(Measures& m, const RunSetup& run, const AnalyzeOptions& opt, std::int64_t k,
                       const io::TrajectoryFrame& f, double rev) {
  const auto& pos = f.position;
  const auto& sp = f.species;
  const DrumGeometry& drum = run.drum;
  const Vec3d& gravity = run.gravity;
  const bool binary = run.roles.binary();
  const int small = binary ? run.roles.small : -2, large = binary ? run.roles.large : -2;
  const int S = static_cast<int>(run.species_names.size());
  std::vector<double> pm(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i) pm[i] = run.masses[sp[i]];
  Series& ser = m.series;
  ser.index.push_back(k);
  ser.step.push_back(f.step);
  ser.particles.push_back(static_cast<std::int64_t>(pos.size()));
  ser.time.push_back(f.time);
  ser.drum_angle.push_back(f.drum_angle);
  ser.revolutions.push_back(rev);

  const AxialSegregation ax = axial_segregation(pos, sp, small, drum, opt.axial_bins);
  ser.axial_ratio.push_back(binary ? ax.ratio : kNaN);
  const SegregationFloor axf = binary && opt.floor_draws > 0
                                   ? axial_segregation_floor(pos, sp, small, large, run.volumes, drum, opt.axial_bins, opt.floor_draws, std::uint64_t(k) + 1)
                                   : SegregationFloor{kNaN, kNaN, kNaN, 0};
  ser.axial_floor_mean.push_back(axf.mean);
  ser.axial_floor_lo.push_back(axf.lo);
  ser.axial_floor_hi.push_back(axf.hi);
  append(ser.small_per_length, ax.small_per_length);
  const AxialMassProfile mp = axial_mass_profile(pos, sp, pm, large, drum, opt.axial_bins);
  append(ser.large_fraction, mp.large_mass_fraction);
  append(ser.total_mass, mp.total_mass);
  append(ser.large_mass, mp.large_mass);

  ser.angle_all.push_back(free_surface_angle(pos, sp, -1, drum, gravity, opt.free_surface).angle_deg);
  for (int s = 0; s < S; ++s)
    ser.angle_species.push_back(free_surface_angle(pos, sp, s, drum, gravity, opt.free_surface).angle_deg);

  const RadialSegregation rs = radial_segregation_index(pos, sp, small, large, drum, gravity, opt.radial_segregation);
  ser.radial_index.push_back(rs.index);
  ser.filled_area.push_back(rs.filled_area);
  ser.filled_cells.push_back(rs.filled_cells);
  ser.gamma.push_back(rs.gamma);
  // The floor at this frame's own cell counts, and the index and floor over the shared disc
  // (draws seeded by the frame, so a rerun gives the same numbers).
  RadialSegregationOptions shared = opt.radial_segregation;
  shared.disc_radius = run.shared_radius;
  const bool floors = binary && opt.floor_draws > 0;
  const SegregationFloor fl = floors ? radial_segregation_floor(pos, sp, small, large, drum, gravity, opt.radial_segregation, opt.floor_draws,
                                                                std::uint64_t(k) + 1, run.volumes)
                                     : SegregationFloor{kNaN, kNaN, kNaN, 0};
  ser.floor_mean.push_back(fl.mean);
  ser.floor_lo.push_back(fl.lo);
  ser.floor_hi.push_back(fl.hi);
  const bool has_shared = binary && run.shared_radius > 0;
  ser.shared_index.push_back(has_shared ? radial_segregation_index(pos, sp, small, large, drum, gravity, shared).index : kNaN);
  const SegregationFloor sf = floors && has_shared
                                  ? radial_segregation_floor(pos, sp, small, large, drum, gravity, shared, opt.floor_draws, std::uint64_t(k) + 1,
                                                             run.volumes)
                                  : SegregationFloor{kNaN, kNaN, kNaN, 0};
  ser.shared_floor_mean.push_back(sf.mean);
  ser.shared_floor_lo.push_back(sf.lo);
  ser.shared_floor_hi.push_back(sf.hi);

  RadialConcentrationOptions co;
  co.annulus_width_fraction = opt.annulus_width_fraction;
  co.origin = opt.radial_origin;
  const auto ann = concentration_at_radii(pos, sp, small, large, drum, gravity, opt.radii_fractions, co);
  if (m.annuli.empty()) m.annuli = ann;
  for (const auto& a : ann) {
    ser.conc_small.push_back(binary ? a.small_per_area : kNaN);
    ser.conc_large.push_back(binary ? a.large_per_area : kNaN);
    ser.conc_fraction.push_back(binary ? a.small_fraction : kNaN);
  }
  const RadialDistribution rd =
      radial_distribution(pos, sp, small, large, drum, gravity, opt.radial_distribution_bins, opt.radial_origin);
  m.dist_edges = rd.edges;
  append(ser.dist_small, rd.small_count);
  append(ser.dist_large, rd.large_count);
  append(ser.dist_small_area, rd.small_per_area);
  append(ser.dist_large_area, rd.large_per_area);

  if (!m.lacey) m.lacey = lacey_cells_for_bed(pos, sp, run.volumes, small, large, drum, gravity);
  const LaceyIndex li = lacey_index(pos, sp, small, large, drum, gravity, *m.lacey);
  ser.lacey.push_back(li.index);
  ser.lacey_sigma2.push_back(li.sigma2);
  ser.lacey_sigma0_2.push_back(li.sigma0_2);
  ser.lacey_sigmar_2.push_back(li.sigmar_2);
  ser.lacey_p.push_back(li.p);
  ser.lacey_mean.push_back(li.mean_per_cell);
  ser.lacey_cells.push_back(li.cells);
}

// Reads every analysed frame, measures it, and writes the snapshot frames to h5 as it goes.
Measures measure_frames(const io::Trajectory& traj, const DrumFrame& frame, const RunSetup& run,
                        const AnalyzeOptions& opt, ResultsFile& h5) {
  Measures m;
  m.lacey = opt.lacey;
  for (std::int64_t k : run.frames) {
    const bool snap = std::binary_search(run.snapshots.begin(), run.snapshots.end(), k);
    const unsigned fields = io::kSpecies | io::kPosition | (snap ? io::kOrientation | io::kSemiAxes : 0u);
    const io::TrajectoryFrame f = traj.read_frame(k, fields);
    if (f.position.size() != f.species.size())
      throw Error(run.traj_path.string() + ":/frames/" + detail::frame_name(k),
                  "position and species differ in length");
    const double rev = run.omega != 0 ? std::max(0.0, f.time - run.start) * std::abs(run.omega) / (2 * M_PI)
                                      : std::abs(f.drum_angle) / (2 * M_PI);
    measure_one_frame(m, run, opt, k, f, rev);
    if (snap) detail::write_snapshot(h5, traj, frame, run, opt, k, f, rev);
  }
  return m;
}

}  // namespace

int analyze_run(const std::string& run_dir, const AnalyzeOptions& opt) { return analyze_run(run_dir, opt, nullptr); }

int analyze_run(const std::string& run_dir, const AnalyzeOptions& opt, RunSeries* series) {
  const fs::path dir(run_dir);
  RunSetup run;
  run.traj_path = dir / "trajectory.h5";
  io::Trajectory traj = io::open_trajectory(run.traj_path.string());
  check_options(opt);
  choose_drum(run, traj, opt);
  choose_gravity(run, traj, opt);
  const DrumFrame frame(run.drum, run.gravity);  // validates gravity against the axis
  choose_species_roles(run, traj, opt);
  choose_frames(run, traj, opt);

  run.out_dir = dir / "analysis";
  std::error_code ec;
  fs::create_directories(run.out_dir, ec);
  if (ec) throw Error(run.out_dir.string(), "cannot create the directory: " + ec.message());
  ResultsFile h5((run.out_dir / "analysis.h5").string());
  h5.group("/snapshots");
  const Measures m = measure_frames(traj, frame, run, opt, h5);
  detail::write_results(h5, run, frame, m, opt);
  h5.close();
  detail::write_csv_files(run, m, opt);
  if (opt.verbose)
    fmt::print("tumbler analyze: {} frames of {} -> {}\n", m.series.index.size(), run.traj_path.string(),
               run.out_dir.string());
  if (opt.plots) detail::write_plots(run, opt);
  if (series) {
    const auto& ser = m.series;
    series->time = ser.time;
    series->revolutions = ser.revolutions;
    series->angle_all = ser.angle_all;
    series->radial_index = ser.radial_index;
    series->radial_floor = ser.floor_mean;
    series->radial_shared = ser.shared_index;
    series->radial_shared_floor = ser.shared_floor_mean;
    series->axial_ratio = ser.axial_ratio;
    series->axial_floor = ser.axial_floor_mean;
    series->lacey = ser.lacey;
  }
  return 0;
}

}  // namespace tumbler::analysis
