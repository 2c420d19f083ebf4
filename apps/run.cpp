// tumbler run: a scene from start (or a checkpoint) to its end time through the run driver
// (apps/driver/run_driver.hpp): live progress line, log, trajectory frames, periodic atomic
// checkpoints, the stability guard and clean stops on SIGINT/SIGTERM.
//
// An ensemble scene ([ensemble], io/ensemble.hpp) runs its members one after another, each into
// its own folder OUT/member_NNN with its own scene.toml (which also runs alone), beside
// OUT/members.csv. A member the stability guard stops is reported and the others go on; a
// stop (SIGINT, SIGTERM, --stop-after) ends the ensemble with the member's checkpoint, and
// `--resume OUT` continues it: members with a checkpoint resume from it (a finished one to no
// effect), the others start.
#include <fmt/core.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "apps/commands.hpp"
#include "apps/driver/run_driver.hpp"
#include "core/error.hpp"
#include "io/ensemble.hpp"

namespace tumbler::app {

namespace fs = std::filesystem;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the scene file", "the path of a readable TOML scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
  if (!f) throw Error(p.string(), "cannot be written", "a writable output directory");
}

int run_ensemble(const RunOptions& o, const io::Ensemble& e) {
  std::string out = o.out;
  if (!o.resume.empty()) {
    if (!fs::is_directory(o.resume))
      throw Error("--resume " + o.resume, "an ensemble resumes from its output folder, not from one checkpoint",
                  "the folder of the ensemble's earlier run (it holds members.csv and member_NNN/)");
    if (!out.empty() && fs::weakly_canonical(out) != fs::weakly_canonical(o.resume))
      throw Error("--out " + out, "differs from the folder resumed", "--out as --resume, or no --out");
    out = o.resume;
    if (!fs::exists(fs::path(out) / "members.csv"))
      throw Error("--resume " + o.resume, "holds no members.csv: not an ensemble's output folder", "the folder an ensemble run wrote");
    const std::string before = read_text((fs::path(out) / "members.csv").string());
    if (before != io::ensemble_members_csv(e))
      throw Error("--resume " + o.resume, "its members.csv lists other members than " + o.scene + " makes",
                  "resume with the ensemble scene the run was started with");
  }
  if (out.empty()) throw Error("--out", "no output directory given", "a directory to create or reuse, e.g. --out runs/sweep");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error("--out " + out, "cannot be created: " + ec.message(), "a path under a directory you can write to");
  write_text(fs::path(out) / "members.csv", io::ensemble_members_csv(e));
  fmt::print(stderr, "ensemble {}: {} members, one after another, into {}\n", o.scene, e.members.size(), out);
  std::vector<std::string> unstable;
  for (const io::EnsembleMember& m : e.members) {
    const fs::path dir = fs::path(out) / m.name();
    fs::create_directories(dir, ec);
    if (ec) throw Error((dir).string(), "cannot be created: " + ec.message(), "a writable output directory");
    const fs::path scene = dir / "scene.toml";
    const fs::path ckpt = dir / "checkpoint.h5";
    RunOptions mo = o;
    mo.scene = scene.string();
    mo.out = dir.string();
    mo.resume = (!o.resume.empty() && fs::exists(ckpt)) ? ckpt.string() : std::string();
    if (mo.resume.empty() || !fs::exists(scene)) write_text(scene, m.scene_text);
    fmt::print(stderr, "ensemble: {} of {}: {} ({})\n", m.index + 1, e.members.size(), m.name(), m.describe());
    driver::RunDriver run(mo);
    const int rc = run.run();
    if (rc == kExitUnstable) {
      unstable.push_back(m.name() + " (" + m.describe() + ")");
      fmt::print(stderr, "ensemble: {} stopped by the stability guard (its run.log says where); the others go on\n", m.name());
    } else if (rc != kExitOk) {
      fmt::print(stderr, "ensemble: stopped at {}; resume the ensemble with: tumbler run {} --resume {}\n", m.name(), o.scene, out);
      return rc;
    }
  }
  if (!unstable.empty()) {
    fmt::print(stderr, "ensemble: {} of {} members finished; unstable:\n", e.members.size() - unstable.size(), e.members.size());
    for (const auto& u : unstable) fmt::print(stderr, "  {}\n", u);
    return kExitUnstable;
  }
  fmt::print(stderr, "ensemble: all {} members finished in {}\n", e.members.size(), out);
  return kExitOk;
}

}  // namespace

int cmd_run(const RunOptions& o) {
  // From here on SIGINT/SIGTERM only set a flag: the driver writes a checkpoint and stops.
  driver::install_stop_signals();
  const std::string text = read_text(o.scene);
  if (io::has_ensemble(text, o.scene)) return run_ensemble(o, io::expand_ensemble(text, o.scene));
  if (!o.resume.empty() && fs::is_directory(o.resume))
    throw Error("--resume " + o.resume, "is a folder", "the checkpoint file of the run, e.g. " + (fs::path(o.resume) / "checkpoint.h5").string());
  driver::RunDriver run(o);
  return run.run();
}

}  // namespace tumbler::app
