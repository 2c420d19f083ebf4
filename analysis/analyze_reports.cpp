// The reports of `tumbler analyze` (analysis/detail/analyze_run.hpp): analysis.h5 (the run's
// description, every measure's series, the cross-section snapshots), one CSV per measure, and
// the plots. docs/analysis.md lists every file.
#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "analysis/axial_segregation.hpp"
#include "analysis/cross_section_snapshot.hpp"
#include "analysis/detail/analyze_run.hpp"
#include "analysis/plotting.hpp"
#include "core/error.hpp"

namespace tumbler::analysis::detail {

namespace fs = std::filesystem;

namespace {

// ---- analysis.h5

// Mesh walls cut by the plane axial = `mid`, as segments x0 y0 x1 y1 in the cross-section.
std::vector<double> mesh_wall_segments(const io::Trajectory& traj, const DrumFrame& frame, std::int64_t k, double mid) {
  std::vector<double> seg;
  for (std::size_t m = 0; m < traj.meshes().size(); ++m) {
    const auto verts = traj.mesh_vertices(m, k);
    std::vector<DrumCoordinates> c(verts.size());
    for (std::size_t v = 0; v < verts.size(); ++v) c[v] = frame.coordinates(verts[v]);
    for (const auto& t : traj.meshes()[m].triangles) {
      double pts[4];
      int found = 0;
      for (int e = 0; e < 3 && found < 2; ++e) {
        const DrumCoordinates& a = c[t[e]];
        const DrumCoordinates& b = c[t[(e + 1) % 3]];
        const double sa = a.axial - mid, sb = b.axial - mid;
        if ((sa < 0) == (sb < 0)) continue;  // this edge does not cross the plane
        const double u = sa / (sa - sb);
        pts[2 * found] = a.x + u * (b.x - a.x);
        pts[2 * found + 1] = a.y + u * (b.y - a.y);
        ++found;
      }
      if (found == 2) seg.insert(seg.end(), pts, pts + 4);
    }
  }
  return seg;
}

// Root attributes, /drum, /species and /frames.
void write_run_description(ResultsFile& h5, const RunSetup& run, const DrumFrame& frame, const Series& ser,
                           const AnalyzeOptions& opt) {
  const DrumGeometry& drum = run.drum;
  h5.attribute("/", "trajectory", fs::absolute(run.traj_path).string());
  h5.attribute("/", "small_species", std::int64_t(run.roles.small));
  h5.attribute("/", "large_species", std::int64_t(run.roles.large));
  h5.attribute("/", "gravity", std::vector<double>(run.gravity.begin(), run.gravity.end()));
  h5.attribute("/", "gravity_source", run.gravity_source);
  h5.attribute("/", "drum_source", run.drum_source);
  h5.attribute("/", "e_x", std::vector<double>(frame.e_x().begin(), frame.e_x().end()));
  h5.attribute("/", "e_up", std::vector<double>(frame.e_up().begin(), frame.e_up().end()));
  h5.attribute("/", "snapshot_slab_width", opt.snapshot_slab_width);
  h5.group("/drum");
  h5.attribute("/drum", "center", std::vector<double>(drum.center.begin(), drum.center.end()));
  h5.attribute("/drum", "axis", std::vector<double>(drum.axis.begin(), drum.axis.end()));
  h5.attribute("/drum", "radius", drum.radius);
  h5.attribute("/drum", "length", drum.length);
  h5.attribute("/drum", "angular_velocity", run.omega);
  h5.group("/species");
  h5.write("/species/name", run.species_names);
  h5.write("/species/volume", run.volumes);
  h5.write("/species/mass", run.masses);
  h5.group("/frames");
  h5.write("/frames/index", ser.index);
  h5.write("/frames/step", ser.step);
  h5.write("/frames/particles", ser.particles);
  h5.write("/frames/time", ser.time);
  h5.write("/frames/drum_angle", ser.drum_angle);
  h5.write("/frames/revolutions", ser.revolutions);
}

// Every measure's series, one group per measure.
void write_measure_series(ResultsFile& h5, const RunSetup& run, const Measures& m, const AnalyzeOptions& opt) {
  const Series& ser = m.series;
  const std::size_t F = ser.index.size();
  const int M = opt.axial_bins, K = static_cast<int>(opt.radii_fractions.size()), B = opt.radial_distribution_bins;
  const int S = static_cast<int>(run.species_names.size());
  const std::vector<double> centers = axial_bin_centers(run.drum, M);
  h5.group("/axial_segregation");
  h5.write("/axial_segregation/ratio", ser.axial_ratio);
  h5.write("/axial_segregation/floor_mean", ser.axial_floor_mean);
  h5.write("/axial_segregation/floor_lo95", ser.axial_floor_lo);
  h5.write("/axial_segregation/floor_hi95", ser.axial_floor_hi);
  h5.write("/axial_segregation/small_per_length", ser.small_per_length, F, M);
  h5.write("/axial_segregation/bin_centers", centers);
  h5.group("/space_time");
  h5.write("/space_time/large_mass_fraction", ser.large_fraction, F, M);
  h5.write("/space_time/total_mass", ser.total_mass, F, M);
  h5.write("/space_time/large_mass", ser.large_mass, F, M);
  h5.write("/space_time/bin_centers", centers);
  h5.group("/angle_of_repose");
  h5.write("/angle_of_repose/all_deg", ser.angle_all);
  h5.write("/angle_of_repose/species_deg", ser.angle_species, F, S);
  h5.group("/radial_segregation");
  h5.write("/radial_segregation/index", ser.radial_index);
  h5.write("/radial_segregation/filled_area", ser.filled_area);
  h5.write("/radial_segregation/filled_cells", ser.filled_cells);
  h5.write("/radial_segregation/gamma", ser.gamma);
  h5.write("/radial_segregation/floor_mean", ser.floor_mean);
  h5.write("/radial_segregation/floor_lo95", ser.floor_lo);
  h5.write("/radial_segregation/floor_hi95", ser.floor_hi);
  h5.write("/radial_segregation/shared_index", ser.shared_index);
  h5.write("/radial_segregation/shared_floor_mean", ser.shared_floor_mean);
  h5.write("/radial_segregation/shared_floor_lo95", ser.shared_floor_lo);
  h5.write("/radial_segregation/shared_floor_hi95", ser.shared_floor_hi);
  h5.attribute("/radial_segregation", "floor_draws", std::int64_t(opt.floor_draws));
  h5.attribute("/radial_segregation", "radial_bins", std::int64_t(opt.radial_segregation.radial_bins));
  h5.attribute("/radial_segregation", "angular_bins", std::int64_t(opt.radial_segregation.angular_bins));
  h5.group("/concentration");
  std::vector<double> r_in, r_out;
  for (const auto& a : m.annuli) {
    r_in.push_back(a.r_inner);
    r_out.push_back(a.r_outer);
  }
  h5.write("/concentration/radii_fraction", opt.radii_fractions);
  h5.write("/concentration/r_inner", r_in);
  h5.write("/concentration/r_outer", r_out);
  h5.write("/concentration/small_per_area", ser.conc_small, F, K);
  h5.write("/concentration/large_per_area", ser.conc_large, F, K);
  h5.write("/concentration/small_fraction", ser.conc_fraction, F, K);
  h5.attribute("/concentration", "origin", opt.radial_origin == RadialOrigin::DrumAxis ? "drum_axis" : "bed_centre");
  h5.group("/radial_distribution");
  h5.write("/radial_distribution/edges", m.dist_edges);
  h5.write("/radial_distribution/small_count", ser.dist_small, F, B);
  h5.write("/radial_distribution/large_count", ser.dist_large, F, B);
  h5.write("/radial_distribution/small_per_area", ser.dist_small_area, F, B);
  h5.write("/radial_distribution/large_per_area", ser.dist_large_area, F, B);
  h5.group("/lacey");
  h5.write("/lacey/index", ser.lacey);
  h5.write("/lacey/sigma2", ser.lacey_sigma2);
  h5.write("/lacey/sigma0_2", ser.lacey_sigma0_2);
  h5.write("/lacey/sigmar_2", ser.lacey_sigmar_2);
  h5.write("/lacey/p_small", ser.lacey_p);
  h5.write("/lacey/mean_per_cell", ser.lacey_mean);
  h5.write("/lacey/cells", ser.lacey_cells);
  h5.attribute("/lacey", "axial_cells", std::int64_t(m.lacey->axial_cells));
  h5.attribute("/lacey", "cross_cells", std::int64_t(m.lacey->cross_cells));
  h5.attribute("/lacey", "min_particles", std::int64_t(m.lacey->min_particles));
}

// ---- CSV files

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// One CSV: '#' comment lines, a header line, then rows.
class Csv {
 public:
  Csv(const fs::path& path, const std::vector<std::string>& comments, const std::vector<std::string>& header)
      : path_(path.string()), out_(path) {
    if (!out_) throw Error(path_, "cannot create the CSV file", "a writable location");
    for (const auto& c : comments) out_ << "# " << c << '\n';
    row(header);
  }
  void row(const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) out_ << (i ? "," : "") << cells[i];
    out_ << '\n';
  }
  void close() {
    out_.close();
    if (!out_) throw Error(path_, "could not be written completely");
  }

