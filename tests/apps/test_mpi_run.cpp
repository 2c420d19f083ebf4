// `mpirun -np P tumbler run` end to end (a build with MPI; skipped without): the test drum of
// tests/apps/compare_drum.toml on 1, 2 and 4 ranks writes one trajectory each that `tumbler
// compare` finds consistent; a run stopped on 2 ranks resumes on 3 and on 1; an unstable run on 3
// ranks stops every rank with exit 3 and one report; a rank killed with SIGKILL takes the run
// down, and its last checkpoint resumes on 2 ranks; Ctrl-C stops every rank with one checkpoint.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "io/checkpoint.hpp"
#include "io/trajectory_reader.hpp"
#include "tumbler_cli.hpp"

namespace fs = std::filesystem;

namespace tumbler {
namespace {

#ifdef TUMBLER_MPIEXEC
const std::string kMpi = std::string("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 OMP_NUM_THREADS=1 ") +
                         TUMBLER_MPIEXEC + " -n ";
#define NEEDS_MPI()
#else
#define TUMBLER_MPIEXEC "mpiexec"  // never run: every test skips
const std::string kMpi;
#define NEEDS_MPI() GTEST_SKIP() << "this build has no MPI"
#endif

const std::string kScene = std::string(TUMBLER_SOURCE_DIR) + "/tests/apps/compare_drum.toml";

test::Result sh(const std::string& cmd) {
  test::Result r{0, ""};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) r.out += buf;
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

test::Result mpirun(int ranks, const std::string& args) { return sh(kMpi + std::to_string(ranks) + " " + TUMBLER_EXE + " " + args); }

// The scene with another end time and dt (and checkpoints every `ckpt` s when > 0).
std::string scene_with(const fs::path& dir, const std::string& name, double end_time, double dt = 4.5e-5, double ckpt = 0) {
  std::ifstream in(kScene);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  s = std::regex_replace(s, std::regex("end_time = 1.4"), "end_time = " + std::to_string(end_time));
  s = std::regex_replace(s, std::regex("dt = 4.5e-5"), "dt = " + std::to_string(dt));
  if (ckpt > 0) s = std::regex_replace(s, std::regex("\\[checkpoint\\]\nenabled = false"), "[checkpoint]\nevery = " + std::to_string(ckpt));
  const fs::path p = dir / name;
  std::ofstream(p) << s;
  return p.string();
}

// mpirun -n RANKS tumbler ARGS started in the background (its output into LOG); the pid of mpirun.
pid_t spawn_mpirun(int ranks, const std::string& args, const fs::path& log) {
  const std::string cmd = "exec env " + kMpi.substr(0, kMpi.find(TUMBLER_MPIEXEC)) + TUMBLER_MPIEXEC + " -n " + std::to_string(ranks) + " " +
                          TUMBLER_EXE + " " + args + " > " + log.string() + " 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits up to `seconds` for pid to end (then kills it); its exit code, or -1 if it had to be killed.
int wait_for(pid_t pid, int seconds) {
  int status = 0;
  for (int k = 0; k < 10 * seconds; ++k) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

// Every frame of a trajectory holds each of the scene's ids once, in order.
void expect_every_id_once(const fs::path& traj, std::size_t n) {
  const io::Trajectory t = io::open_trajectory(traj.string());
  ASSERT_GT(t.frame_count(), 1);
  for (std::int64_t k = 0; k < t.frame_count(); ++k) {
    const io::TrajectoryFrame f = t.read_frame(k, io::kId);
    ASSERT_EQ(f.id.size(), n) << "t = " << f.time;
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(f.id[i], std::int64_t(i)) << "t = " << f.time;
  }
}

// On the Serial backend, and on OpenMP (one thread a rank: the ranks share two cores).
class MpiRunBackends : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Backends, MpiRunBackends, ::testing::Values("serial", "openmp"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

TEST_P(MpiRunBackends, DrumOnOneTwoAndFourRanksAgrees) {
  NEEDS_MPI();
  const std::string backend = GetParam();
  const fs::path d = test::fresh_dir("mpi", "agree_" + backend);
  const test::Result one = test::run_tumbler("run " + kScene + " --out " + (d / "r1").string() + " -b " + backend + " -q");
  ASSERT_EQ(one.rc, 0) << one.out;
  for (int p : {2, 4}) {
    const fs::path out = d / ("r" + std::to_string(p));
    const test::Result r = mpirun(p, "run " + kScene + " --out " + out.string() + " -b " + backend + " -q");
    ASSERT_EQ(r.rc, 0) << r.out;
    // One report for the run, not one per rank.
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), std::count(one.out.begin(), one.out.end(), '\n')) << r.out;
    EXPECT_NE(r.out.find("0 lost"), std::string::npos) << r.out;
    std::ifstream log(out / "run.log");
    std::stringstream ls;
    ls << log.rdbuf();
    EXPECT_NE(ls.str().find("ranks: " + std::to_string(p) + " ranks"), std::string::npos) << ls.str();
    expect_every_id_once(out / "trajectory.h5", 300);
    // Insertion places the same particles with the same ids on any rank count: the first frame
    // (after the first batch) is the one-rank run's, bit for bit.
    {
      const io::TrajectoryFrame a = io::open_trajectory((d / "r1" / "trajectory.h5").string()).read_frame(0);
      const io::TrajectoryFrame b = io::open_trajectory((out / "trajectory.h5").string()).read_frame(0);
      ASSERT_EQ(a.id, b.id);
      EXPECT_EQ(a.position, b.position);
      EXPECT_EQ(a.species, b.species);
    }
    const test::Result c = test::run_tumbler("compare " + (d / "r1").string() + " " + out.string());
    EXPECT_EQ(c.rc, 0) << c.out;
  }
  fs::remove_all(d);
}

TEST(MpiRun, CheckpointOfTwoRanksResumesOnThreeAndOnOne) {
  NEEDS_MPI();
  const fs::path d = test::fresh_dir("mpi", "resume");
  const std::string half = scene_with(d, "drum.toml", 0.5, 4.5e-5, 0.25);
  const std::string full = scene_with(d, "drum_full.toml", 0.8, 4.5e-5, 0.25);
  fs::copy_file(full, d / "drum_full_copy.toml");
  const test::Result a = mpirun(2, "run " + half + " --out " + (d / "a").string() + " -b serial -q");
  ASSERT_EQ(a.rc, 0) << a.out;
  // The same scene text but the end time: copy the 2-rank output and resume it twice.
  fs::copy(d / "a", d / "b", fs::copy_options::recursive);
  fs::rename(full, half);  // the scene file the run was started with, now ending at 0.8 s
  const test::Result on3 = mpirun(3, "run " + half + " --out " + (d / "a").string() + " --resume " + (d / "a" / "checkpoint.h5").string() + " -b serial -q");
  ASSERT_EQ(on3.rc, 0) << on3.out;
  const test::Result on1 = test::run_tumbler("run " + half + " --out " + (d / "b").string() + " --resume " + (d / "b" / "checkpoint.h5").string() + " -b serial -q");
  ASSERT_EQ(on1.rc, 0) << on1.out;
  for (const char* r : {"a", "b"}) {
    const RunState end = io::read_checkpoint((d / r / "checkpoint.h5").string());
    EXPECT_NEAR(end.time, 0.8, 4.5e-5) << r;  // the end time to the nearest step
    EXPECT_EQ(end.particles.n, 300u) << r;
    expect_every_id_once(d / r / "trajectory.h5", 300);
  }
  // Both continuations start from the same state: their first frames after the resume agree to
  // well within a radius (they diverge later, by round-off amplified).
  const io::Trajectory ta = io::open_trajectory((d / "a" / "trajectory.h5").string());
  const io::Trajectory tb = io::open_trajectory((d / "b" / "trajectory.h5").string());
  ASSERT_EQ(ta.frame_count(), tb.frame_count());
  const std::int64_t k = 52;  // t = 0.52 s, two frames after the resume at 0.5 s
  ASSERT_LT(k, ta.frame_count());
  const io::TrajectoryFrame fa = ta.read_frame(k), fb = tb.read_frame(k);
  ASSERT_EQ(fa.id, fb.id);
  double gap = 0;
  for (std::size_t i = 0; i < fa.position.size(); ++i)
    for (int c = 0; c < 3; ++c) gap = std::max(gap, std::abs(fa.position[i][std::size_t(c)] - fb.position[i][std::size_t(c)]));
  EXPECT_LT(gap, 1e-6);
  fs::remove_all(d);
}

TEST(MpiRun, UnstableRunStopsEveryRankWithOneReport) {
  NEEDS_MPI();
  const fs::path d = test::fresh_dir("mpi", "unstable");
  const std::string bad = scene_with(d, "bad.toml", 0.4, 1.2e-3);
  const auto t0 = std::chrono::steady_clock::now();
  const test::Result r = mpirun(3, "run " + bad + " --out " + (d / "o").string() + " -b serial -q");
  EXPECT_EQ(r.rc, 3) << r.out;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 120.0);
  std::size_t reports = 0;
  for (std::size_t at = r.out.find("is unstable"); at != std::string::npos; at = r.out.find("is unstable", at + 1)) ++reports;
  EXPECT_EQ(reports, 1u) << r.out;
  EXPECT_TRUE(fs::exists(d / "o" / "last_good.h5"));
  fs::remove_all(d);
}

TEST(MpiRun, KilledRankEndsTheRunAndItsCheckpointResumes) {
  NEEDS_MPI();
  const fs::path d = test::fresh_dir("mpi", "kill");
  const std::string s = scene_with(d, "drum.toml", 1.0, 4.5e-5, 0.1);
  const pid_t pid = spawn_mpirun(3, "run " + s + " --out " + (d / "o").string() + " -b serial -q", d / "mpirun.txt");
  ASSERT_GT(pid, 0);
  // Until the second checkpoint is written (t = 0.2 s), then SIGKILL to one rank.
  const auto t0 = std::chrono::steady_clock::now();
  bool ready = false;
  while (!ready && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::ifstream log(d / "o" / "run.log");
    std::stringstream ls;
    ls << log.rdbuf();
    ready = ls.str().find("checkpoint (periodic) at t = 0.2") != std::string::npos;
  }
  ASSERT_TRUE(ready);
  const test::Result kids = sh("pgrep -P " + std::to_string(pid) + " -f 'tumbler run'");
  ASSERT_FALSE(kids.out.empty()) << "no rank found under mpirun " << pid;
  const int victim = std::stoi(kids.out);
  kill(victim, SIGKILL);
  const int rc = wait_for(pid, 60);
  ASSERT_NE(rc, -1) << "mpirun did not end within 60 s of a rank's death";
  EXPECT_NE(rc, 0);
  const RunState at_kill = io::read_checkpoint((d / "o" / "checkpoint.h5").string());
  EXPECT_GE(at_kill.time, 0.2 - 1e-9);
  const test::Result r = mpirun(2, "run " + s + " --out " + (d / "o").string() + " --resume " + (d / "o" / "checkpoint.h5").string() + " -b serial -q");
  ASSERT_EQ(r.rc, 0) << r.out;
  const RunState end = io::read_checkpoint((d / "o" / "checkpoint.h5").string());
  EXPECT_NEAR(end.time, 1.0, 4.5e-5);
  EXPECT_EQ(end.particles.n, 300u);
  fs::remove_all(d);
}

// A bed given by [initial_state] (the last frame of a one-rank pour) restarts on 2 ranks as on
// one: the same first frame, then round-off (measured 3e-14 m after 0.1 s, 6e-11 m after 0.3 s,
// in a 4 cm drum of 2.5 mm beads).
TEST(MpiRun, InitialStateRestartsOnTwoRanksAsOnOne) {
  NEEDS_MPI();
  const fs::path d = test::fresh_dir("mpi", "initial");
  const test::Result pour = test::run_tumbler("run " + kScene + " --out " + (d / "pour").string() + " -b serial -q");
  ASSERT_EQ(pour.rc, 0) << pour.out;
  std::ifstream in(kScene);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = std::regex_replace(ss.str(), std::regex("\\[insertion\\]\nregion = [^\n]*\ntotal_count = 300\n"),
                                     "[initial_state]\nfile = \"" + (d / "pour" / "trajectory.h5").string() + "\"\n");
  s = std::regex_replace(s, std::regex("end_time = 1.4"), "end_time = 0.1");
  s = std::regex_replace(s, std::regex("mass_fraction = 0.5\n"), "");
  ASSERT_NE(s.find("[initial_state]"), std::string::npos);
  std::ofstream(d / "restart.toml") << s;
  const std::string scene = (d / "restart.toml").string();
  const test::Result one = test::run_tumbler("run " + scene + " --out " + (d / "r1").string() + " -b serial -q");
  ASSERT_EQ(one.rc, 0) << one.out;
  const test::Result two = mpirun(2, "run " + scene + " --out " + (d / "r2").string() + " -b serial -q");
  ASSERT_EQ(two.rc, 0) << two.out;
  const io::Trajectory ta = io::open_trajectory((d / "r1" / "trajectory.h5").string());
  const io::Trajectory tb = io::open_trajectory((d / "r2" / "trajectory.h5").string());
  ASSERT_EQ(ta.frame_count(), tb.frame_count());
  const io::TrajectoryFrame a0 = ta.read_frame(0), b0 = tb.read_frame(0);
  ASSERT_EQ(a0.id, b0.id);
  EXPECT_EQ(a0.position, b0.position);
  const io::TrajectoryFrame a = ta.read_frame(ta.frame_count() - 1), b = tb.read_frame(tb.frame_count() - 1);
  ASSERT_EQ(a.id, b.id);
  double gap = 0;
  for (std::size_t i = 0; i < a.position.size(); ++i)
    for (int c = 0; c < 3; ++c) gap = std::max(gap, std::abs(a.position[i][std::size_t(c)] - b.position[i][std::size_t(c)]));
  EXPECT_LT(gap, 1e-11);
  fs::remove_all(d);
}

// Ctrl-C on mpirun (which passes it on to the ranks as SIGTERM): every rank stops at the same
// step, one checkpoint and one message are written, and the run resumes to its end.
TEST(MpiRun, InterruptStopsEveryRankWithOneCheckpoint) {
  NEEDS_MPI();
  const fs::path d = test::fresh_dir("mpi", "interrupt");
  const std::string s = scene_with(d, "drum.toml", 8.0, 4.5e-5, 4.0);
  const pid_t pid = spawn_mpirun(2, "run " + s + " --out " + (d / "o").string() + " -b serial -q", d / "mpirun.txt");
  ASSERT_GT(pid, 0);
  // Once the run is under way (its first frames written), Ctrl-C, before the first periodic
  // checkpoint (t = 4 s): the checkpoint is the stop's.
  const auto t0 = std::chrono::steady_clock::now();
  bool going = false;
  while (!going && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    going = fs::exists(d / "o" / "trajectory.h5") && fs::file_size(d / "o" / "trajectory.h5") > 200000;
  }
  ASSERT_TRUE(going);
  kill(pid, SIGINT);
  ASSERT_NE(wait_for(pid, 60), -1) << "the ranks did not stop within 60 s of Ctrl-C";
  std::ifstream txt(d / "mpirun.txt");
  std::stringstream ts;
  ts << txt.rdbuf();
  std::size_t says = 0;
  for (std::size_t at = ts.str().find("checkpoint written"); at != std::string::npos; at = ts.str().find("checkpoint written", at + 1)) ++says;
  EXPECT_EQ(says, 1u) << ts.str();
  const RunState at_stop = io::read_checkpoint((d / "o" / "checkpoint.h5").string());
  EXPECT_GT(at_stop.time, 0.0);
  EXPECT_LT(at_stop.time, 4.0);
  EXPECT_EQ(at_stop.particles.n, 300u);
  // Resumed on one rank, to a nearer end (the scene unchanged but its end time).
  const std::string nearer = scene_with(d, "drum.toml", at_stop.time + 0.3, 4.5e-5, 4.0);
  const test::Result r = test::run_tumbler("run " + nearer + " --out " + (d / "o").string() + " --resume " + (d / "o" / "checkpoint.h5").string() + " -b serial -q");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NEAR(io::read_checkpoint((d / "o" / "checkpoint.h5").string()).time, at_stop.time + 0.3, 4.5e-5);
  fs::remove_all(d);
}

}  // namespace
}  // namespace tumbler
