// The tumbler program as a user meets it: --help everywhere, info, check, and bad input at the
// command line ending in a clear message and exit code 1, never a crash or a half-written output.
#include <gtest/gtest.h>

#include "apps/tumbler_cli.hpp"
#include "io/xdmf_check.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <initializer_list>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace fs = std::filesystem;

namespace {

using tumbler::test::Result;

Result run(const std::string& args) { return tumbler::test::run_tumbler(args); }

fs::path tmp(const std::string& name) { return tumbler::test::fresh_dir("cli", name); }

const std::string demo = std::string(TUMBLER_SOURCE_DIR) + "/scenes/demo.toml";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// The demo scene with `from` replaced by `to` (each must be in it), written to `to_path`.
void demo_with(const fs::path& to_path, std::initializer_list<std::pair<std::string, std::string>> edits) {
  std::string text = slurp(demo);
  for (const auto& [from, to] : edits) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  std::ofstream(to_path) << text;
}

// The line of `text` that starts with `prefix` (after leading spaces), or "".
std::string line_with(const std::string& text, const std::string& prefix) {
  const std::size_t at = text.find(prefix);
  if (at == std::string::npos) return "";
  return text.substr(at, text.find('\n', at) - at);
}

TEST(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "run", "check", "analyze", "info"}) {
    const Result r = run(std::string(sub) + " --help");
    EXPECT_EQ(r.rc, 0) << sub << ": " << r.out;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, InfoNamesVersionsBackendsAndPrecisions) {
  const Result r = run("info");
  EXPECT_EQ(r.rc, 0);
  for (const char* s : {"tumbler ", "Kokkos ", "serial", "openmp", "double", "float", "threads"}) EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

TEST(Cli, CheckPrintsTimeScalesAndCounts) {
  const Result r = run("check " + demo + " --sample-steps 5");
  EXPECT_EQ(r.rc, 0) << r.out;
  for (const char* s : {"Rayleigh time", "Hertz contact time", "fill fraction", "particles", "memory estimate", "estimated run time"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
}

// A bed grown in place: tumbler check places all of it at its start size and says so. The densest
// of the Run C mixtures (small prolate-big oblate, fill 38%) has no room at full size.
TEST(Cli, CheckPlacesABedGrownInPlaceAtItsStartSize) {
  const std::string scene = std::string(TUMBLER_SOURCE_DIR) + "/scenes/thesis_run_c_small_prolate_big_oblate_fill.toml";
  const Result r = run("check " + scene + " --sample-steps 0");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("the first batch of 800 particles fits the region"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("placed at 0.4 of their size, the particles grow to full size by t = 0.4 s"), std::string::npos) << r.out;
}

TEST(Cli, CheckWarnsWhenTheStepIsTooLarge) {
  const fs::path d = tmp("dt");
  std::ifstream in(demo);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("dt = 1.6e-5"), 11, "dt = 1e-4");
  std::ofstream(d / "s.toml") << text;
  const Result r = run("check " + (d / "s.toml").string() + " --sample-steps 0");
  EXPECT_EQ(r.rc, 0);
  EXPECT_NE(r.out.find("WARNING: dt > 0.21 T_R"), std::string::npos) << r.out;  // measured 1.04 T_R / 5
  fs::remove_all(d);
}

TEST(Cli, BadInputsFailCleanly) {
  const fs::path d = tmp("bad");
  std::ofstream(d / "a_file") << "x";
  // A scene whose insertion cannot succeed: 5000 large spheres in a tiny region, one batch.
  std::ifstream in(demo);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::string crowded = text;
  crowded.replace(crowded.find("total_count = 2500"), 18, "total_count = 90000");
  crowded.replace(crowded.find("batch_size = 1250"), 17, "batch_size = 0");
  std::ofstream(d / "crowded.toml") << crowded;
  std::ofstream(d / "malformed.toml") << "[simulation\ndt = 1";
  struct Case { std::string args, expect; };
  const Case cases[] = {
      {"run " + (d / "missing.toml").string() + " --out " + (d / "o1").string(), "does not exist"},
      {"run " + (d / "malformed.toml").string() + " --out " + (d / "o2").string(), "malformed.toml"},
      {"run " + demo + " --out " + (d / "a_file").string(), "not a directory"},
      {"run " + demo + " --out " + (d / "a_file" / "sub").string(), "cannot be created"},
      {"run " + demo + " --out " + (d / "o3").string() + " --backend vulkan", "vulkan"},
      {"run " + demo + " --out " + (d / "o4").string() + " --threads 0", "threads"},
      {"run " + (d / "crowded.toml").string() + " --out " + (d / "o5").string(), "cannot hold"},
      {"run " + demo + " --out " + (d / "o6").string() + " --resume " + (d / "a_file").string(), "a_file"},
      {"check " + (d / "malformed.toml").string(), "malformed.toml"},
      {"analyze " + (d / "missing_dir").string(), "missing_dir"},
      {"analyze " + d.string(), "trajectory.h5"},
      {"frobnicate", "frobnicate"},
  };
  for (const auto& c : cases) {
    const Result r = run(c.args);
    EXPECT_NE(r.rc, 0) << c.args;
    EXPECT_LT(r.rc, 128) << "crashed: " << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << "\n" << r.out;
  }
  // No half-written output: failed runs created no output directory.
  for (const char* o : {"o1", "o2", "o3", "o4", "o5", "o6"}) EXPECT_FALSE(fs::exists(d / o)) << o;
  fs::remove_all(d);
}

TEST(Cli, ResumeRefusesADifferentScene) {
  const fs::path d = tmp("other");
  std::ifstream in(demo);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::string shortrun = text;
  shortrun.replace(shortrun.find("end_time = 1.6"), 14, "end_time = 0.002");
  std::ofstream(d / "short.toml") << shortrun;
  ASSERT_EQ(run("run " + (d / "short.toml").string() + " --out " + (d / "o").string() + " --quiet").rc, 0);
  // Another drum period (and the demo's end time): refused. Only end_time may change on a resume.
  std::string other = text;
  other.replace(other.find("period = 2.0"), 12, "period = 1.0");
  std::ofstream(d / "other.toml") << other;
  const Result r = run("run " + (d / "other.toml").string() + " --out " + (d / "o").string() + " --resume " +
                       (d / "o" / "checkpoint.h5").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("different scene"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("unchanged but for simulation.end_time"), std::string::npos) << r.out;
  fs::remove_all(d);
}

// Every run states what its output cost: the frames and checkpoints it wrote, and their wall time.
TEST(Cli, RunReportsTheCostOfItsOutput) {
  const fs::path d = tmp("cost");
  std::ifstream in(demo);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("end_time = 1.6"), 14, "end_time = 0.1");  // frames every 0.05 s: t = 0, 0.05, 0.1
  std::ofstream(d / "short.toml") << text;
  const Result r = run("run " + (d / "short.toml").string() + " --out " + (d / "o").string() + " --quiet");
  ASSERT_EQ(r.rc, 0) << r.out;
  std::ifstream log(d / "o" / "run.log");
  const std::string logged((std::istreambuf_iterator<char>(log)), {});
  for (const std::string& where : {r.out, logged}) {
    const std::size_t at = where.find("output cost: ");
    ASSERT_NE(at, std::string::npos) << where;
    int frames = -1, ckpts = -1;
    double fs_ = -1, fp = -1, cs = -1, cp = -1;
    ASSERT_EQ(std::sscanf(where.c_str() + at, "output cost: %d frames %lf s (%lf%% of the run), %d checkpoints %lf s (%lf%%)", &frames,
                          &fs_, &fp, &ckpts, &cs, &cp),
              6)
        << where.substr(at, 200);
    EXPECT_EQ(frames, 3);  // the start, t = 0.05 s and the end
    EXPECT_EQ(ckpts, 1);   // the end (periodic ones are every 0.5 s)
    EXPECT_GE(fs_, 0);
    EXPECT_GE(cs, 0);
    EXPECT_LT(fp + cp, 100);
  }
  fs::remove_all(d);
}

// [checkpoint] enabled = false: tumbler check announces no checkpoints, and tumbler run writes
// none and does not list checkpoint.h5 among its outputs (on the terminal and in run.log). The
// same scene with checkpoints on announces and lists them.
TEST(Cli, CheckpointsTurnedOffAreNeitherAnnouncedNorListed) {
  const fs::path d = tmp("nockpt");
  demo_with(d / "off.toml", {{"end_time = 1.6", "end_time = 0.002"}, {"[checkpoint]\n", "[checkpoint]\nenabled = false\n"}});
  demo_with(d / "on.toml", {{"end_time = 1.6", "end_time = 0.002"}});

  const Result off_check = run("check --sample-steps 0 " + (d / "off.toml").string());
  ASSERT_EQ(off_check.rc, 0) << off_check.out;
  EXPECT_NE(line_with(off_check.out, "steps: ").find("no checkpoints ([checkpoint] enabled = false)"), std::string::npos)
      << off_check.out;
  EXPECT_EQ(off_check.out.find("checkpoints every"), std::string::npos) << off_check.out;
  const Result on_check = run("check --sample-steps 0 " + (d / "on.toml").string());
  ASSERT_EQ(on_check.rc, 0) << on_check.out;
  EXPECT_NE(line_with(on_check.out, "steps: ").find("checkpoints every 0.5 s (and every 600 s of wall time)"), std::string::npos)
      << on_check.out;

  const Result off = run("run " + (d / "off.toml").string() + " --out " + (d / "off").string() + " --quiet");
  ASSERT_EQ(off.rc, 0) << off.out;
  EXPECT_FALSE(fs::exists(d / "off" / "checkpoint.h5"));
  for (const std::string& where : {off.out, slurp(d / "off" / "run.log")}) {
    const std::string outputs = line_with(where, "outputs: ");
    EXPECT_NE(outputs.find("(trajectory.h5, trajectory.xdmf for ParaView, run.log)"), std::string::npos) << where;
    EXPECT_EQ(outputs.find("checkpoint"), std::string::npos) << outputs;
    EXPECT_EQ(where.find("checkpoint ("), std::string::npos) << where;  // no "checkpoint (end) at t = ..." line
  }
  const Result on = run("run " + (d / "on.toml").string() + " --out " + (d / "on").string() + " --quiet");
  ASSERT_EQ(on.rc, 0) << on.out;
  EXPECT_TRUE(fs::exists(d / "on" / "checkpoint.h5"));
  EXPECT_NE(line_with(on.out, "outputs: ").find("(trajectory.h5, trajectory.xdmf for ParaView, checkpoint.h5, run.log)"),
            std::string::npos)
      << on.out;
  fs::remove_all(d);
}

// trajectory.xdmf of a run stopped, resumed, and resumed again from an older checkpoint (so that
// frames written after that checkpoint are dropped and written again) is valid, indexes exactly
// the frames of trajectory.h5, and is byte for byte the index of the same run uninterrupted.
TEST(Cli, TrajectoryIndexAfterResumesIsThatOfAnUninterruptedRun) {
  const fs::path d = tmp("xdmf_resume");
  // 625 steps, a frame every 0.001 s (62.5 steps): 11 frames with the start and the end.
  demo_with(d / "s.toml", {{"end_time = 1.6", "end_time = 0.01"}, {"every = 0.05", "every = 0.001"}});
  const std::string scene = (d / "s.toml").string();
  const std::string serial = " --backend serial --quiet";
  ASSERT_EQ(run("run " + scene + " --out " + (d / "ref").string() + serial).rc, 0);
  std::vector<tumbler::test::XdmfStep> ref_steps;
  ASSERT_EQ(tumbler::test::check_xdmf_index(d / "ref" / "trajectory.xdmf", &ref_steps), "");
  EXPECT_EQ(ref_steps.size(), 11u);

  const fs::path o = d / "o";
  const std::string ckpt = (o / "checkpoint.h5").string(), early = (d / "early.h5").string();
  // Stopped after its first chunk of steps (which ends at the second frame), then resumed to the end.
  Result r = run("run " + scene + " --out " + o.string() + serial + " --stop-after 0");
  ASSERT_EQ(r.rc, 130) << r.out;
  fs::copy_file(ckpt, early);
  std::vector<tumbler::test::XdmfStep> steps;
  ASSERT_EQ(tumbler::test::check_xdmf_index(o / "trajectory.xdmf", &steps), "");
  const std::size_t at_stop = steps.size();
  EXPECT_GE(at_stop, 1u);
  EXPECT_LT(at_stop, 11u);
  r = run("run " + scene + " --out " + o.string() + serial + " --resume " + ckpt);
  ASSERT_EQ(r.rc, 0) << r.out;
  ASSERT_EQ(tumbler::test::check_xdmf_index(o / "trajectory.xdmf", &steps), "");
  EXPECT_EQ(steps.size(), 11u);
  // From the older checkpoint: the frames after it are dropped; stopped again one chunk later.
  r = run("run " + scene + " --out " + o.string() + serial + " --resume " + early + " --stop-after 0");
  ASSERT_EQ(r.rc, 130) << r.out;
  ASSERT_EQ(tumbler::test::check_xdmf_index(o / "trajectory.xdmf", &steps), "");
  EXPECT_EQ(steps.size(), at_stop + 1);
  r = run("run " + scene + " --out " + o.string() + serial + " --resume " + ckpt);
  ASSERT_EQ(r.rc, 0) << r.out;
  ASSERT_EQ(tumbler::test::check_xdmf_index(o / "trajectory.xdmf", &steps), "");
  EXPECT_EQ(steps.size(), 11u);
  EXPECT_EQ(slurp(o / "trajectory.xdmf"), slurp(d / "ref" / "trajectory.xdmf"));
  fs::remove_all(d);
}

// Every scene shipped in scenes/ is valid, places its first insertion batch whole and draws no
// warning from tumbler check (time step, insertion room): a user's first run of any of them works.
TEST(Cli, ShippedScenesPassCheckWithoutWarnings) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(TUMBLER_SOURCE_DIR) / "scenes")) {
    if (e.path().extension() != ".toml") continue;
    ++n;
    const Result r = run("check --sample-steps 0 " + e.path().string());
    EXPECT_EQ(r.rc, 0) << e.path() << "\n" << r.out;
    EXPECT_NE(r.out.find("no warnings"), std::string::npos) << e.path() << "\n" << r.out;
    if (r.out.find("insertion:") == std::string::npos) ADD_FAILURE() << "no insertion line for " << e.path() << "\n" << r.out;
  }
  EXPECT_GE(n, 13);  // the demo, Runs A and B, the four Run C mixtures, full size and reduced
}