 private:
  std::string path_;
  std::ofstream out_;
};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// What every per-frame CSV shares: where it goes, the species roles line, and the leading
// columns of each row (frame, time, revolutions).
struct CsvFrames {
  const fs::path& out_dir;
  const Series& ser;
  std::string roles_line;

  std::size_t frames() const { return ser.index.size(); }
  static std::vector<std::string> lead_header() { return {"frame", "time_s", "revolutions"}; }
  std::vector<std::string> lead(std::size_t i) const {
    return {std::to_string(ser.index[i]), num(ser.time[i]), num(ser.revolutions[i])};
  }
};

void write_axial_csv(const CsvFrames& cf, int M, int draws) {
  Csv c(cf.out_dir / "axial_segregation.csv",
        {"axial segregation ratio, thesis eq. 4.1: (1/M) sum_k |n_k M / N_s - 1| over M axial bins", cf.roles_line,
         "axial bins: " + std::to_string(M),
         fmt::format("floor: the ratio of {} random mixtures of the frame's particles (the small and large particles in a random "
                     "order, laid into the axial bins by the solid volume each holds in the frame): mean and central 95%",
                     draws)},
        with(CsvFrames::lead_header(), {"axial_segregation_ratio", "floor_mean", "floor_lo95", "floor_hi95"}));
  const Series& ser = cf.ser;
  for (std::size_t i = 0; i < cf.frames(); ++i)
    c.row(with(cf.lead(i), {num(ser.axial_ratio[i]), num(ser.axial_floor_mean[i]), num(ser.axial_floor_lo[i]), num(ser.axial_floor_hi[i])}));
  c.close();
}

// The space-time maps: one row per frame, one column per axial bin.
void write_space_time_csvs(const CsvFrames& cf, const DrumGeometry& drum, int M) {
  const std::vector<double> centers = axial_bin_centers(drum, M);
  std::vector<std::string> bin_cols, centers_s;
  for (int b = 0; b < M; ++b) {
    bin_cols.push_back(fmt::format("bin_{:03d}", b));
    centers_s.push_back(num(centers[b]));
  }
  std::string centers_line = "axial bin centres (m from the end plate at axial 0):";
  for (const auto& s : centers_s) centers_line += " " + s;
  auto map_csv = [&](const char* file, const char* what, const std::vector<double>& data) {
    Csv c(cf.out_dir / file, {what, cf.roles_line, centers_line}, with(CsvFrames::lead_header(), bin_cols));
    for (std::size_t i = 0; i < cf.frames(); ++i) {
      std::vector<std::string> row = cf.lead(i);
      for (int b = 0; b < M; ++b) row.push_back(num(data[i * M + b]));
      c.row(row);
    }
    c.close();
  };
  map_csv("space_time_large_mass_fraction.csv",
          "space-time map (thesis fig. 4.4): mass fraction of large particles per axial bin (nan: empty bin)",
          cf.ser.large_fraction);
  map_csv("space_time_total_mass.csv", "space-time map (thesis fig. 4.5): total mass per axial bin (kg)",
          cf.ser.total_mass);
}

void write_angle_csv(const CsvFrames& cf, const std::vector<std::string>& species_names, const AnalyzeOptions& opt) {
  const int S = static_cast<int>(species_names.size());
  std::vector<std::string> h{"angle_all_deg"};
  for (int s = 0; s < S; ++s) h.push_back("angle_" + species_names[s] + "_deg");
  Csv c(cf.out_dir / "angle_of_repose.csv",
        {"dynamic angle of repose of the free surface (degrees; positive: rising towards +e_x, the side the "
         "wall lifts for positive angular velocity); nan: too few surface bins",
         fmt::format("fit: central {} of the bed width, bins {} R wide, surface = mean of the {} highest centres",
                     opt.free_surface.fit_fraction, opt.free_surface.bin_width_fraction, opt.free_surface.top_count)},
        with(CsvFrames::lead_header(), h));
  for (std::size_t i = 0; i < cf.frames(); ++i) {
    std::vector<std::string> row = with(cf.lead(i), {num(cf.ser.angle_all[i])});
    for (int s = 0; s < S; ++s) row.push_back(num(cf.ser.angle_species[i * S + s]));
    c.row(row);
  }
  c.close();
}

void write_radial_segregation_csv(const CsvFrames& cf, const AnalyzeOptions& opt) {
  const Series& ser = cf.ser;
  Csv c(cf.out_dir / "radial_segregation.csv",
        {"radial segregation index, thesis eq. 4.2: mean over filled equal-area polar cells of "
         "|n_s - gamma n_l| / (n_s + gamma n_l), gamma = N_small / N_large",
         cf.roles_line,
         fmt::format("cells: {} rings x {} sectors; filled_area = area of cells holding a small or large particle",
                     opt.radial_segregation.radial_bins, opt.radial_segregation.angular_bins),
         fmt::format("floor: the index of {} random mixtures of the frame's particles (the small and large particles in a random "
                     "order, laid into the cells by the solid volume each holds in the frame): mean and central 95%; shared: the index and its floor over the disc both species' centres can "
                     "reach (R minus the larger smallest semi-axis), its equal-area rings ending there",
                     opt.floor_draws)},
        with(CsvFrames::lead_header(), {"radial_segregation_index", "filled_area_m2", "filled_cells", "gamma", "floor_mean", "floor_lo95",
                                        "floor_hi95", "shared_index", "shared_floor_mean", "shared_floor_lo95", "shared_floor_hi95"}));
  for (std::size_t i = 0; i < cf.frames(); ++i)
    c.row(with(cf.lead(i), {num(ser.radial_index[i]), num(ser.filled_area[i]), num(ser.filled_cells[i]), num(ser.gamma[i]),
                            num(ser.floor_mean[i]), num(ser.floor_lo[i]), num(ser.floor_hi[i]), num(ser.shared_index[i]),
                            num(ser.shared_floor_mean[i]), num(ser.shared_floor_lo[i]), num(ser.shared_floor_hi[i])}));
  c.close();
}

void write_concentration_csv(const CsvFrames& cf, const std::vector<AnnulusConcentration>& annuli,
                             const AnalyzeOptions& opt) {
  const Series& ser = cf.ser;
  const int K = static_cast<int>(opt.radii_fractions.size());
  std::vector<std::string> h;
  std::string ann = "annuli (m):";
  for (int j = 0; j < K; ++j) {
    const std::string tag = fmt::format("r{}R", opt.radii_fractions[j]);
    h.push_back("small_per_area_" + tag);
    h.push_back("large_per_area_" + tag);
    h.push_back("small_fraction_" + tag);
    ann += fmt::format(" [{}, {}]", num(annuli[j].r_inner), num(annuli[j].r_outer));
  }
  Csv c(cf.out_dir / "concentration_at_radii.csv",
        {"concentration at radii (thesis fig. 4.9): particles per unit cross-section area (1/m^2) in an annulus, "
         "every axial position projected; small_fraction = small / (small + large) by number",
         cf.roles_line, ann,
         std::string("radius measured from the ") +
             (opt.radial_origin == RadialOrigin::DrumAxis ? "drum axis" : "bed centroid")},
        with(CsvFrames::lead_header(), h));
  for (std::size_t i = 0; i < cf.frames(); ++i) {
    std::vector<std::string> row = cf.lead(i);
    for (int j = 0; j < K; ++j) {
      row.push_back(num(ser.conc_small[i * K + j]));
      row.push_back(num(ser.conc_large[i * K + j]));
      row.push_back(num(ser.conc_fraction[i * K + j]));
    }
    c.row(row);
  }
  c.close();
}

// The first and the last analysed frame side by side, one row per ring.
void write_radial_distribution_csv(const CsvFrames& cf, const std::vector<double>& edges, double drum_radius, int B) {
  const Series& ser = cf.ser;
  const std::size_t first = 0, last = cf.frames() - 1;
  Csv c(cf.out_dir / "radial_distribution.csv",
        {"radial distribution (thesis fig. 4.10) at the first and the last analysed frame: counts and counts per "
         "ring area (1/m^2) in equal-width rings",
         cf.roles_line,
         fmt::format("first: frame {} t = {} s; last: frame {} t = {} s", ser.index[first], num(ser.time[first]),
                     ser.index[last], num(ser.time[last]))},
        {"r_inner_m", "r_outer_m", "r_mid_over_R", "small_count_first", "large_count_first", "small_count_last",
         "large_count_last", "small_per_area_first", "large_per_area_first", "small_per_area_last",
         "large_per_area_last"});
  for (int b = 0; b < B; ++b)
    c.row({num(edges[b]), num(edges[b + 1]), num(0.5 * (edges[b] + edges[b + 1]) / drum_radius),
           num(ser.dist_small[first * B + b]), num(ser.dist_large[first * B + b]), num(ser.dist_small[last * B + b]),
           num(ser.dist_large[last * B + b]), num(ser.dist_small_area[first * B + b]),
           num(ser.dist_large_area[first * B + b]), num(ser.dist_small_area[last * B + b]),
           num(ser.dist_large_area[last * B + b])});
  c.close();
}

void write_lacey_csv(const CsvFrames& cf, const LaceyOptions& lacey) {
  const Series& ser = cf.ser;
  Csv c(cf.out_dir / "lacey_index.csv",
        {"Lacey mixing index M = (sigma0^2 - sigma^2) / (sigma0^2 - sigmar^2) of the small number fraction over "
         "sampling cells: 0 segregated, about 1 random",
         cf.roles_line,
         fmt::format("cells: {} axial x {} x {} cross-section, cells with >= {} particles", lacey.axial_cells,
                     lacey.cross_cells, lacey.cross_cells, lacey.min_particles)},
        with(CsvFrames::lead_header(),
             {"lacey_index", "sigma2", "sigma0_2", "sigmar_2", "p_small", "mean_per_cell", "cells"}));
  for (std::size_t i = 0; i < cf.frames(); ++i)
    c.row(with(cf.lead(i),
               {num(ser.lacey[i]), num(ser.lacey_sigma2[i]), num(ser.lacey_sigma0_2[i]), num(ser.lacey_sigmar_2[i]),
                num(ser.lacey_p[i]), num(ser.lacey_mean[i]), num(ser.lacey_cells[i])}));
  c.close();
}

}  // namespace

