// `tumbler analyze` on an ensemble's output folder (analysis/analyze.hpp, analyze_ensemble):
// every member analysed as a run, then each measure across members.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/analyze.hpp"
#include "analysis/plotting.hpp"
#include "core/error.hpp"

namespace tumbler::analysis {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct MemberRow {
  int member = 0, set = 0, replica = 0;
  std::string seed;
  std::vector<std::string> values;  // the varied keys' values, as written
};

struct MembersTable {
  std::vector<std::string> keys;
  std::vector<MemberRow> rows;
};

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(line);
  while (std::getline(in, cur, ',')) out.push_back(cur);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

MembersTable read_members(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw Error(csv.string(), "cannot be read", "the members.csv an ensemble run writes");
  std::string line;
  std::getline(in, line);
  const auto head = split_csv(line);
  if (head.size() < 4 || head[0] != "member" || head[1] != "set" || head[2] != "replica" || head[3] != "seed")
    throw Error(csv.string(), "its header is not an ensemble's (member,set,replica,seed,...)", "the members.csv an ensemble run writes");
  MembersTable t;
  t.keys.assign(head.begin() + 4, head.end());
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const auto f = split_csv(line);
    if (f.size() != head.size()) throw Error(fmt::format("{}:{}", csv.string(), lineno), fmt::format("{} fields, the header has {}", f.size(), head.size()));
    MemberRow r;
    try {
      r.member = std::stoi(f[0]);
      r.set = std::stoi(f[1]);
      r.replica = std::stoi(f[2]);
    } catch (const std::exception&) {
      throw Error(fmt::format("{}:{}", csv.string(), lineno), "member, set and replica must be integers");
    }
    r.seed = f[3];
    r.values.assign(f.begin() + 4, f.end());
    t.rows.push_back(r);
  }
  if (t.rows.empty()) throw Error(csv.string(), "lists no members");
  return t;
}

// Mean of the finite values of v over the frames with time >= t_from.
double late_mean(const std::vector<double>& v, const std::vector<double>& t, double t_from) {
  double s = 0;
  int n = 0;
  for (std::size_t k = 0; k < v.size() && k < t.size(); ++k)
    if (t[k] >= t_from && std::isfinite(v[k])) { s += v[k]; ++n; }
  return n > 0 ? s / n : kNaN;
}

struct MeanSe {
  double mean = kNaN, se = kNaN;
  int n = 0;
};
// Mean and standard error (sample standard deviation / sqrt(n); NaN for n < 2) of the finite values.
MeanSe mean_se(const std::vector<double>& v) {
  MeanSe r;
  double s = 0;
  for (double x : v)
    if (std::isfinite(x)) { s += x; ++r.n; }
  if (r.n == 0) return r;
  r.mean = s / r.n;
  if (r.n < 2) return r;
  double q = 0;
  for (double x : v)
    if (std::isfinite(x)) q += (x - r.mean) * (x - r.mean);
  r.se = std::sqrt(q / (r.n - 1)) / std::sqrt(double(r.n));
  return r;
}

std::string num(double x) { return std::isfinite(x) ? fmt::format("{:.8g}", x) : std::string("nan"); }

// The measures, in column order.
struct Measure {
  const char* name;
  std::vector<double> RunSeries::*series;
};
const Measure kMeasures[] = {
    {"angle_of_repose_deg", &RunSeries::angle_all},
    {"radial_segregation_index", &RunSeries::radial_index},
    {"radial_segregation_floor", &RunSeries::radial_floor},
    {"radial_segregation_shared_disc", &RunSeries::radial_shared},
    {"radial_segregation_shared_disc_floor", &RunSeries::radial_shared_floor},
    {"axial_segregation_ratio", &RunSeries::axial_ratio},
    {"axial_segregation_floor", &RunSeries::axial_floor},
    {"lacey_index", &RunSeries::lacey},
};

}  // namespace

