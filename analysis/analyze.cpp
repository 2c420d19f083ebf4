#include "analysis/analyze.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "analysis/axial_segregation.hpp"
#include "analysis/cross_section_snapshot.hpp"
#include "analysis/frame_measures.hpp"
#include "analysis/plotting.hpp"
#include "analysis/results_file.hpp"
#include "analysis/space_time_map.hpp"
#include "analysis/species_roles.hpp"
#include "core/error.hpp"
#include "io/trajectory_reader.hpp"

namespace tumbler::analysis {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

std::string frame_name(std::int64_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(k));
  return buf;
}

struct Series {  // per analysed frame
  std::vector<std::int64_t> index, step, particles;
  std::vector<double> time, drum_angle, revolutions;
  std::vector<double> axial_ratio, small_per_length;           // F, F x M
  std::vector<double> large_fraction, total_mass, large_mass;  // F x M
  std::vector<double> angle_all, angle_species;                // F, F x S
  std::vector<double> radial_index, filled_area, filled_cells, gamma;
  std::vector<double> conc_small, conc_large, conc_fraction;                     // F x K
  std::vector<double> dist_small, dist_large, dist_small_area, dist_large_area;  // F x B
  std::vector<double> lacey, lacey_sigma2, lacey_sigma0_2, lacey_sigmar_2, lacey_p, lacey_mean, lacey_cells;
};

template <class T>
void append(std::vector<double>& dst, const std::vector<T>& src) {
  dst.insert(dst.end(), src.begin(), src.end());
}

}  // namespace

