// The reports of `tumbler compare` (analysis/detail/comparison.hpp): compare_frames.csv (one
// row per common frame), compare.json (everything measured) and the table on stdout.
#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "analysis/detail/comparison.hpp"
#include "core/error.hpp"

namespace tumbler::analysis::detail {

std::string cnum(double v) {
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

namespace {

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

std::string short_num(double v) {
  if (!std::isfinite(v)) return "n/a";
  return fmt::format("{:.4g}", v);
}

// {"step": .., "time": ..} of common frame i, or null for i < 0.
std::string frame_ref(const std::vector<Divergence>& div, std::ptrdiff_t i) {
  if (i < 0) return "null";
  return fmt::format("{{\"step\": {}, \"time\": {}}}", div[i].step, jnum(div[i].time));
}

std::string run_json(const Run& r) {
  const auto& m = r.traj.metadata();
  return fmt::format(
      "{{\"dir\": {}, \"backend\": {}, \"precision\": {}, \"code_version\": {}, \"kokkos_version\": {}, \"dt\": {}, "
      "\"frames\": {}}}",
      jstr(r.dir), jstr(m.backend), jstr(m.precision), jstr(m.code_version), jstr(m.kokkos_version), jnum(m.dt),
      r.frame_of_step.size());
}

// "divergence": the scales, the first frames of note, and every common frame.
void write_json_divergence(std::ostream& j, const Comparison& c, const CompareOptions& opt) {
  const auto& div = c.divergence;
  j << "  \"divergence\": {\n    \"length_scale_m\": " << jnum(c.r_min)
    << ", \"length_scale\": \"smallest bounding radius\",\n    \"velocity_scale_m_s\": " << jnum(c.v_scale)
    << ", \"velocity_scale\": " << jstr(c.v_scale_what) << ",\n    \"threshold\": " << jnum(opt.divergence_threshold)
    << ",\n    \"first_above_threshold\": " << frame_ref(div, c.first_div)
    << ",\n    \"first_decorrelated\": " << frame_ref(div, c.first_decor)
    << ",\n    \"first_unmatched\": " << frame_ref(div, c.first_unmatched) << ",\n    \"frames\": [\n";
  for (std::size_t i = 0; i < div.size(); ++i) {
    const auto& x = div[i];
    j << fmt::format(
        "      {{\"step\": {}, \"time\": {}, \"matched\": {}, \"unmatched\": {}, \"max_position\": {}, "
        "\"rms_position\": {}, \"max_velocity\": {}, \"rms_velocity\": {}}}{}\n",
        x.step, jnum(x.time), x.matched, x.unmatched, jnum(x.max_pos), jnum(x.rms_pos), jnum(x.max_vel),
        jnum(x.rms_vel), i + 1 < div.size() ? "," : "");
  }
  j << "    ]\n  },\n";
}

// "statistics": the window and every checked quantity.
void write_json_statistics(std::ostream& j, const Comparison& c, const CompareOptions& opt) {
  const auto& steps = c.steps;
  const auto& div = c.divergence;
  j << "  \"statistics\": {\n    \"window\": {\"first_step\": " << steps[c.late_begin]
    << ", \"last_step\": " << steps.back() << ", \"t_start\": " << jnum(div[c.late_begin].time)
    << ", \"t_end\": " << jnum(div.back().time) << ", \"frames\": " << (steps.size() - c.late_begin)
    << "},\n    \"sigmas\": " << jnum(opt.sigmas) << ",\n    \"quantities\": [\n";
  for (std::size_t i = 0; i < c.checks.size(); ++i) {
    const auto& q = c.checks[i];
    j << fmt::format(
        "      {{\"name\": {}, \"unit\": {}, \"mean_a\": {}, \"mean_b\": {}, \"std_a\": {}, \"std_b\": {}, "
        "\"n_eff_a\": {}, \"n_eff_b\": {}, \"difference\": {}, \"floor\": {}, \"floor_rule\": {}, "
        "\"tolerance\": {}, \"verdict\": {}}}{}\n",
        jstr(q.name), jstr(q.unit), jnum(q.a.mean), jnum(q.b.mean), jnum(q.a.std), jnum(q.b.std), jnum(q.a.n_eff),
        jnum(q.b.n_eff), jnum(q.difference), jnum(q.floor), jstr(q.floor_what), jnum(q.tolerance), jstr(q.verdict),
        i + 1 < c.checks.size() ? "," : "");
  }
  j << "    ]\n  },\n";
}

// The divergence table: the early frames, then every frame up to the first above the
// threshold, then a sparse tail; and what the first frames of note were.
void print_divergence(const Comparison& c, const CompareOptions& opt) {
  const auto& div = c.divergence;
  const std::ptrdiff_t first_div = c.first_div, first_decor = c.first_decor;
  fmt::print(
      "\nDivergence over {} common frames (matched by persistent id; position / smallest radius {:.4g} m, "
      "velocity / {} {:.4g} m/s)\n",
      c.steps.size(), c.r_min, c.v_scale_what, c.v_scale);
  fmt::print("  {:>9} {:>9} {:>7} {:>11} {:>11} {:>11} {:>11}\n", "step", "time_s", "matched", "max_dx", "rms_dx",
             "max_dv", "rms_dv");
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
    fmt::print(
        "  first frame above {:g} of the smallest radius: step {} (t = {:.4g} s); runs decorrelated "
        "(rms >= 1 radius): {}\n  (divergence is expected: contacts amplify round-off; only the "
        "statistics below are checked)\n",
        opt.divergence_threshold, div[first_div].step, div[first_div].time,
        first_decor < 0 ? std::string("never")
                        : fmt::format("step {} (t = {:.4g} s)", div[first_decor].step, div[first_decor].time));
  if (c.first_unmatched >= 0)
    fmt::print("  particles present in one run only from step {} (insertion or removal differs)\n",
               div[c.first_unmatched].step);
}

void print_statistics(const Comparison& c, const CompareOptions& opt) {
  const auto& div = c.divergence;
  fmt::print(
      "\nStatistics over {} frames, t = {:.4g} .. {:.4g} s (tolerance = {:g} sqrt(s_A^2/n_A + s_B^2/n_B) + "
      "floor, n = effective samples)\n",
      c.steps.size() - c.late_begin, div[c.late_begin].time, div.back().time, opt.sigmas);
  fmt::print("  {:<26} {:>11} {:>11} {:>11} {:>11} {:>6}\n", "quantity", "run A", "run B", "difference", "tolerance",
             "verdict");
  for (const auto& q : c.checks)
    fmt::print("  {:<26} {:>11} {:>11} {:>11} {:>11} {:>6}\n", q.name + (q.unit.empty() ? "" : " (" + q.unit + ")"),
               short_num(q.a.mean), short_num(q.b.mean), short_num(q.difference), short_num(q.tolerance), q.verdict);
}

}  // namespace

void write_frames_csv(const std::string& path, const Run& a_run, const Run& b_run, const Comparison& c) {
  const auto& ma = a_run.traj.metadata();
  const auto& mb = b_run.traj.metadata();
  std::ofstream out(path);
  if (!out) throw Error(path, "cannot create the CSV file", "a writable location");
  out << "# tumbler compare: RUN_A " << a_run.dir << " (" << ma.backend << ", " << ma.precision << "), RUN_B "
      << b_run.dir << " (" << mb.backend << ", " << mb.precision << ")\n";
  out << "# position differences / smallest bounding radius " << cnum(c.r_min) << " m; velocity differences / "
      << c.v_scale_what << " = " << cnum(c.v_scale) << " m/s; in_window: frame in the statistical window\n";
  out << "step,time_s,matched,unmatched,max_position,rms_position,max_velocity,rms_velocity,in_window,"
         "kinetic_energy_a,kinetic_energy_b,angle_a,angle_b,axial_ratio_a,axial_ratio_b,radial_index_a,"
         "radial_index_b,lacey_a,lacey_b\n";
  for (std::size_t i = 0; i < c.divergence.size(); ++i) {
    const auto& x = c.divergence[i];
    const auto& a = c.per_a[i];
    const auto& b = c.per_b[i];
    out << x.step << ',' << cnum(x.time) << ',' << x.matched << ',' << x.unmatched << ',' << cnum(x.max_pos) << ','
        << cnum(x.rms_pos) << ',' << cnum(x.max_vel) << ',' << cnum(x.rms_vel) << ',' << (i >= c.late_begin ? 1 : 0)
        << ',' << cnum(a.kinetic_energy) << ',' << cnum(b.kinetic_energy) << ',' << cnum(a.angle_deg) << ','
        << cnum(b.angle_deg) << ',' << cnum(a.axial_ratio) << ',' << cnum(b.axial_ratio) << ',' << cnum(a.radial_index)
        << ',' << cnum(b.radial_index) << ',' << cnum(a.lacey) << ',' << cnum(b.lacey) << '\n';
  }
  out.close();
  if (!out) throw Error(path, "could not be written completely");
}

void write_json(const std::string& path, const Run& a, const Run& b, const Comparison& c, const CompareOptions& opt) {
  const auto& diffs = c.scene_differences;
  std::ofstream j(path);
  if (!j) throw Error(path, "cannot create the file", "a writable location");
  j << "{\n  \"run_a\": " << run_json(a) << ",\n  \"run_b\": " << run_json(b) << ",\n";
  j << "  \"same_scene\": " << (diffs.empty() ? "true" : "false") << ",\n  \"scene_differences\": [";
  for (std::size_t i = 0; i < diffs.size(); ++i) j << (i ? ", " : "") << jstr(diffs[i]);
  j << "],\n  \"common_frames\": " << c.steps.size() << ",\n";
  write_json_divergence(j, c, opt);
  write_json_statistics(j, c, opt);
  j << "  \"agree\": " << (c.agree ? "true" : "false") << "\n}\n";
  j.close();
  if (!j) throw Error(path, "could not be written completely");
}

void print_report(const Run& a, const Run& b, const Comparison& c, const CompareOptions& opt,
                  const CompareResult& res) {
  const auto& ma = a.traj.metadata();
  const auto& mb = b.traj.metadata();
  fmt::print(
      "tumbler compare\n  RUN_A {}: {} backend, {}, dt {} s, {} frames\n  RUN_B {}: {} backend, {}, dt {} s, {} "
      "frames\n",
      a.dir, ma.backend, ma.precision, ma.dt, a.frame_of_step.size(), b.dir, mb.backend, mb.precision, mb.dt,
      b.frame_of_step.size());
  if (!c.scene_differences.empty()) {
    fmt::print("  different scenes (--allow-different-scenes):\n");
    for (const auto& x : c.scene_differences) fmt::print("    {}\n", x);
  }
  print_divergence(c, opt);
  print_statistics(c, opt);
  fmt::print(
      "\n{}: {}\n  wrote {} and {}\n", c.agree ? "AGREE" : "DIFFER",
      c.agree ? "every statistical check agrees within its tolerance" : "a statistical check is outside its tolerance",
      res.json_path, res.csv_path);
}

}  // namespace tumbler::analysis::detail