int analyze_ensemble(const std::string& dir_s, const AnalyzeOptions& opt) {
  const fs::path dir(dir_s);
  const MembersTable table = read_members(dir / "members.csv");
  std::vector<RunSeries> series(table.rows.size());
  AnalyzeOptions member_opt = opt;
  member_opt.plots = false;
  member_opt.verbose = false;
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    const fs::path mdir = dir / fmt::format("member_{:03d}", table.rows[k].member);
    if (!fs::exists(mdir / "trajectory.h5"))
      throw Error(mdir.string(), "has no trajectory.h5: the member has not run", "run the ensemble first (tumbler run SCENE --out " + dir_s + ")");
    analyze_run(mdir.string(), member_opt, &series[k]);
    if (opt.verbose) fmt::print("tumbler analyze: {} -> {}\n", mdir.filename().string(), (mdir / "analysis").string());
  }
  const fs::path out = dir / "ensemble_analysis";
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error(out.string(), "cannot create the directory: " + ec.message());
  auto open = [&](const char* name) {
    std::ofstream f(out / name);
    if (!f) throw Error((out / name).string(), "cannot be written");
    return f;
  };
  std::string keys_head;
  for (const auto& key : table.keys) keys_head += "," + key;

  // Per member: each measure's mean over the second half of its run.
  std::vector<std::vector<double>> late(table.rows.size());
  {
    std::ofstream f = open("ensemble_members.csv");
    f << "# each measure's mean over the frames of the run's second half (t >= t_end / 2), NaN frames left out\n";
    f << "member,set,replica,seed" << keys_head << ",t_end";
    for (const auto& m : kMeasures) f << "," << m.name;
    f << "\n";
    for (std::size_t k = 0; k < table.rows.size(); ++k) {
      const MemberRow& r = table.rows[k];
      const double t_end = series[k].time.empty() ? kNaN : series[k].time.back();
      f << r.member << "," << r.set << "," << r.replica << "," << r.seed;
      for (const auto& v : r.values) f << "," << v;
      f << "," << num(t_end);
      for (const auto& m : kMeasures) {
        late[k].push_back(late_mean(series[k].*m.series, series[k].time, 0.5 * t_end));
        f << "," << num(late[k].back());
      }
      f << "\n";
    }
  }
  // Per parameter set: mean and standard error over its replicas.
  std::map<int, std::vector<std::size_t>> sets;
  for (std::size_t k = 0; k < table.rows.size(); ++k) sets[table.rows[k].set].push_back(k);
  {
    std::ofstream f = open("ensemble_sets.csv");
    f << "# per parameter set: the members' second-half means, their mean and standard error (sd / sqrt(n); nan for one replica)\n";
    f << "set" << keys_head << ",replicas";
    for (const auto& m : kMeasures) f << "," << m.name << "_mean," << m.name << "_se";
    f << "\n";
    for (const auto& [s, members] : sets) {
      f << s;
      for (const auto& v : table.rows[members.front()].values) f << "," << v;
      f << "," << members.size();
      for (std::size_t q = 0; q < std::size(kMeasures); ++q) {
        std::vector<double> v;
        for (std::size_t k : members) v.push_back(late[k][q]);
        const MeanSe ms = mean_se(v);
        f << "," << num(ms.mean) << "," << num(ms.se);
      }
      f << "\n";
    }
  }
  // Per parameter set and frame: the series' mean and standard error over the replicas (the
  // frames the set's members all have).
  {
    std::ofstream f = open("ensemble_series.csv");
    f << "# per parameter set and frame: each measure's mean and standard error over the set's replicas\n";
    f << "set" << keys_head << ",frame,time_s,revolutions";
    for (const auto& m : kMeasures) f << "," << m.name << "_mean," << m.name << "_se";
    f << "\n";
    for (const auto& [s, members] : sets) {
      std::size_t frames = std::numeric_limits<std::size_t>::max();
      for (std::size_t k : members) frames = std::min(frames, series[k].time.size());
      for (std::size_t i = 0; i < frames; ++i) {
        f << s;
        for (const auto& v : table.rows[members.front()].values) f << "," << v;
        const RunSeries& first = series[members.front()];
        f << "," << i << "," << num(first.time[i]) << "," << num(first.revolutions[i]);
        for (const auto& m : kMeasures) {
          std::vector<double> v;
          for (std::size_t k : members) v.push_back((series[k].*m.series)[i]);
          const MeanSe ms = mean_se(v);
          f << "," << num(ms.mean) << "," << num(ms.se);
        }
        f << "\n";
      }
    }
  }
  if (opt.verbose)
    fmt::print("tumbler analyze: {} members in {} parameter set(s) -> {}\n", table.rows.size(), sets.size(), out.string());
  if (opt.plots) {
    const PlotResult pr = run_plot_script("plot_ensemble.py", {out.string()}, opt.source_dir, opt.python);
    if (!pr.ok) {
      if (opt.verbose) fmt::print(stderr, "tumbler analyze: warning: no ensemble plots: {}\n", pr.message);
    } else if (opt.verbose) {
      fmt::print("tumbler analyze: plots written by {}\n", pr.message);
    }
  }
  return 0;
}

}  // namespace tumbler::analysis
