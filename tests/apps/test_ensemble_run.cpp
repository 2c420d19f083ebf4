// `tumbler run` on an ensemble scene, as a user meets it: every member in its own folder with
// its own scene (which, run alone, gives the member's result bit for bit on Serial), the
// members' values in members.csv, a stopped ensemble resumed from its folder to the result of an
// uninterrupted one, `tumbler check` listing the members, and `tumbler analyze` giving each
// parameter set's mean and standard error over its members.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/tumbler_cli.hpp"
#include "core/state.hpp"
#include "io/checkpoint.hpp"

namespace fs = std::filesystem;

namespace {

using tumbler::test::Result;

Result run(const std::string& args) { return tumbler::test::run_tumbler(args); }

// 40 beads poured into a small turning drum; two frictions, two seeds.
const char* const kEnsemble = R"(
[simulation]
dt = 2e-5
end_time = 0.03
seed = 3

[[material]]
name = "glass"
youngs_modulus = 5e6

[interaction_default]
friction = 0.3

[[species]]
name = "bead"
radius = 0.002
count = 40

[wall.drum]
radius = 0.02
length = 0.012
period = 0.5

[insertion]
region = { type = "cylinder", center = [0, 0, 0], axis = [0, 1, 0], radius = 0.017, length = 0.011 }
batch_size = 20
every_steps = 250

[output]
every = 0.01

[ensemble]
replicas = 2

[ensemble.vary]
"interaction_default.friction" = [0.1, 0.8]
)";

// kEnsemble's members' folders.
const char* const kMembers[] = {"member_000", "member_001", "member_002", "member_003"};

fs::path write_scene(const fs::path& dir, const std::string& text) {
  const fs::path p = dir / "sweep.toml";
  std::ofstream(p) << text;
  return p;
}

// The particles' positions of a checkpoint.
std::vector<double> positions(const fs::path& ckpt) {
  const tumbler::RunState s = tumbler::io::read_checkpoint(ckpt.string());
  std::vector<double> x;
  for (std::size_t i = 0; i < s.particles.n; ++i)
    for (int d = 0; d < 3; ++d) x.push_back(s.particles.x(i, d));
  return x;
}

// A CSV's rows (comment lines left out), split at commas.
std::vector<std::vector<std::string>> csv_rows(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    rows.push_back(f);
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& head, const std::string& name) {
  const auto it = std::find(head.begin(), head.end(), name);
  EXPECT_NE(it, head.end()) << name;
  return std::size_t(it - head.begin());
}

double end_time(const fs::path& ckpt) { return tumbler::io::read_checkpoint(ckpt.string()).time; }

TEST(EnsembleRun, EveryMemberRunsInItsOwnFolderAndAloneGivesTheSameBits) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "members");
  const fs::path scene = write_scene(dir, kEnsemble);
  const Result r = run("run " + scene.string() + " --out " + (dir / "out").string() + " --backend serial --quiet");
  ASSERT_EQ(r.rc, 0) << r.out;
  std::ifstream csv(dir / "out" / "members.csv");
  const std::string text((std::istreambuf_iterator<char>(csv)), {});
  EXPECT_EQ(text, "member,set,replica,seed,interaction_default.friction\n0,0,0,3,0.1\n1,0,1,4,0.1\n2,1,0,3,0.8\n3,1,1,4,0.8\n");
  for (const char* m : kMembers) {
    EXPECT_TRUE(fs::exists(dir / "out" / m / "trajectory.h5")) << m;
    EXPECT_NEAR(end_time(dir / "out" / m / "checkpoint.h5"), 0.03, 1e-12) << m;
  }
  // A member's scene, run alone, is that member.
  const Result alone = run("run " + (dir / "out" / "member_002" / "scene.toml").string() + " --out " + (dir / "alone").string() +
                           " --backend serial --quiet");
  ASSERT_EQ(alone.rc, 0) << alone.out;
  EXPECT_EQ(positions(dir / "alone" / "checkpoint.h5"), positions(dir / "out" / "member_002" / "checkpoint.h5"));
  // The members are different runs: another seed, another friction.
  const auto a = positions(dir / "out" / "member_000" / "checkpoint.h5");
  EXPECT_NE(a, positions(dir / "out" / "member_001" / "checkpoint.h5"));
  EXPECT_NE(a, positions(dir / "out" / "member_002" / "checkpoint.h5"));

  // Analysis across members: each set's mean and standard error are those of its members'
  // second-half means (two replicas: mean (a + b) / 2, standard error |a - b| / 2).
  const Result an = run("analyze " + (dir / "out").string() + " --no-plots");
  ASSERT_EQ(an.rc, 0) << an.out;
  EXPECT_TRUE(fs::exists(dir / "out" / "member_003" / "analysis" / "angle_of_repose.csv"));
  const auto members = csv_rows(dir / "out" / "ensemble_analysis" / "ensemble_members.csv");
  const auto sets = csv_rows(dir / "out" / "ensemble_analysis" / "ensemble_sets.csv");
  ASSERT_EQ(members.size(), 5u);  // header and four members
  ASSERT_EQ(sets.size(), 3u);     // header and two sets
  const std::size_t angle_m = column(members[0], "angle_of_repose_deg");
  const std::size_t angle_mean = column(sets[0], "angle_of_repose_deg_mean"), angle_se = column(sets[0], "angle_of_repose_deg_se");
  for (int s = 0; s < 2; ++s) {
    const double x = std::stod(members[std::size_t(1 + 2 * s)][angle_m]), y = std::stod(members[std::size_t(2 + 2 * s)][angle_m]);
    ASSERT_TRUE(std::isfinite(x) && std::isfinite(y));
    EXPECT_NEAR(std::stod(sets[std::size_t(1 + s)][angle_mean]), 0.5 * (x + y), 1e-6 * (1 + std::fabs(x)));
    EXPECT_NEAR(std::stod(sets[std::size_t(1 + s)][angle_se]), 0.5 * std::fabs(x - y), 1e-6 * (1 + std::fabs(x)));
    EXPECT_EQ(sets[std::size_t(1 + s)][column(sets[0], "replicas")], "2");
  }
  EXPECT_EQ(sets[2][column(sets[0], "interaction_default.friction")], "0.8");
}

