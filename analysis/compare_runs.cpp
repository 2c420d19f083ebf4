// `tumbler compare`: checks that two runs can be compared (one scene, one time step, common
// frames), measures them frame by frame (per-particle divergence, and the frame measures of
// tumbler analyze), takes the late frames' time statistics, and hands the findings to the
// reports (analysis/compare_reports.cpp).
#include "analysis/compare_runs.hpp"

#include <fmt/core.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "analysis/detail/comparison.hpp"
#include "analysis/frame_measures.hpp"
#include "analysis/species_roles.hpp"
#include "core/error.hpp"
#include "io/trajectory_reader.hpp"

namespace tumbler::analysis {

namespace fs = std::filesystem;

namespace {

using detail::Check;
using detail::cnum;
using detail::Comparison;
using detail::Divergence;
using detail::kNaN;
using detail::Run;
using detail::Stats;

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

// ---- can the runs be compared?

// The same scene (unless allowed otherwise), the same species table, a drum, the same dt.
void check_comparable(const Run& A, const Run& B, const std::vector<std::string>& diffs, const CompareOptions& opt) {
  const std::string& dir_a = A.dir;
  const std::string& dir_b = B.dir;
  const auto& ma = A.traj.metadata();
  const auto& mb = B.traj.metadata();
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
}

// The steps both runs wrote a frame at, in order.
std::vector<std::int64_t> common_steps(const Run& A, const Run& B) {
  std::vector<std::int64_t> steps;
  for (const auto& [step, k] : A.frame_of_step)
    if (B.frame_of_step.count(step)) steps.push_back(step);
  if (steps.empty())
    throw Error("RUN_A " + A.dir + " and RUN_B " + B.dir,
                fmt::format("share no frame: RUN_A's steps {}..{}, RUN_B's {}..{}", A.frame_of_step.begin()->first,
                            A.frame_of_step.rbegin()->first, B.frame_of_step.begin()->first,
                            B.frame_of_step.rbegin()->first),
                "runs that wrote frames at the same steps (the same dt and [output] every)");
  return steps;
}

// ---- geometry, scales, species roles (from RUN_A; same scene: identical in RUN_B)

struct MeasureSetup {
  DrumGeometry drum;
  Vec3d gravity{0, 0, -1};
  double omega = 0, start_time = 0;  // the drum's angular velocity (rad/s) and when it starts turning (s)
  std::vector<double> volumes, masses_a, masses_b;  // per species
  int small = -1, large = -1;                       // the species roles, -1 each without a pair
};

// Also sets c.r_min, c.v_scale and c.v_scale_what.
MeasureSetup measure_setup(const Run& A, const Run& B, Comparison& c) {
  const auto& sa = A.traj.species();
  const auto& sb = B.traj.species();
  const auto& d = *A.traj.drum();
  MeasureSetup ms;
  ms.drum = validated(DrumGeometry{d.center, d.axis, d.radius, d.length});
  if (auto g = gravity_from_scene(A.traj.metadata().scene)) ms.gravity = *g;
  const Vec3d& gravity = ms.gravity;
  const double g_abs = std::sqrt(gravity[0] * gravity[0] + gravity[1] * gravity[1] + gravity[2] * gravity[2]);
  double r_min = std::numeric_limits<double>::infinity();
  ms.volumes.resize(sa.size());
  ms.masses_a.resize(sa.size());
  ms.masses_b.resize(sb.size());
  for (std::size_t s = 0; s < sa.size(); ++s) {
    r_min = std::min(r_min, sa[s].bounding_radius);
    ms.volumes[s] = sa[s].volume();
    ms.masses_a[s] = sa[s].mass;
    ms.masses_b[s] = sb[s].mass;
  }
  if (!(r_min > 0)) throw Error("RUN_A " + A.dir + "/trajectory.h5:/species", "has no positive bounding radius");
  ms.omega = d.angular_velocity;
  ms.start_time = d.start_time;
  c.r_min = r_min;
  c.v_scale = ms.omega != 0 ? std::abs(ms.omega) * ms.drum.radius : std::sqrt(g_abs * ms.drum.radius);
  c.v_scale_what = ms.omega != 0 ? "drum wall speed |omega| R" : "sqrt(|g| R), the drum not turning";
  const SpeciesRoles roles = species_roles(ms.volumes);
  ms.small = roles.binary() ? roles.small : -1;
  ms.large = roles.binary() ? roles.large : -1;
  return ms;
}

// The statistical window: the second half of the common frames at or after the drum starts
// turning (all common frames when it never turns). Returns the index of its first frame.
std::size_t window_begin(const std::vector<std::int64_t>& steps, const Run& A, const MeasureSetup& ms) {
  std::vector<std::size_t> turning;
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (ms.omega == 0 || A.time_of_step.at(steps[i]) >= ms.start_time) turning.push_back(i);
  if (turning.empty())
    for (std::size_t i = 0; i < steps.size(); ++i) turning.push_back(i);
  return turning[turning.size() / 2];
}

// ---- early frames: per-particle divergence

Divergence frame_divergence(const io::TrajectoryFrame& fa, const io::TrajectoryFrame& fb, std::int64_t step,
                            double r_min, double v_scale) {
  Divergence dv;
  dv.step = step;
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
  return dv;
}

// Every common frame of both runs: its divergence and both runs' frame measures (with the
// Lacey cells of RUN_A's bed at the window's first frame, the same for every frame).
void measure_frames(const Run& A, const Run& B, const MeasureSetup& ms, const CompareOptions& opt, Comparison& c) {
  const unsigned fields = io::kId | io::kSpecies | io::kPosition | io::kVelocity;
  FrameMeasureOptions mo;
  mo.axial_bins = opt.axial_bins;
  {
    const io::TrajectoryFrame f = A.traj.read_frame(A.frame_of_step.at(c.steps[c.late_begin]), fields);
    mo.lacey = lacey_cells_for_bed(f.position, f.species, ms.volumes, ms.small, ms.large, ms.drum, ms.gravity);
  }
  for (std::size_t i = 0; i < c.steps.size(); ++i) {
    const io::TrajectoryFrame fa = A.traj.read_frame(A.frame_of_step.at(c.steps[i]), fields);
    const io::TrajectoryFrame fb = B.traj.read_frame(B.frame_of_step.at(c.steps[i]), fields);
    c.divergence.push_back(frame_divergence(fa, fb, c.steps[i], c.r_min, c.v_scale));
    c.per_a.push_back(
        measure_frame(fa.position, fa.velocity, fa.species, ms.masses_a, ms.small, ms.large, ms.drum, ms.gravity, mo));
    c.per_b.push_back(
        measure_frame(fb.position, fb.velocity, fb.species, ms.masses_b, ms.small, ms.large, ms.drum, ms.gravity, mo));
  }
}

template <class Pred>
std::ptrdiff_t first_frame_where(const std::vector<Divergence>& div, Pred pred) {
  for (std::size_t i = 0; i < div.size(); ++i)
    if (pred(div[i])) return std::ptrdiff_t(i);
  return -1;
}

// ---- late frames: time statistics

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

Check check(const Quantity& q, double k) {
  Check c{q.name, q.unit, q.floor_what, stats(q.a), stats(q.b), kNaN, kNaN, kNaN, "n/a"};
  if (c.a.n < 2 || c.b.n < 2) return c;
  c.difference = c.b.mean - c.a.mean;
  c.floor = q.floor_abs + q.floor_rel * std::max(std::abs(c.a.mean), std::abs(c.b.mean));
  c.tolerance = k * std::sqrt(c.a.std * c.a.std / c.a.n_eff + c.b.std * c.b.std / c.b.n_eff) + c.floor;
  c.verdict = std::abs(c.difference) <= c.tolerance ? "agree" : "DIFFER";
  return c;
}

// The checked quantities over the statistical window (frames late_begin onwards), each with
// its tolerance floor.
std::vector<Check> late_statistics(const Comparison& c, double sigmas) {
  Quantity q[] = {
      {"kinetic_energy", "J", "2 % of the larger mean", {}, {}, 0, 0.02},
      {"angle_of_repose", "deg", "1 degree", {}, {}, 1.0, 0},
      {"axial_segregation_ratio", "", "0.02", {}, {}, 0.02, 0},
      {"radial_segregation_index", "", "0.02", {}, {}, 0.02, 0},
      {"lacey_index", "", "0.02", {}, {}, 0.02, 0},
  };
  for (std::size_t i = c.late_begin; i < c.per_a.size(); ++i) {
    const FrameMeasures& x = c.per_a[i];
    const FrameMeasures& y = c.per_b[i];
    q[0].a.push_back(x.kinetic_energy), q[0].b.push_back(y.kinetic_energy);
    q[1].a.push_back(x.angle_deg), q[1].b.push_back(y.angle_deg);
    q[2].a.push_back(x.axial_ratio), q[2].b.push_back(y.axial_ratio);
    q[3].a.push_back(x.radial_index), q[3].b.push_back(y.radial_index);
    q[4].a.push_back(x.lacey), q[4].b.push_back(y.lacey);
  }
  std::vector<Check> checks;
  for (const auto& x : q) checks.push_back(check(x, sigmas));
  return checks;
}

}  // namespace

CompareResult compare_runs(const std::string& dir_a, const std::string& dir_b, const CompareOptions& opt) {
  if (opt.sigmas <= 0) throw Error("--sigmas", "is " + cnum(opt.sigmas), "> 0");
  if (opt.divergence_threshold <= 0)
    throw Error("--divergence-threshold", "is " + cnum(opt.divergence_threshold), "> 0 (a fraction of the smallest radius)");
  if (opt.axial_bins < 1) throw Error("--axial-bins", "is " + std::to_string(opt.axial_bins), ">= 1");
  const Run A = open_run(dir_a, "RUN_A");
  const Run B = open_run(dir_b, "RUN_B");

  Comparison c;
  c.scene_differences = scene_differences(A.traj.metadata().scene, B.traj.metadata().scene);
  check_comparable(A, B, c.scene_differences, opt);
  c.steps = common_steps(A, B);
  const MeasureSetup ms = measure_setup(A, B, c);
  c.late_begin = window_begin(c.steps, A, ms);
  measure_frames(A, B, ms, opt, c);
  c.checks = late_statistics(c, opt.sigmas);
  for (const auto& x : c.checks)
    if (x.verdict == "DIFFER") c.agree = false;
  c.first_div =
      first_frame_where(c.divergence, [&](const Divergence& x) { return x.max_pos > opt.divergence_threshold; });
  c.first_decor = first_frame_where(c.divergence, [&](const Divergence& x) { return x.rms_pos >= 1.0; });
  c.first_unmatched = first_frame_where(c.divergence, [&](const Divergence& x) { return x.unmatched > 0; });

  // ---- outputs
  const fs::path out_dir = opt.out_dir.empty() ? fs::path(dir_b) : fs::path(opt.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw Error("--out " + out_dir.string(), "cannot create the directory: " + ec.message(), "a writable location");
  CompareResult res;
  res.agree = c.agree;
  res.json_path = (out_dir / "compare.json").string();
  res.csv_path = (out_dir / "compare_frames.csv").string();
  detail::write_frames_csv(res.csv_path, A, B, c);
  detail::write_json(res.json_path, A, B, c, opt);
  if (opt.verbose) detail::print_report(A, B, c, opt, res);
  return res;
}

}  // namespace tumbler::analysis