// The example scenes a newcomer copies (README "Writing a scene", docs/scenes.md "A complete
// small example") are valid and draw no warning from tumbler check.
TEST(Cli, DocumentedExampleScenesPassCheckWithoutWarnings) {
  const std::pair<const char*, const char*> docs[] = {{"README.md", "## Writing a scene"},
                                                      {"docs/scenes.md", "## A complete small example"}};
  const fs::path d = tmp("examples");
  for (const auto& [file, heading] : docs) {
    std::ifstream in(fs::path(TUMBLER_SOURCE_DIR) / file);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::size_t h = text.find(heading);
    ASSERT_NE(h, std::string::npos) << file << ": no heading " << heading;
    const std::size_t a = text.find("```toml\n", h);
    ASSERT_NE(a, std::string::npos) << file;
    const std::size_t b = text.find("```", a + 8);
    ASSERT_NE(b, std::string::npos) << file;
    const fs::path scene = d / (fs::path(file).stem().string() + ".toml");
    std::ofstream(scene) << text.substr(a + 8, b - (a + 8));
    const Result r = run("check --sample-steps 0 " + scene.string());
    EXPECT_EQ(r.rc, 0) << file << "\n" << r.out;
    EXPECT_NE(r.out.find("no warnings"), std::string::npos) << file << "\n" << r.out;
  }
  fs::remove_all(d);
}

}  // namespace