TEST(EnsembleRun, AStoppedEnsembleResumesFromItsFolderToTheUninterruptedResult) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "resume");
  const fs::path scene = write_scene(dir, kEnsemble);
  ASSERT_EQ(run("run " + scene.string() + " --out " + (dir / "ref").string() + " --backend serial --quiet").rc, 0);
  // Stopped at once (the first member's first chunk), then resumed twice: the second resume
  // finds every member finished and changes nothing.
  const Result stopped = run("run " + scene.string() + " --out " + (dir / "x").string() + " --backend serial --quiet --stop-after 0");
  EXPECT_EQ(stopped.rc, 130) << stopped.out;
  EXPECT_NE(stopped.out.find("--resume " + (dir / "x").string()), std::string::npos) << stopped.out;
  EXPECT_FALSE(fs::exists(dir / "x" / "member_001" / "checkpoint.h5")) << "the ensemble went on after a stop";
  for (int k = 0; k < 2; ++k) {
    const Result resumed = run("run " + scene.string() + " --resume " + (dir / "x").string() + " --backend serial --quiet");
    ASSERT_EQ(resumed.rc, 0) << resumed.out;
  }
  for (const char* m : kMembers)
    EXPECT_EQ(positions(dir / "x" / m / "checkpoint.h5"), positions(dir / "ref" / m / "checkpoint.h5")) << m;
  // An ensemble resumes from its folder, not from one member's checkpoint.
  const Result one = run("run " + scene.string() + " --resume " + (dir / "x" / "member_000" / "checkpoint.h5").string() + " --quiet");
  EXPECT_EQ(one.rc, 1);
  EXPECT_NE(one.out.find("resumes from its output folder"), std::string::npos) << one.out;
}

// Two members at a time, each a process on one Serial thread: the same members, bit for bit,
// and a stop ends them all with their checkpoints, resumed to the same result.
TEST(EnsembleRun, MembersRunTwoAtATimeGiveTheSameResults) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "jobs");
  const fs::path scene = write_scene(dir, kEnsemble);
  ASSERT_EQ(run("run " + scene.string() + " --out " + (dir / "seq").string() + " --backend serial --quiet").rc, 0);
  const Result par = run("run " + scene.string() + " --out " + (dir / "par").string() + " --jobs 2 --quiet");
  ASSERT_EQ(par.rc, 0) << par.out;
  for (const char* m : kMembers) {
    EXPECT_EQ(positions(dir / "par" / m / "checkpoint.h5"), positions(dir / "seq" / m / "checkpoint.h5")) << m;
    EXPECT_TRUE(fs::exists(dir / "par" / m / "console.txt")) << m;
  }
  const Result stopped = run("run " + scene.string() + " --out " + (dir / "x").string() + " --jobs 2 --quiet --stop-after 0");
  EXPECT_EQ(stopped.rc, 130) << stopped.out;
  EXPECT_FALSE(fs::exists(dir / "x" / "member_002" / "checkpoint.h5")) << "a member started after the stop";
  const Result resumed = run("run " + scene.string() + " --resume " + (dir / "x").string() + " --jobs 2 --quiet");
  ASSERT_EQ(resumed.rc, 0) << resumed.out;
  for (const char* m : kMembers)
    EXPECT_EQ(positions(dir / "x" / m / "checkpoint.h5"), positions(dir / "seq" / m / "checkpoint.h5")) << m;
}