void write_snapshot(ResultsFile& h5, const io::Trajectory& traj, const DrumFrame& frame, const RunSetup& run,
                    const AnalyzeOptions& opt, std::int64_t k, const io::TrajectoryFrame& f, double rev) {
  const DrumGeometry& drum = run.drum;
  const auto el = cross_section_snapshot(f.position, f.orientation, f.semi_axes, f.species, drum, run.gravity,
                                         opt.snapshot_slab_width, 0.5 * drum.length);
  const std::string g = "/snapshots/" + frame_name(k);
  h5.group(g);
  h5.attribute(g, "frame", k);
  h5.attribute(g, "time", f.time);
  h5.attribute(g, "revolutions", rev);
  std::vector<double> x, y, ax_, a, b, ang, s;
  for (const auto& e : el) {
    x.push_back(e.x);
    y.push_back(e.y);
    ax_.push_back(e.axial);
    a.push_back(e.semi_major);
    b.push_back(e.semi_minor);
    ang.push_back(e.angle_deg);
    s.push_back(e.species);
  }
  h5.write(g + "/x", x);
  h5.write(g + "/y", y);
  h5.write(g + "/axial", ax_);
  h5.write(g + "/semi_major", a);
  h5.write(g + "/semi_minor", b);
  h5.write(g + "/angle_deg", ang);
  h5.write(g + "/species", s);
  // Mesh walls cut by the snapshot's plane (the drum's middle), as segments x0 y0 x1 y1 in
  // the cross-section: a lifter drum's outline at this frame's angle.
  const std::vector<double> seg = mesh_wall_segments(traj, frame, k, 0.5 * drum.length);
  if (!traj.meshes().empty()) h5.write(g + "/wall_segments", seg);
}

