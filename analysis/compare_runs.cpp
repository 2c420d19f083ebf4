#include "analysis/compare_runs.hpp"

#include <fmt/core.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "analysis/frame_measures.hpp"
#include "analysis/species_roles.hpp"
#include "core/error.hpp"
#include "io/trajectory_reader.hpp"

namespace tumbler::analysis {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxSceneDifferences = 8;

// ---- scene identity

std::string leaf_text(const toml::node& n) {
  if (n.is_floating_point()) return fmt::format("{}", *n.value<double>());  // shortest round-trip form
  std::ostringstream s;
  s << toml::node_view<const toml::node>(&n);
  return s.str();
}

bool same_leaf(const toml::node& a, const toml::node& b) {
  if ((a.is_integer() || a.is_floating_point()) && (b.is_integer() || b.is_floating_point()))
    return a.value<double>() == b.value<double>();  // 1 and 1.0 are one value
  return leaf_text(a) == leaf_text(b);
}

// Key paths where two parsed scenes differ. Not part of the scene's identity: [simulation]
// precision (float against double is one of the comparisons this command exists for) and
// end_time (only the common frames are compared; a run taken further by a resume keeps its scene).
bool not_identity(const std::string& path) { return path == "simulation.precision" || path == "simulation.end_time"; }

void diff_nodes(const toml::node& a, const toml::node& b, const std::string& path, std::vector<std::string>& out) {
  if (out.size() >= kMaxSceneDifferences) return;
  if (not_identity(path)) return;
  if (a.is_table() && b.is_table()) {
    const toml::table& ta = *a.as_table();
    const toml::table& tb = *b.as_table();
    auto sub = [&](std::string_view k) { return path.empty() ? std::string(k) : path + "." + std::string(k); };
    for (auto&& [k, v] : ta) {
      const toml::node* w = tb.get(k.str());
      if (!w) {
        if (!not_identity(sub(k.str()))) out.push_back(sub(k.str()) + " only in RUN_A's scene");
      } else {
        diff_nodes(v, *w, sub(k.str()), out);
      }
      if (out.size() >= kMaxSceneDifferences) return;
    }
    for (auto&& [k, v] : tb) {
      (void)v;
      if (!ta.get(k.str()) && !not_identity(sub(k.str()))) out.push_back(sub(k.str()) + " only in RUN_B's scene");
      if (out.size() >= kMaxSceneDifferences) return;
    }
    return;
  }
  if (a.is_array() && b.is_array()) {
    const toml::array& xa = *a.as_array();
    const toml::array& xb = *b.as_array();
    if (xa.size() != xb.size()) {
      out.push_back(fmt::format("{}: {} entries against {}", path, xa.size(), xb.size()));
      return;
    }
    for (std::size_t i = 0; i < xa.size(); ++i) diff_nodes(xa[i], xb[i], fmt::format("{}[{}]", path, i), out);
    return;
  }
  if (a.type() != b.type() && !((a.is_number()) && (b.is_number()))) {
    out.push_back(fmt::format("{}: {} against {}", path, leaf_text(a), leaf_text(b)));
    return;
  }
  if (!same_leaf(a, b)) out.push_back(fmt::format("{}: {} against {}", path, leaf_text(a), leaf_text(b)));
}

std::vector<std::string> scene_differences(const std::string& a, const std::string& b) {
  if (a == b) return {};
  try {
    const toml::table ta = toml::parse(a);
    const toml::table tb = toml::parse(b);
    std::vector<std::string> out;
    diff_nodes(ta, tb, "", out);
    return out;
  } catch (...) {
    return {"the stored scene texts differ (and do not both parse as TOML)"};
  }
}

// ---- a run directory

struct Run {
  std::string dir;
  io::Trajectory traj;
  std::map<std::int64_t, std::int64_t> frame_of_step;  // step -> frame index
  std::map<std::int64_t, double> time_of_step;
};

Run open_run(const std::string& dir, const char* which) {
  const std::string what = std::string(which) + " " + dir;
  const char* valid = "a directory written by tumbler run --out DIR, holding trajectory.h5";
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(what, "does not exist", valid);
  if (!fs::is_directory(dir, ec)) throw Error(what, "is not a directory", valid);
  const fs::path p = fs::path(dir) / "trajectory.h5";
  if (!fs::exists(p, ec)) throw Error(what, "holds no trajectory.h5 (not a run directory, or a run with [output] enabled = false)", valid);
  Run r{dir, io::open_trajectory(p.string()), {}, {}};
  const std::int64_t n = r.traj.frame_count();
  for (std::int64_t k = 0; k < n; ++k) {
    const io::TrajectoryFrame f = r.traj.read_frame(k, 0);
    r.frame_of_step[f.step] = k;
    r.time_of_step[f.step] = f.time;
  }
  if (n == 0) throw Error(what + "/trajectory.h5", "has no complete frames", "a run that wrote at least one frame");
  return r;
}

// ---- statistics

struct Stats {
  double mean = kNaN, std = kNaN, n_eff = 0;
  std::size_t n = 0;
};

// Mean, standard deviation and effective sample size n / (1 + 2 sum rho_k), the autocorrelation
// summed up to its first non-positive lag, of the finite values.
Stats stats(const std::vector<double>& x_all) {
  std::vector<double> x;
  for (double v : x_all)
    if (std::isfinite(v)) x.push_back(v);
  Stats s;
  s.n = x.size();
  if (x.empty()) return s;
  double m = 0;
  for (double v : x) m += v;
  m /= double(x.size());
  double var = 0;
  for (double v : x) var += (v - m) * (v - m);
  var /= double(x.size());
  s.mean = m;
  s.std = x.size() > 1 ? std::sqrt(var * double(x.size()) / double(x.size() - 1)) : 0.0;
  if (var <= 0 || x.size() < 3) {
    s.n_eff = double(x.size());
    return s;
  }
  double tau = 1;
  for (std::size_t lag = 1; lag + 1 < x.size(); ++lag) {
    double c = 0;
    for (std::size_t i = 0; i + lag < x.size(); ++i) c += (x[i] - m) * (x[i + lag] - m);
    const double rho = c / (double(x.size()) * var);
    if (rho <= 0) break;
    tau += 2 * rho;
  }
  s.n_eff = std::max(1.0, double(x.size()) / tau);
  return s;
}

struct Quantity {
  const char* name;
  const char* unit;
  const char* floor_what;  // how the floor is set
  std::vector<double> a, b;
  double floor_abs = 0, floor_rel = 0;
};

struct Check {
  std::string name, unit, floor_what;
  Stats a, b;
  double difference = kNaN, tolerance = kNaN, floor = kNaN;
  std::string verdict;  // "agree", "DIFFER", "n/a"
};

Check check(const Quantity& q, double k) {
  Check c{q.name, q.unit, q.floor_what, stats(q.a), stats(q.b), kNaN, kNaN, kNaN, "n/a"};
  if (c.a.n < 2 || c.b.n < 2) return c;
  c.difference = c.b.mean - c.a.mean;
  c.floor = q.floor_abs + q.floor_rel * std::max(std::abs(c.a.mean), std::abs(c.b.mean));
  c.tolerance = k * std::sqrt(c.a.std * c.a.std / c.a.n_eff + c.b.std * c.b.std / c.b.n_eff) + c.floor;
  c.verdict = std::abs(c.difference) <= c.tolerance ? "agree" : "DIFFER";
  return c;
}

// ---- output helpers

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\', o += ch;
    else if (ch == '\n') o += "\\n";
    else if (static_cast<unsigned char>(ch) < 0x20) o += fmt::format("\\u{:04x}", int(ch));
    else o += ch;
  }
  return o + "\"";
}