// The members as one batch (one particle store through one set of kernels): each member's end
// state bit for bit the one it has run by itself, on Serial; a stopped batch checkpoints every
// member at one step and resumes to the same bits; on OpenMP the batch runs every member to its
// end time with all its particles.
TEST(EnsembleRun, MembersAsOneBatchGiveTheirOwnResults) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "batch");
  const fs::path scene = write_scene(dir, kEnsemble);
  ASSERT_EQ(run("run " + scene.string() + " --out " + (dir / "seq").string() + " --backend serial --quiet").rc, 0);
  const Result batch = run("run " + scene.string() + " --out " + (dir / "batch").string() + " --batch --backend serial --quiet");
  ASSERT_EQ(batch.rc, 0) << batch.out;
  EXPECT_NE(batch.out.find("4 members as one batch"), std::string::npos) << batch.out;
  for (const char* m : kMembers) {
    EXPECT_EQ(positions(dir / "batch" / m / "checkpoint.h5"), positions(dir / "seq" / m / "checkpoint.h5")) << m;
    EXPECT_TRUE(fs::exists(dir / "batch" / m / "trajectory.h5")) << m;
    EXPECT_TRUE(fs::exists(dir / "batch" / m / "run.log")) << m;
  }
  const Result stopped = run("run " + scene.string() + " --out " + (dir / "x").string() + " --batch --backend serial --quiet --stop-after 0");
  EXPECT_EQ(stopped.rc, 130) << stopped.out;
  EXPECT_NE(stopped.out.find("--batch --resume " + (dir / "x").string()), std::string::npos) << stopped.out;
  double t_stop = -1;
  for (const char* m : kMembers) {
    const double t = end_time(dir / "x" / m / "checkpoint.h5");
    if (t_stop < 0) t_stop = t;
    EXPECT_EQ(t, t_stop) << m << ": every member stops at the same step";
  }
  EXPECT_LT(t_stop, 0.03);
  const Result resumed = run("run " + scene.string() + " --resume " + (dir / "x").string() + " --batch --backend serial --quiet");
  ASSERT_EQ(resumed.rc, 0) << resumed.out;
  for (const char* m : kMembers)
    EXPECT_EQ(positions(dir / "x" / m / "checkpoint.h5"), positions(dir / "seq" / m / "checkpoint.h5")) << m;
  const Result omp = run("run " + scene.string() + " --out " + (dir / "omp").string() + " --batch --backend openmp --quiet");
  ASSERT_EQ(omp.rc, 0) << omp.out;
  for (const char* m : kMembers) {
    EXPECT_NEAR(end_time(dir / "omp" / m / "checkpoint.h5"), 0.03, 1e-12) << m;
    EXPECT_EQ(positions(dir / "omp" / m / "checkpoint.h5").size(), positions(dir / "seq" / m / "checkpoint.h5").size()) << m;
  }
  // A batch is one process, and for ensembles.
  const Result both = run("run " + scene.string() + " --out " + (dir / "both").string() + " --batch --jobs 2");
  EXPECT_EQ(both.rc, 1);
  EXPECT_NE(both.out.find("a batch is one process"), std::string::npos) << both.out;
  const fs::path one = dir / "one.toml";
  std::ofstream(one) << std::string(kEnsemble).substr(0, std::string(kEnsemble).find("[ensemble]"));
  const Result single = run("run " + one.string() + " --out " + (dir / "one").string() + " --batch");
  EXPECT_EQ(single.rc, 1);
  EXPECT_NE(single.out.find("not an ensemble"), std::string::npos) << single.out;
}