int analyze_run(const std::string& run_dir, const AnalyzeOptions& opt) {
  const fs::path dir(run_dir);
  const fs::path traj_path = dir / "trajectory.h5";
  io::Trajectory traj = io::open_trajectory(traj_path.string());

  if (opt.axial_bins < 1) throw Error("axial bins", "is " + std::to_string(opt.axial_bins), ">= 1");
  if (opt.frame_stride < 1) throw Error("frame stride", "is " + std::to_string(opt.frame_stride), ">= 1");
  if (opt.radial_distribution_bins < 1) throw Error("radial distribution bins", "must be >= 1");
  DrumGeometry drum;
  std::string drum_source = "options";
  if (opt.drum) {
    drum = *opt.drum;
  } else if (traj.drum()) {
    const auto& d = *traj.drum();
    drum = DrumGeometry{d.center, d.axis, d.radius, d.length};
    drum_source = d.source;
  } else {
    throw Error(traj_path.string(), "has no drum (no /drum group and no rotating mesh wall under /walls)",
                "a trajectory of a scene with a [wall.drum] or a rotating [[wall.mesh]], or the drum geometry "
                "given in AnalyzeOptions::drum");
  }
  if (opt.verbose && drum_source != "/drum")
    fmt::print("tumbler analyze: drum from {}: radius {:.6g} m, length {:.6g} m (the cylinder holding the mesh)\n",
               drum_source, drum.radius, drum.length);
  drum = validated(drum);
  Vec3d gravity{0, 0, -1};
  std::string gravity_source = "default (0, 0, -1)";
  if (opt.gravity) {
    gravity = *opt.gravity;
    gravity_source = "options";
  } else if (auto g = gravity_from_scene(traj.metadata().scene)) {
    gravity = *g;
    gravity_source = "scene [simulation] gravity";
  }
  const DrumFrame frame(drum, gravity);  // validates gravity against the axis

  const auto& species = traj.species();
  const int S = static_cast<int>(species.size());
  std::vector<double> volumes(S), masses(S);
  for (int s = 0; s < S; ++s) {
    volumes[s] = species[s].volume();
    masses[s] = species[s].mass;
  }
  const SpeciesRoles roles = species_roles(volumes, opt.small_species, opt.large_species);
  if (opt.verbose && !roles.binary())
    fmt::print(stderr, "tumbler analyze: warning: fewer than two species; segregation measures are NaN\n");
  const int small = roles.binary() ? roles.small : -2, large = roles.binary() ? roles.large : -2;

  // Frames analysed, and the snapshot frames (nearest time to each requested time).
  const std::int64_t count = traj.frame_count();
  if (count == 0) throw Error(traj_path.string(), "has no complete frames", "a trajectory with at least one frame");
  std::vector<std::int64_t> frames;
  for (std::int64_t k = 0; k < count; k += opt.frame_stride) frames.push_back(k);
  if (frames.back() != count - 1) frames.push_back(count - 1);
  std::vector<std::int64_t> snapshots;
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

  const fs::path out_dir = dir / "analysis";
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw Error(out_dir.string(), "cannot create the directory: " + ec.message());
  ResultsFile h5((out_dir / "analysis.h5").string());
  h5.group("/snapshots");

  const int M = opt.axial_bins, K = static_cast<int>(opt.radii_fractions.size()), B = opt.radial_distribution_bins;
  const auto& drum_info = traj.drum();
  const double omega = drum_info ? drum_info->angular_velocity : 0.0;
  const double start = drum_info ? drum_info->start_time : 0.0;
  Series ser;
  std::optional<LaceyOptions> lacey_opt = opt.lacey;
  std::vector<AnnulusConcentration> annuli_first;
  std::vector<double> dist_edges;

  for (std::int64_t k : frames) {
    const bool snap = std::binary_search(snapshots.begin(), snapshots.end(), k);
    const unsigned fields = io::kSpecies | io::kPosition | (snap ? io::kOrientation | io::kSemiAxes : 0u);
    const io::TrajectoryFrame f = traj.read_frame(k, fields);
    const auto& pos = f.position;
    const auto& sp = f.species;
    if (pos.size() != sp.size())
      throw Error(traj_path.string() + ":/frames/" + frame_name(k), "position and species differ in length");
    std::vector<double> pm(pos.size());
    for (std::size_t i = 0; i < pos.size(); ++i) pm[i] = masses[sp[i]];

    const double rev =
        omega != 0 ? std::max(0.0, f.time - start) * std::abs(omega) / (2 * M_PI) : std::abs(f.drum_angle) / (2 * M_PI);
    ser.index.push_back(k);
    ser.step.push_back(f.step);
    ser.particles.push_back(static_cast<std::int64_t>(pos.size()));
    ser.time.push_back(f.time);
    ser.drum_angle.push_back(f.drum_angle);
    ser.revolutions.push_back(rev);

    const AxialSegregation ax = axial_segregation(pos, sp, small, drum, M);
    ser.axial_ratio.push_back(roles.binary() ? ax.ratio : kNaN);
    append(ser.small_per_length, ax.small_per_length);
    const AxialMassProfile mp = axial_mass_profile(pos, sp, pm, large, drum, M);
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

    RadialConcentrationOptions co;
    co.annulus_width_fraction = opt.annulus_width_fraction;
    co.origin = opt.radial_origin;
    const auto ann = concentration_at_radii(pos, sp, small, large, drum, gravity, opt.radii_fractions, co);
    if (annuli_first.empty()) annuli_first = ann;
    for (const auto& a : ann) {
      ser.conc_small.push_back(roles.binary() ? a.small_per_area : kNaN);
      ser.conc_large.push_back(roles.binary() ? a.large_per_area : kNaN);
      ser.conc_fraction.push_back(roles.binary() ? a.small_fraction : kNaN);
    }
    const RadialDistribution rd = radial_distribution(pos, sp, small, large, drum, gravity, B, opt.radial_origin);
    dist_edges = rd.edges;
    append(ser.dist_small, rd.small_count);
    append(ser.dist_large, rd.large_count);
    append(ser.dist_small_area, rd.small_per_area);
    append(ser.dist_large_area, rd.large_per_area);

    if (!lacey_opt) lacey_opt = lacey_cells_for_bed(pos, sp, volumes, small, large, drum, gravity);
    const LaceyIndex li = lacey_index(pos, sp, small, large, drum, gravity, *lacey_opt);
    ser.lacey.push_back(li.index);
    ser.lacey_sigma2.push_back(li.sigma2);
    ser.lacey_sigma0_2.push_back(li.sigma0_2);
    ser.lacey_sigmar_2.push_back(li.sigmar_2);
    ser.lacey_p.push_back(li.p);
    ser.lacey_mean.push_back(li.mean_per_cell);
    ser.lacey_cells.push_back(li.cells);

    if (snap) {
      const auto el = cross_section_snapshot(pos, f.orientation, f.semi_axes, sp, drum, gravity,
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
      std::vector<double> seg;
      for (std::size_t m = 0; m < traj.meshes().size(); ++m) {
        const auto verts = traj.mesh_vertices(m, k);
        std::vector<DrumCoordinates> c(verts.size());
        for (std::size_t v = 0; v < verts.size(); ++v) c[v] = frame.coordinates(verts[v]);
        const double mid = 0.5 * drum.length;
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
      if (!traj.meshes().empty()) h5.write(g + "/wall_segments", seg);
    }
  }
  const std::size_t F = ser.index.size();

  // ---- analysis.h5
  std::vector<std::string> names(S);
  for (int s = 0; s < S; ++s) names[s] = species[s].name;
  h5.attribute("/", "trajectory", fs::absolute(traj_path).string());
  h5.attribute("/", "small_species", std::int64_t(roles.small));
  h5.attribute("/", "large_species", std::int64_t(roles.large));
  h5.attribute("/", "gravity", std::vector<double>(gravity.begin(), gravity.end()));
  h5.attribute("/", "gravity_source", gravity_source);
  h5.attribute("/", "drum_source", drum_source);
  h5.attribute("/", "e_x", std::vector<double>(frame.e_x().begin(), frame.e_x().end()));
  h5.attribute("/", "e_up", std::vector<double>(frame.e_up().begin(), frame.e_up().end()));
  h5.attribute("/", "snapshot_slab_width", opt.snapshot_slab_width);
  h5.group("/drum");
  h5.attribute("/drum", "center", std::vector<double>(drum.center.begin(), drum.center.end()));
  h5.attribute("/drum", "axis", std::vector<double>(drum.axis.begin(), drum.axis.end()));
  h5.attribute("/drum", "radius", drum.radius);
  h5.attribute("/drum", "length", drum.length);
  h5.attribute("/drum", "angular_velocity", omega);
  h5.group("/species");
  h5.write("/species/name", names);
  h5.write("/species/volume", volumes);
  h5.write("/species/mass", masses);
  h5.group("/frames");
  h5.write("/frames/index", ser.index);
  h5.write("/frames/step", ser.step);
  h5.write("/frames/particles", ser.particles);
  h5.write("/frames/time", ser.time);
  h5.write("/frames/drum_angle", ser.drum_angle);
  h5.write("/frames/revolutions", ser.revolutions);
  const std::vector<double> centers = axial_bin_centers(drum, M);
  h5.group("/axial_segregation");
  h5.write("/axial_segregation/ratio", ser.axial_ratio);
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
  h5.attribute("/radial_segregation", "radial_bins", std::int64_t(opt.radial_segregation.radial_bins));
  h5.attribute("/radial_segregation", "angular_bins", std::int64_t(opt.radial_segregation.angular_bins));
  h5.group("/concentration");
  std::vector<double> r_in, r_out;
  for (const auto& a : annuli_first) {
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
  h5.write("/radial_distribution/edges", dist_edges);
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
  h5.attribute("/lacey", "axial_cells", std::int64_t(lacey_opt->axial_cells));
  h5.attribute("/lacey", "cross_cells", std::int64_t(lacey_opt->cross_cells));
  h5.attribute("/lacey", "min_particles", std::int64_t(lacey_opt->min_particles));
  h5.close();

  // ---- CSV files
  const std::string small_name = roles.binary() ? species[roles.small].name : "none";
  const std::string large_name = roles.binary() ? species[roles.large].name : "none";
  const std::string roles_line = "small species: " + small_name + ", large species: " + large_name;
  auto lead = [&](std::size_t i) {
    return std::vector<std::string>{std::to_string(ser.index[i]), num(ser.time[i]), num(ser.revolutions[i])};
  };
  const std::vector<std::string> lead_header{"frame", "time_s", "revolutions"};
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  {
    Csv c(out_dir / "axial_segregation.csv",
          {"axial segregation ratio, thesis eq. 4.1: (1/M) sum_k |n_k M / N_s - 1| over M axial bins", roles_line,
           "axial bins: " + std::to_string(M)},
          with(lead_header, {"axial_segregation_ratio"}));
    for (std::size_t i = 0; i < F; ++i) c.row(with(lead(i), {num(ser.axial_ratio[i])}));
    c.close();
  }
  std::vector<std::string> bin_cols, centers_s;
  for (int b = 0; b < M; ++b) {
    bin_cols.push_back(fmt::format("bin_{:03d}", b));
    centers_s.push_back(num(centers[b]));
  }
  std::string centers_line = "axial bin centres (m from the end plate at axial 0):";
  for (const auto& s : centers_s) centers_line += " " + s;
  auto map_csv = [&](const char* file, const char* what, const std::vector<double>& data) {
    Csv c(out_dir / file, {what, roles_line, centers_line}, with(lead_header, bin_cols));
    for (std::size_t i = 0; i < F; ++i) {
      std::vector<std::string> row = lead(i);
      for (int b = 0; b < M; ++b) row.push_back(num(data[i * M + b]));
      c.row(row);
    }
    c.close();
  };
  map_csv("space_time_large_mass_fraction.csv",
          "space-time map (thesis fig. 4.4): mass fraction of large particles per axial bin (nan: empty bin)",
          ser.large_fraction);
  map_csv("space_time_total_mass.csv", "space-time map (thesis fig. 4.5): total mass per axial bin (kg)",
          ser.total_mass);
  {
    std::vector<std::string> h{"angle_all_deg"};
    for (int s = 0; s < S; ++s) h.push_back("angle_" + species[s].name + "_deg");
    Csv c(out_dir / "angle_of_repose.csv",
          {"dynamic angle of repose of the free surface (degrees; positive: rising towards +e_x, the side the "
           "wall lifts for positive angular velocity); nan: too few surface bins",
           fmt::format("fit: central {} of the bed width, bins {} R wide, surface = mean of the {} highest centres",
                       opt.free_surface.fit_fraction, opt.free_surface.bin_width_fraction, opt.free_surface.top_count)},
          with(lead_header, h));
    for (std::size_t i = 0; i < F; ++i) {
      std::vector<std::string> row = with(lead(i), {num(ser.angle_all[i])});
      for (int s = 0; s < S; ++s) row.push_back(num(ser.angle_species[i * S + s]));
      c.row(row);
    }
    c.close();
  }
  {
    Csv c(out_dir / "radial_segregation.csv",
          {"radial segregation index, thesis eq. 4.2: mean over filled equal-area polar cells of "
           "|n_s - gamma n_l| / (n_s + gamma n_l), gamma = N_small / N_large",
           roles_line,
           fmt::format("cells: {} rings x {} sectors; filled_area = area of cells holding a small or large particle",
                       opt.radial_segregation.radial_bins, opt.radial_segregation.angular_bins)},
          with(lead_header, {"radial_segregation_index", "filled_area_m2", "filled_cells", "gamma"}));
    for (std::size_t i = 0; i < F; ++i)
      c.row(with(lead(i),
                 {num(ser.radial_index[i]), num(ser.filled_area[i]), num(ser.filled_cells[i]), num(ser.gamma[i])}));
    c.close();
  }
  {
    std::vector<std::string> h;
    std::string ann = "annuli (m):";
    for (int j = 0; j < K; ++j) {
      const std::string tag = fmt::format("r{}R", opt.radii_fractions[j]);
      h.push_back("small_per_area_" + tag);
      h.push_back("large_per_area_" + tag);
      h.push_back("small_fraction_" + tag);
      ann += fmt::format(" [{}, {}]", num(annuli_first[j].r_inner), num(annuli_first[j].r_outer));
    }
    Csv c(out_dir / "concentration_at_radii.csv",
          {"concentration at radii (thesis fig. 4.9): particles per unit cross-section area (1/m^2) in an annulus, "
           "every axial position projected; small_fraction = small / (small + large) by number",
           roles_line, ann,
           std::string("radius measured from the ") +
               (opt.radial_origin == RadialOrigin::DrumAxis ? "drum axis" : "bed centroid")},
          with(lead_header, h));
    for (std::size_t i = 0; i < F; ++i) {
      std::vector<std::string> row = lead(i);
      for (int j = 0; j < K; ++j) {
        row.push_back(num(ser.conc_small[i * K + j]));
        row.push_back(num(ser.conc_large[i * K + j]));
        row.push_back(num(ser.conc_fraction[i * K + j]));
      }
      c.row(row);
    }
    c.close();
  }
  {
    const std::size_t first = 0, last = F - 1;
    Csv c(out_dir / "radial_distribution.csv",
          {"radial distribution (thesis fig. 4.10) at the first and the last analysed frame: counts and counts per "
           "ring area (1/m^2) in equal-width rings",
           roles_line,
           fmt::format("first: frame {} t = {} s; last: frame {} t = {} s", ser.index[first], num(ser.time[first]),
                       ser.index[last], num(ser.time[last]))},
          {"r_inner_m", "r_outer_m", "r_mid_over_R", "small_count_first", "large_count_first", "small_count_last",
           "large_count_last", "small_per_area_first", "large_per_area_first", "small_per_area_last",
           "large_per_area_last"});
    for (int b = 0; b < B; ++b)
      c.row({num(dist_edges[b]), num(dist_edges[b + 1]), num(0.5 * (dist_edges[b] + dist_edges[b + 1]) / drum.radius),
             num(ser.dist_small[first * B + b]), num(ser.dist_large[first * B + b]), num(ser.dist_small[last * B + b]),
             num(ser.dist_large[last * B + b]), num(ser.dist_small_area[first * B + b]),
             num(ser.dist_large_area[first * B + b]), num(ser.dist_small_area[last * B + b]),
             num(ser.dist_large_area[last * B + b])});
    c.close();
  }
  {
    Csv c(out_dir / "lacey_index.csv",
          {"Lacey mixing index M = (sigma0^2 - sigma^2) / (sigma0^2 - sigmar^2) of the small number fraction over "
           "sampling cells: 0 segregated, about 1 random",
           roles_line,
           fmt::format("cells: {} axial x {} x {} cross-section, cells with >= {} particles", lacey_opt->axial_cells,
                       lacey_opt->cross_cells, lacey_opt->cross_cells, lacey_opt->min_particles)},
          with(lead_header, {"lacey_index", "sigma2", "sigma0_2", "sigmar_2", "p_small", "mean_per_cell", "cells"}));
    for (std::size_t i = 0; i < F; ++i)
      c.row(with(lead(i),
                 {num(ser.lacey[i]), num(ser.lacey_sigma2[i]), num(ser.lacey_sigma0_2[i]), num(ser.lacey_sigmar_2[i]),
                  num(ser.lacey_p[i]), num(ser.lacey_mean[i]), num(ser.lacey_cells[i])}));
    c.close();
  }
  if (opt.verbose) fmt::print("tumbler analyze: {} frames of {} -> {}\n", F, traj_path.string(), out_dir.string());

  if (opt.plots) {
    const PlotResult pr =
        plot_analysis((out_dir / "analysis.h5").string(), out_dir.string(), opt.source_dir, opt.python);
    if (!pr.ok) {
      if (opt.verbose) fmt::print(stderr, "tumbler analyze: warning: no plots: {}\n", pr.message);
    } else if (opt.verbose) {
      fmt::print("tumbler analyze: plots written by {}\n", pr.message);
    }
  }
  return 0;
}

}  // namespace tumbler::analysis
