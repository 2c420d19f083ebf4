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
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <fstream>
#include <iterator>
#include <vector>

#include "apps/commands.hpp"
#include "apps/driver/batch_runner.hpp"
#include "apps/driver/run_driver.hpp"
#include "core/comm.hpp"
#include "core/error.hpp"
#include "io/ensemble.hpp"
#include "io/scene_reader.hpp"

namespace tumbler::app {

namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
  if (!f) throw Error(p.string(), "cannot be written", "a writable output directory");
}

// The members as child processes of this program, `jobs` at a time, each `tumbler run` of the
// member's scene on one thread of the Serial backend (two small beds on two cores beat one bed
// on two threads: docs/performance.md), its output in member_NNN/console.txt. A stop request
// (SIGINT, SIGTERM) reaches the running members, which write their checkpoints; no new member
// starts. Returns 0, kExitUnstable (some member unstable), kExitInterrupted or kExitError.
int run_members_at_once(const RunOptions& o, const io::Ensemble& e, const std::vector<RunOptions>& runs, std::vector<std::string>& unstable) {
  std::error_code ec;
  const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw Error("--jobs", "cannot find this program (/proc/self/exe) to start the members", "--jobs 1");
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0;
  int worst = kExitOk;  // kExitInterrupted / kExitError once a member stopped or failed
  bool forwarded = false;
  while (next < runs.size() || !running.empty()) {
    const int sig = driver::stop_signal();
    if (sig != 0 && !forwarded) {
      for (const auto& [pid, k] : running) kill(pid, sig);
      forwarded = true;
    }
    while (running.size() < std::size_t(o.jobs) && next < runs.size() && sig == 0 && worst == kExitOk) {
      const std::size_t k = next++;
      const RunOptions& r = runs[k];
      std::vector<std::string> argv{self, "run", r.scene, "--out", r.out, "--backend", "serial", "--threads", "1", "--quiet"};
      if (!r.resume.empty()) { argv.push_back("--resume"); argv.push_back(r.resume); }
      if (o.stop_after >= 0) { argv.push_back("--stop-after"); argv.push_back(fmt::format("{}", o.stop_after)); }
      const std::string console = (fs::path(r.out) / "console.txt").string();
      const pid_t pid = fork();
      if (pid < 0) throw Error("--jobs", "cannot start a member process", "--jobs 1");
      if (pid == 0) {
        std::FILE* f = std::fopen(console.c_str(), "w");
        if (f) { dup2(fileno(f), 1); dup2(fileno(f), 2); }
        setenv("OMP_NUM_THREADS", "1", 1);
        std::vector<char*> args;
        for (auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
        args.push_back(nullptr);
        execv(self.c_str(), args.data());
        _exit(127);
      }
      running[pid] = k;
      fmt::print(stderr, "ensemble: started {} ({}), {} of {}\n", e.members[k].name(), e.members[k].describe(), k + 1, runs.size());
    }
    if (running.empty()) break;
    // Polled, so that a stop request sent to this process alone reaches the members at once.
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid == 0 || (pid < 0 && errno == EINTR)) {
      usleep(50000);
      continue;
    }
    if (pid < 0) throw Error("--jobs", std::string("waiting for the members failed: ") + std::strerror(errno));
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::size_t k = it->second;
    const io::EnsembleMember& m = e.members[k];
    running.erase(it);
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (rc == kExitOk) {
      fmt::print(stderr, "ensemble: {} finished\n", m.name());
    } else if (rc == kExitUnstable) {
      unstable.push_back(m.name() + " (" + m.describe() + ")");
      fmt::print(stderr, "ensemble: {} stopped by the stability guard (its run.log says where); the others go on\n", m.name());
    } else if (rc == kExitInterrupted || rc == 143) {
      fmt::print(stderr, "ensemble: {} stopped with a checkpoint\n", m.name());
      if (worst == kExitOk) worst = rc;
    } else {
      fmt::print(stderr, "ensemble: {} failed (exit {}); {} says why\n", m.name(), rc, (fs::path(runs[k].out) / "console.txt").string());
      worst = kExitError;
    }
  }
  if (worst != kExitOk) return worst;
  if (driver::stop_signal() != 0) return driver::stop_signal() == SIGTERM ? 143 : kExitInterrupted;
  return unstable.empty() ? kExitOk : kExitUnstable;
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
    std::ifstream csv(fs::path(out) / "members.csv", std::ios::binary);
    const std::string before((std::istreambuf_iterator<char>(csv)), {});
    if (before != io::ensemble_members_csv(e))
      throw Error("--resume " + o.resume, "its members.csv lists other members than " + o.scene + " makes",
                  "resume with the ensemble scene the run was started with");
  }
  if (out.empty()) throw Error("--out", "no output directory given", "a directory to create or reuse, e.g. --out runs/sweep");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error("--out " + out, "cannot be created: " + ec.message(), "a path under a directory you can write to");
  write_text(fs::path(out) / "members.csv", io::ensemble_members_csv(e));
  // Each member's folder, scene and (on a resume) checkpoint.
  std::vector<RunOptions> runs;
  for (const io::EnsembleMember& m : e.members) {
    const fs::path dir = fs::path(out) / m.name();
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string(), "cannot be created: " + ec.message(), "a writable output directory");
    const fs::path scene = dir / "scene.toml";
    const fs::path ckpt = dir / "checkpoint.h5";
    RunOptions mo = o;
    mo.scene = scene.string();
    mo.out = dir.string();
    mo.resume = (!o.resume.empty() && fs::exists(ckpt)) ? ckpt.string() : std::string();
    if (mo.resume.empty() || !fs::exists(scene)) write_text(scene, m.scene_text);
    runs.push_back(mo);
  }
  std::vector<std::string> unstable;
  const auto stopped = [&](const io::EnsembleMember& m) {
    fmt::print(stderr, "ensemble: stopped at {}; resume the ensemble with: tumbler run {} --resume {}\n", m.name(), o.scene, out);
  };
  if (o.batch) {
    fmt::print(stderr, "ensemble {}: {} members as one batch ({} backend), into {}\n", o.scene, e.members.size(),
               o.backend.empty() ? "default" : o.backend, out);
    std::vector<driver::BatchMember> batch;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      RunOptions r = runs[k];
      r.quiet = true;
      batch.push_back({r, e.members[k].name(), -1});
    }
    const int rc = driver::run_batch(batch, o.backend, o.quiet);
    for (std::size_t k = 0; k < batch.size(); ++k)
      if (batch[k].exit_code == kExitUnstable) unstable.push_back(e.members[k].name() + " (" + e.members[k].describe() + ")");
    if (rc != kExitOk && rc != kExitUnstable) {
      fmt::print(stderr, "ensemble: stopped; resume the ensemble with: tumbler run {} --batch --resume {}\n", o.scene, out);
      return rc;
    }
  } else if (o.jobs > 1) {
    fmt::print(stderr, "ensemble {}: {} members, {} at a time (each a process on one Serial thread; its output in member_NNN/console.txt), into {}\n",
               o.scene, e.members.size(), o.jobs, out);
    const int rc = run_members_at_once(o, e, runs, unstable);
    if (rc != kExitOk && rc != kExitUnstable) {
      fmt::print(stderr, "ensemble: stopped; resume the ensemble with: tumbler run {} --resume {}\n", o.scene, out);
      return rc;
    }
  } else {
    fmt::print(stderr, "ensemble {}: {} members, one after another, into {}\n", o.scene, e.members.size(), out);
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const io::EnsembleMember& m = e.members[k];
      fmt::print(stderr, "ensemble: {} of {}: {} ({})\n", m.index + 1, e.members.size(), m.name(), m.describe());
      driver::RunDriver run(runs[k]);
      const int rc = run.run();
      if (rc == kExitUnstable) {
        unstable.push_back(m.name() + " (" + m.describe() + ")");
        fmt::print(stderr, "ensemble: {} stopped by the stability guard (its run.log says where); the others go on\n", m.name());
      } else if (rc != kExitOk) {
        stopped(m);
        return rc;
      }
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
  const io::Ensemble ensemble = io::expand_ensemble(io::read_scene_text(o.scene), o.scene);
  if (ensemble.enabled && o.batch && o.jobs > 1)
    throw Error("--batch --jobs " + std::to_string(o.jobs), "a batch is one process", "--batch (one store for all members) or --jobs J (J processes)");
  if (world()->size() > 1 && (ensemble.enabled || o.batch || o.jobs > 1))
    throw Error(o.scene, "an ensemble runs its members on one rank each (--jobs) or as one batch (--batch), not under mpirun",
                "tumbler run without mpirun for an ensemble; mpirun -np P tumbler run for one scene");
  if (ensemble.enabled) return run_ensemble(o, ensemble);
  if (o.batch)
    throw Error("--batch", o.scene + " is one scene, not an ensemble", "--batch with an [ensemble] scene (docs/scenes.md)");
  if (o.jobs > 1)
    throw Error("--jobs " + std::to_string(o.jobs), o.scene + " is one scene, not an ensemble",
                "--jobs with an [ensemble] scene (docs/scenes.md); the threads of one run: --threads");
  if (!o.resume.empty() && fs::is_directory(o.resume))
    throw Error("--resume " + o.resume, "is a folder", "the checkpoint file of the run, e.g. " + (fs::path(o.resume) / "checkpoint.h5").string());
  driver::RunDriver run(o);
  return run.run();
}

}  // namespace tumbler::app