std::string cnum(double v) {
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string short_num(double v) {
  if (!std::isfinite(v)) return "n/a";
  return fmt::format("{:.4g}", v);
}

struct Divergence {
  std::int64_t step = 0;
  double time = 0;
  std::size_t matched = 0, unmatched = 0;
  double max_pos = 0, rms_pos = 0, max_vel = 0, rms_vel = 0;
};

}  // namespace

CompareResult compare_runs(const std::string& dir_a, const std::string& dir_b, const CompareOptions& opt) {
  if (opt.sigmas <= 0) throw Error("--sigmas", "is " + cnum(opt.sigmas), "> 0");
  if (opt.divergence_threshold <= 0)
    throw Error("--divergence-threshold", "is " + cnum(opt.divergence_threshold), "> 0 (a fraction of the smallest radius)");
  if (opt.axial_bins < 1) throw Error("--axial-bins", "is " + std::to_string(opt.axial_bins), ">= 1");
  Run A = open_run(dir_a, "RUN_A");
  Run B = open_run(dir_b, "RUN_B");
  const auto& ma = A.traj.metadata();
  const auto& mb = B.traj.metadata();

  // Same scene?
  const std::vector<std::string> diffs = scene_differences(ma.scene, mb.scene);
  const char* same_valid =
      "two runs of one scene file (they may differ in backend, threads and [simulation] precision); "
      "--allow-different-scenes compares the statistics of two different scenes";
  if (!diffs.empty() && !opt.allow_different_scenes) {
    std::string list;
    for (const auto& d : diffs) list += (list.empty() ? "" : "; ") + d;
    throw Error("RUN_B " + dir_b, "is a run of a different scene than RUN_A " + dir_a + ": " + list, same_valid);
  }
  const auto& sa = A.traj.species();
  const auto& sb = B.traj.species();
  if (sa.size() != sb.size())
    throw Error("RUN_B " + dir_b, fmt::format("has {} species, RUN_A {}", sb.size(), sa.size()),
                "runs whose species tables match (the measures compare species by index)");
  if (!A.traj.drum() || !B.traj.drum())
    throw Error(!A.traj.drum() ? "RUN_A " + dir_a : "RUN_B " + dir_b, "has no drum (no /drum group and no rotating mesh wall under /walls)",
                "runs of a drum scene: the statistical measures are taken in the drum's frame");

  if (ma.dt != mb.dt)
    throw Error("RUN_B " + dir_b, fmt::format("was run with dt = {} s, RUN_A with dt = {} s", mb.dt, ma.dt),
                "runs with the same time step (frames are matched by step)");

  // Common frames, by step.
  std::vector<std::int64_t> steps;
  for (const auto& [step, k] : A.frame_of_step)
    if (B.frame_of_step.count(step)) steps.push_back(step);
  if (steps.empty())
    throw Error("RUN_A " + dir_a + " and RUN_B " + dir_b,
                fmt::format("share no frame: RUN_A's steps {}..{}, RUN_B's {}..{}", A.frame_of_step.begin()->first,
                            A.frame_of_step.rbegin()->first, B.frame_of_step.begin()->first,
                            B.frame_of_step.rbegin()->first),
                "runs that wrote frames at the same steps (the same dt and [output] every)");

  // Geometry, scales, species roles (from RUN_A; same scene: identical in RUN_B).
  const auto& d = *A.traj.drum();
  const DrumGeometry drum = validated(DrumGeometry{d.center, d.axis, d.radius, d.length});
  Vec3d gravity{0, 0, -1};
  if (auto g = gravity_from_scene(ma.scene)) gravity = *g;
  const double g_abs = std::sqrt(gravity[0] * gravity[0] + gravity[1] * gravity[1] + gravity[2] * gravity[2]);
  double r_min = std::numeric_limits<double>::infinity();
  std::vector<double> volumes(sa.size()), masses_a(sa.size()), masses_b(sb.size());
  for (std::size_t s = 0; s < sa.size(); ++s) {
    r_min = std::min(r_min, sa[s].bounding_radius);
    volumes[s] = sa[s].volume();
    masses_a[s] = sa[s].mass;
    masses_b[s] = sb[s].mass;
  }
  if (!(r_min > 0)) throw Error("RUN_A " + dir_a + "/trajectory.h5:/species", "has no positive bounding radius");
  const double omega = d.angular_velocity;
  const double v_scale = omega != 0 ? std::abs(omega) * drum.radius : std::sqrt(g_abs * drum.radius);
  const std::string v_scale_what = omega != 0 ? "drum wall speed |omega| R" : "sqrt(|g| R), the drum not turning";
  const SpeciesRoles roles = species_roles(volumes);
  const int small = roles.binary() ? roles.small : -1, large = roles.binary() ? roles.large : -1;

  // The statistical window: the second half of the common frames at or after the drum starts
  // turning (all common frames when it never turns).
  std::vector<std::size_t> turning;
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (omega == 0 || A.time_of_step[steps[i]] >= d.start_time) turning.push_back(i);
  if (turning.empty())
    for (std::size_t i = 0; i < steps.size(); ++i) turning.push_back(i);
  const std::size_t late_begin = turning[turning.size() / 2];

  const unsigned fields = io::kId | io::kSpecies | io::kPosition | io::kVelocity;
  FrameMeasureOptions mo;
  mo.axial_bins = opt.axial_bins;
  {
    const io::TrajectoryFrame f = A.traj.read_frame(A.frame_of_step[steps[late_begin]], fields);
    mo.lacey = lacey_cells_for_bed(f.position, f.species, volumes, small, large, drum, gravity);
  }

  std::vector<Divergence> div;
  Quantity q[] = {
      {"kinetic_energy", "J", "2 % of the larger mean", {}, {}, 0, 0.02},
      {"angle_of_repose", "deg", "1 degree", {}, {}, 1.0, 0},
      {"axial_segregation_ratio", "", "0.02", {}, {}, 0.02, 0},
      {"radial_segregation_index", "", "0.02", {}, {}, 0.02, 0},
      {"lacey_index", "", "0.02", {}, {}, 0.02, 0},
  };
  std::vector<FrameMeasures> per_a, per_b;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const io::TrajectoryFrame fa = A.traj.read_frame(A.frame_of_step[steps[i]], fields);
    const io::TrajectoryFrame fb = B.traj.read_frame(B.frame_of_step[steps[i]], fields);
    Divergence dv;
    dv.step = steps[i];
    dv.time = fa.time;
    std::unordered_map<std::int64_t, std::size_t> index_a;
    index_a.reserve(fa.id.size());
    for (std::size_t j = 0; j < fa.id.size(); ++j) index_a[fa.id[j]] = j;
    double sum_p = 0, sum_v = 0;
    for (std::size_t j = 0; j < fb.id.size(); ++j) {
      const auto it = index_a.find(fb.id[j]);
      if (it == index_a.end()) continue;
      const std::size_t ja = it->second;
      double dp = 0, dvv = 0;
      for (int c = 0; c < 3; ++c) {
        dp += (fb.position[j][c] - fa.position[ja][c]) * (fb.position[j][c] - fa.position[ja][c]);
        dvv += (fb.velocity[j][c] - fa.velocity[ja][c]) * (fb.velocity[j][c] - fa.velocity[ja][c]);
      }
      dp = std::sqrt(dp) / r_min;
      dvv = std::sqrt(dvv) / v_scale;
      dv.max_pos = std::max(dv.max_pos, dp);
      dv.max_vel = std::max(dv.max_vel, dvv);
      sum_p += dp * dp;
      sum_v += dvv * dvv;
      ++dv.matched;
    }
    dv.unmatched = fa.id.size() + fb.id.size() - 2 * dv.matched;
    if (dv.matched > 0) {
      dv.rms_pos = std::sqrt(sum_p / double(dv.matched));
      dv.rms_vel = std::sqrt(sum_v / double(dv.matched));
    }
    div.push_back(dv);
    per_a.push_back(measure_frame(fa.position, fa.velocity, fa.species, masses_a, small, large, drum, gravity, mo));
    per_b.push_back(measure_frame(fb.position, fb.velocity, fb.species, masses_b, small, large, drum, gravity, mo));
    if (i >= late_begin) {
      const FrameMeasures& x = per_a.back();
      const FrameMeasures& y = per_b.back();
      q[0].a.push_back(x.kinetic_energy), q[0].b.push_back(y.kinetic_energy);
      q[1].a.push_back(x.angle_deg), q[1].b.push_back(y.angle_deg);
      q[2].a.push_back(x.axial_ratio), q[2].b.push_back(y.axial_ratio);
      q[3].a.push_back(x.radial_index), q[3].b.push_back(y.radial_index);
      q[4].a.push_back(x.lacey), q[4].b.push_back(y.lacey);
    }
  }
  std::vector<Check> checks;
  bool agree = true;
  for (const auto& x : q) {
    checks.push_back(check(x, opt.sigmas));
    if (checks.back().verdict == "DIFFER") agree = false;
  }
  auto first_where = [&](auto pred) -> std::ptrdiff_t {
    for (std::size_t i = 0; i < div.size(); ++i)
      if (pred(div[i])) return std::ptrdiff_t(i);
    return -1;
  };
  const std::ptrdiff_t first_div = first_where([&](const Divergence& x) { return x.max_pos > opt.divergence_threshold; });
  const std::ptrdiff_t first_decor = first_where([&](const Divergence& x) { return x.rms_pos >= 1.0; });
  const std::ptrdiff_t first_unmatched = first_where([&](const Divergence& x) { return x.unmatched > 0; });

  // ---- outputs
  const fs::path out_dir = opt.out_dir.empty() ? fs::path(dir_b) : fs::path(opt.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw Error("--out " + out_dir.string(), "cannot create the directory: " + ec.message(), "a writable location");
  CompareResult res;
  res.agree = agree;
  res.json_path = (out_dir / "compare.json").string();
  res.csv_path = (out_dir / "compare_frames.csv").string();

  {
    std::ofstream c(res.csv_path);
    if (!c) throw Error(res.csv_path, "cannot create the CSV file", "a writable location");
    c << "# tumbler compare: RUN_A " << dir_a << " (" << ma.backend << ", " << ma.precision << "), RUN_B " << dir_b
      << " (" << mb.backend << ", " << mb.precision << ")\n";
    c << "# position differences / smallest bounding radius " << cnum(r_min) << " m; velocity differences / "
      << v_scale_what << " = " << cnum(v_scale) << " m/s; in_window: frame in the statistical window\n";
    c << "step,time_s,matched,unmatched,max_position,rms_position,max_velocity,rms_velocity,in_window,"
         "kinetic_energy_a,kinetic_energy_b,angle_a,angle_b,axial_ratio_a,axial_ratio_b,radial_index_a,"
         "radial_index_b,lacey_a,lacey_b\n";
    for (std::size_t i = 0; i < div.size(); ++i) {
      const auto& x = div[i];
      const auto& a = per_a[i];
      const auto& b = per_b[i];
      c << x.step << ',' << cnum(x.time) << ',' << x.matched << ',' << x.unmatched << ',' << cnum(x.max_pos) << ','
        << cnum(x.rms_pos) << ',' << cnum(x.max_vel) << ',' << cnum(x.rms_vel) << ',' << (i >= late_begin ? 1 : 0)
        << ',' << cnum(a.kinetic_energy) << ',' << cnum(b.kinetic_energy) << ',' << cnum(a.angle_deg) << ','
        << cnum(b.angle_deg) << ',' << cnum(a.axial_ratio) << ',' << cnum(b.axial_ratio) << ','
        << cnum(a.radial_index) << ',' << cnum(b.radial_index) << ',' << cnum(a.lacey) << ',' << cnum(b.lacey)
        << '\n';
    }
    c.close();
    if (!c) throw Error(res.csv_path, "could not be written completely");
  }

  auto frame_ref = [&](std::ptrdiff_t i) -> std::string {
    if (i < 0) return "null";
    return fmt::format("{{\"step\": {}, \"time\": {}}}", div[i].step, jnum(div[i].time));
  };
  auto run_json = [&](const Run& r) {
    const auto& m = r.traj.metadata();
    return fmt::format(
        "{{\"dir\": {}, \"backend\": {}, \"precision\": {}, \"code_version\": {}, \"kokkos_version\": {}, \"dt\": {}, "
        "\"frames\": {}}}",
        jstr(r.dir), jstr(m.backend), jstr(m.precision), jstr(m.code_version), jstr(m.kokkos_version), jnum(m.dt),
        r.frame_of_step.size());
  };
  {
    std::ofstream j(res.json_path);
    if (!j) throw Error(res.json_path, "cannot create the file", "a writable location");
    j << "{\n  \"run_a\": " << run_json(A) << ",\n  \"run_b\": " << run_json(B) << ",\n";
    j << "  \"same_scene\": " << (diffs.empty() ? "true" : "false") << ",\n  \"scene_differences\": [";
    for (std::size_t i = 0; i < diffs.size(); ++i) j << (i ? ", " : "") << jstr(diffs[i]);
    j << "],\n  \"common_frames\": " << steps.size() << ",\n";
    j << "  \"divergence\": {\n    \"length_scale_m\": " << jnum(r_min)
      << ", \"length_scale\": \"smallest bounding radius\",\n    \"velocity_scale_m_s\": " << jnum(v_scale)
      << ", \"velocity_scale\": " << jstr(v_scale_what) << ",\n    \"threshold\": " << jnum(opt.divergence_threshold)
      << ",\n    \"first_above_threshold\": " << frame_ref(first_div)
      << ",\n    \"first_decorrelated\": " << frame_ref(first_decor)
      << ",\n    \"first_unmatched\": " << frame_ref(first_unmatched) << ",\n    \"frames\": [\n";
    for (std::size_t i = 0; i < div.size(); ++i) {
      const auto& x = div[i];
      j << fmt::format(
          "      {{\"step\": {}, \"time\": {}, \"matched\": {}, \"unmatched\": {}, \"max_position\": {}, "
          "\"rms_position\": {}, \"max_velocity\": {}, \"rms_velocity\": {}}}{}\n",
          x.step, jnum(x.time), x.matched, x.unmatched, jnum(x.max_pos), jnum(x.rms_pos), jnum(x.max_vel),
          jnum(x.rms_vel), i + 1 < div.size() ? "," : "");
    }
    j << "    ]\n  },\n";
    j << "  \"statistics\": {\n    \"window\": {\"first_step\": " << steps[late_begin] << ", \"last_step\": "
      << steps.back() << ", \"t_start\": " << jnum(div[late_begin].time) << ", \"t_end\": " << jnum(div.back().time)
      << ", \"frames\": " << (steps.size() - late_begin) << "},\n    \"sigmas\": " << jnum(opt.sigmas)
      << ",\n    \"quantities\": [\n";
    for (std::size_t i = 0; i < checks.size(); ++i) {
      const auto& c = checks[i];
      j << fmt::format(
          "      {{\"name\": {}, \"unit\": {}, \"mean_a\": {}, \"mean_b\": {}, \"std_a\": {}, \"std_b\": {}, "
          "\"n_eff_a\": {}, \"n_eff_b\": {}, \"difference\": {}, \"floor\": {}, \"floor_rule\": {}, "
          "\"tolerance\": {}, \"verdict\": {}}}{}\n",
          jstr(c.name), jstr(c.unit), jnum(c.a.mean), jnum(c.b.mean), jnum(c.a.std), jnum(c.b.std), jnum(c.a.n_eff),
          jnum(c.b.n_eff), jnum(c.difference), jnum(c.floor), jstr(c.floor_what), jnum(c.tolerance), jstr(c.verdict),
          i + 1 < checks.size() ? "," : "");
    }
    j << "    ]\n  },\n  \"agree\": " << (agree ? "true" : "false") << "\n}\n";
    j.close();
    if (!j) throw Error(res.json_path, "could not be written completely");
  }

  if (opt.verbose) {
    fmt::print("tumbler compare\n  RUN_A {}: {} backend, {}, dt {} s, {} frames\n  RUN_B {}: {} backend, {}, dt {} s, {} frames\n",
               dir_a, ma.backend, ma.precision, ma.dt, A.frame_of_step.size(), dir_b, mb.backend, mb.precision, mb.dt,
               B.frame_of_step.size());
    if (!diffs.empty()) {
      fmt::print("  different scenes (--allow-different-scenes):\n");
      for (const auto& x : diffs) fmt::print("    {}\n", x);
    }
    fmt::print("\nDivergence over {} common frames (matched by persistent id; position / smallest radius {:.4g} m, "
               "velocity / {} {:.4g} m/s)\n",
               steps.size(), r_min, v_scale_what, v_scale);
    fmt::print("  {:>9} {:>9} {:>7} {:>11} {:>11} {:>11} {:>11}\n", "step", "time_s", "matched", "max_dx", "rms_dx",
               "max_dv", "rms_dv");
    // The early frames, then every frame up to the first above the threshold, then a sparse tail.
    const std::size_t dense = std::max<std::size_t>(10, first_div < 0 ? 0 : std::size_t(first_div) + 2);
    for (std::size_t i = 0; i < div.size(); ++i) {
      if (i >= dense && i + 1 != div.size() && i % 5 != 0) continue;
      const auto& x = div[i];
      fmt::print("  {:>9} {:>9.4g} {:>7} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e}{}\n", x.step, x.time, x.matched,
                 x.max_pos, x.rms_pos, x.max_vel, x.rms_vel,
                 std::ptrdiff_t(i) == first_div ? "  <- first above threshold" : "");
    }
    if (first_div < 0)
      fmt::print("  max position difference stays below {:g} of the smallest radius in every common frame\n",
                 opt.divergence_threshold);
    else
      fmt::print("  first frame above {:g} of the smallest radius: step {} (t = {:.4g} s); runs decorrelated "
                 "(rms >= 1 radius): {}\n  (divergence is expected: contacts amplify round-off; only the "
                 "statistics below are checked)\n",
                 opt.divergence_threshold, div[first_div].step, div[first_div].time,
                 first_decor < 0 ? std::string("never") : fmt::format("step {} (t = {:.4g} s)", div[first_decor].step,
                                                                      div[first_decor].time));
    if (first_unmatched >= 0)
      fmt::print("  particles present in one run only from step {} (insertion or removal differs)\n",
                 div[first_unmatched].step);
    fmt::print("\nStatistics over {} frames, t = {:.4g} .. {:.4g} s (tolerance = {:g} sqrt(s_A^2/n_A + s_B^2/n_B) + "
               "floor, n = effective samples)\n",
               steps.size() - late_begin, div[late_begin].time, div.back().time, opt.sigmas);
    fmt::print("  {:<26} {:>11} {:>11} {:>11} {:>11} {:>6}\n", "quantity", "run A", "run B", "difference",
               "tolerance", "verdict");
    for (const auto& c : checks)
      fmt::print("  {:<26} {:>11} {:>11} {:>11} {:>11} {:>6}\n", c.name + (c.unit.empty() ? "" : " (" + c.unit + ")"),
                 short_num(c.a.mean), short_num(c.b.mean), short_num(c.difference), short_num(c.tolerance), c.verdict);
    fmt::print("\n{}: {}\n  wrote {} and {}\n",
               agree ? "AGREE" : "DIFFER",
               agree ? "every statistical check agrees within its tolerance" : "a statistical check is outside its tolerance",
               res.json_path, res.csv_path);
  }
  return res;
}

}  // namespace tumbler::analysis