// A scene's files (here a mesh wall's STL) are named relative to the scene; each member's
// scene.toml, in its own folder, names them so that it runs there, alone and in a batch.
TEST(EnsembleRun, AMemberFindsTheFilesItsSceneNames) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "files");
  std::ofstream(dir / "plate.stl") << "solid plate\n facet normal 0 0 1\n  outer loop\n   vertex -0.005 -0.005 -0.019\n"
                                      "   vertex 0.005 -0.005 -0.019\n   vertex 0 0.005 -0.019\n  endloop\n endfacet\nendsolid plate\n";
  std::string text(kEnsemble);
  text.insert(text.find("[insertion]"), "[[wall.mesh]]\nname = \"plate\"\nfile = \"plate.stl\"\nmaterial = \"glass\"\n\n");
  const fs::path scene = write_scene(dir, text);
  for (const char* how : {"", " --batch"}) {
    const fs::path out = dir / (std::string("out") + (how[0] ? "_batch" : ""));
    const Result r = run("run " + scene.string() + " --out " + out.string() + " --backend serial --quiet" + how);
    ASSERT_EQ(r.rc, 0) << how << "\n" << r.out;
  }
  const fs::path member = dir / "out" / "member_001" / "scene.toml";
  const Result alone = run("run " + member.string() + " --out " + (dir / "alone").string() + " --backend serial --quiet");
  ASSERT_EQ(alone.rc, 0) << alone.out;
  EXPECT_EQ(positions(dir / "alone" / "checkpoint.h5"), positions(dir / "out" / "member_001" / "checkpoint.h5"));
  EXPECT_EQ(positions(dir / "out_batch" / "member_001" / "checkpoint.h5"), positions(dir / "out" / "member_001" / "checkpoint.h5"));
}

// A member that blows up (Young's modulus 1e5 times the time step's limit) is stopped by the
// guard alone: the ensemble names it with its values, the other member finishes, exit code 3;
// the same one after another, two at a time and as one batch.
TEST(EnsembleRun, AnUnstableMemberStopsAloneAndIsNamed) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "unstable");
  std::string text(kEnsemble);
  text = text.substr(0, text.find("[ensemble]")) + "[ensemble]\n[ensemble.vary]\n\"material.glass.youngs_modulus\" = [5e6, 5e11]\n";
  const fs::path scene = write_scene(dir, text);
  for (const char* how : {"--backend serial", "--jobs 2", "--batch --backend serial"}) {
    const fs::path out = dir / (std::string("out") + (how[2] == 'j' ? "_jobs" : how[2] == 'b' ? "_batch" : "_seq"));
    const Result r = run("run " + scene.string() + " --out " + out.string() + " --quiet " + how);
    EXPECT_EQ(r.rc, 3) << how << "\n" << r.out;
    EXPECT_NE(r.out.find("1 of 2 members finished; unstable:"), std::string::npos) << how << "\n" << r.out;
    EXPECT_NE(r.out.find("member_001 (material.glass.youngs_modulus = 500000000000, seed = 3)"), std::string::npos) << how << "\n" << r.out;
    EXPECT_NEAR(end_time(out / "member_000" / "checkpoint.h5"), 0.03, 1e-12) << how;
    EXPECT_TRUE(fs::exists(out / "member_001" / "last_good.h5")) << how;
    std::ifstream log(out / "member_001" / "run.log");
    const std::string l((std::istreambuf_iterator<char>(log)), {});
    EXPECT_NE(l.find("step"), std::string::npos) << "the member's log says at which step";
  }
}

TEST(EnsembleRun, CheckListsTheMembersAndTheirValues) {
  const fs::path dir = tumbler::test::fresh_dir("ensemble", "check");
  const fs::path scene = write_scene(dir, kEnsemble);
  const Result r = run("check " + scene.string() + " --sample-steps 0");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("4 members (2 parameter set(s) x 2 seed(s), mode zip)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("member_003  interaction_default.friction = 0.8, seed = 4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the members can run as one batch"), std::string::npos) << r.out;
  // Members of different bead sizes have different neighbour cells: not one batch, and why.
  const Result sizes = run("check " + write_scene(dir, std::string(kEnsemble) + "\"species.bead.radius\" = [0.002, 0.0025]\n").string() +
                           " --sample-steps 0");
  EXPECT_EQ(sizes.rc, 0) << sizes.out;
  EXPECT_NE(sizes.out.find("cannot run as one batch (--batch): "), std::string::npos) << sizes.out;
  EXPECT_NE(sizes.out.find("neighbour skin differs"), std::string::npos) << sizes.out;
  // --jobs is for ensembles.
  const fs::path one = dir / "one.toml";
  std::ofstream(one) << std::string(kEnsemble).substr(0, std::string(kEnsemble).find("[ensemble]"));
  const Result jobs = run("run " + one.string() + " --out " + (dir / "one").string() + " --jobs 2");
  EXPECT_EQ(jobs.rc, 1);
  EXPECT_NE(jobs.out.find("not an ensemble"), std::string::npos) << jobs.out;
  const Result bad = run("check " + write_scene(dir, std::string(kEnsemble) + "\"simulation.dt\" = [1e-5, 2e-5]\n").string());
  EXPECT_EQ(bad.rc, 1);
  EXPECT_NE(bad.out.find("simulation.dt"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("one clock"), std::string::npos) << bad.out;
}

}  // namespace