void write_results(ResultsFile& h5, const RunSetup& run, const DrumFrame& frame, const Measures& m,
                   const AnalyzeOptions& opt) {
  write_run_description(h5, run, frame, m.series, opt);
  write_measure_series(h5, run, m, opt);
}

void write_csv_files(const RunSetup& run, const Measures& m, const AnalyzeOptions& opt) {
  const std::string small_name = run.roles.binary() ? run.species_names[run.roles.small] : "none";
  const std::string large_name = run.roles.binary() ? run.species_names[run.roles.large] : "none";
  const CsvFrames cf{run.out_dir, m.series, "small species: " + small_name + ", large species: " + large_name};
  write_axial_csv(cf, opt.axial_bins, opt.floor_draws);
  write_space_time_csvs(cf, run.drum, opt.axial_bins);
  write_angle_csv(cf, run.species_names, opt);
  write_radial_segregation_csv(cf, opt);
  write_concentration_csv(cf, m.annuli, opt);
  write_radial_distribution_csv(cf, m.dist_edges, run.drum.radius, opt.radial_distribution_bins);
  write_lacey_csv(cf, *m.lacey);
}

void write_plots(const RunSetup& run, const AnalyzeOptions& opt) {
  const PlotResult pr =
      plot_analysis((run.out_dir / "analysis.h5").string(), run.out_dir.string(), opt.source_dir, opt.python);
  if (!pr.ok) {
    if (opt.verbose) fmt::print(stderr, "tumbler analyze: warning: no plots: {}\n", pr.message);
  } else if (opt.verbose) {
    fmt::print("tumbler analyze: plots written by {}\n", pr.message);
  }
}

}  // namespace tumbler::analysis::detail
