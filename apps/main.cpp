// The tumbler command line: run, check, analyze, compare, info.
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <thread>
#include <string>

#include "apps/commands.hpp"
#include "core/comm.hpp"
#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "core/version.hpp"

int main(int argc, char** argv) {
  // Under mpirun (a launcher's rank variables set) the ranks start MPI; otherwise nothing does.
  if (tumbler::launcher_ranks() > 1) tumbler::mpi_start(&argc, &argv);
  CLI::App app{"Tumbler: discrete element simulation of spheres and superquadrics in rotating drums"};
  app.require_subcommand(1);
  app.set_version_flag("--version", TUMBLER_VERSION);
  int threads = -1;
  const char* threads_help = "host threads for the OpenMP backend (default: OMP_NUM_THREADS or all cores)";

  tumbler::app::RunOptions ro;
  auto* run = app.add_subcommand("run", "Run a scene; writes a trajectory, checkpoints and a log into --out");
  run->add_option("scene", ro.scene, "scene file (TOML, see docs/scenes.md)")->required()->check(CLI::ExistingFile);
  run->add_option("--out,-o", ro.out, "output directory (created; default: the checkpoint's directory with --resume)");
  run->add_option("--backend,-b", ro.backend, "serial, openmp or cuda (default: the fastest compiled in)")
      ->check(CLI::IsMember({"serial", "openmp", "cuda"}));
  run->add_option("--threads,-t", threads, threads_help)->check(CLI::PositiveNumber);
  run->add_option("--resume,-r", ro.resume, "continue from this checkpoint (checkpoint.h5 of an earlier run; for an ensemble, its output folder)")->check(CLI::ExistingPath);
  run->add_flag("--quiet,-q", ro.quiet, "no live progress line");
  run->add_option("--stop-after", ro.stop_after, "stop cleanly with a checkpoint after this many wall-clock seconds");
  run->add_option("--jobs,-j", ro.jobs, "an ensemble's members run this many at once, each a process on one thread of the Serial backend (default 1: one after another)")
      ->check(CLI::PositiveNumber);
  run->add_flag("--batch", ro.batch, "an ensemble's members as one batch: one particle store through one set of kernels, each member as it runs alone (members that differ in coefficients, counts, fractions and the drum's turn)");

  std::string check_scene, check_backend;
  int sample = 50;
  auto* check = app.add_subcommand("check", "Validate a scene and print counts, time scales, memory and a run-time estimate");
  check->add_option("scene", check_scene, "scene file")->required()->check(CLI::ExistingFile);
  check->add_option("--backend,-b", check_backend, "backend for the timed sample")->check(CLI::IsMember({"serial", "openmp", "cuda"}));
  check->add_option("--threads,-t", threads, threads_help)->check(CLI::PositiveNumber);
  check->add_option("--sample-steps", sample, "steps of the timed sample (0 skips it)")->check(CLI::NonNegativeNumber);
  std::vector<int> check_ranks = {2, 4};
  check->add_option("--ranks", check_ranks, "rank counts whose decomposition (mpirun -np P) is printed, comma-separated")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);

  std::string adir;
  int bins = 100, stride = 1;
  bool no_plots = false;
  auto* analyze = app.add_subcommand("analyze", "Segregation measures, space-time maps and plots of a run directory");
  analyze->add_option("dir", adir, "run directory holding trajectory.h5, or an ensemble's output folder (members.csv)")->required()->check(CLI::ExistingDirectory);
  analyze->add_option("--axial-bins", bins, "axial bins of the segregation ratio and space-time maps")->check(CLI::PositiveNumber);
  analyze->add_option("--stride", stride, "analyse every k-th frame")->check(CLI::PositiveNumber);
  analyze->add_flag("--no-plots", no_plots, "write the numbers only");
  std::vector<double> snapshot_times;
  analyze->add_option("--snapshots", snapshot_times,
                      "times (s) of the cross-section snapshots, comma-separated (default: the first and last frames)")
      ->delimiter(',')
      ->check(CLI::NonNegativeNumber);

  tumbler::app::CompareOptions co;
  auto* compare = app.add_subcommand("compare", "How two runs of one scene differ: early divergence, late statistics (exit 4 if they disagree)");
  compare->add_option("run_a", co.run_a, "first run directory (trajectory.h5)")->required();
  compare->add_option("run_b", co.run_b, "second run directory (trajectory.h5)")->required();
  compare->add_option("--out,-o", co.out, "where compare.json and compare_frames.csv go (default: RUN_B)");
  compare->add_option("--sigmas", co.sigmas, "k of the tolerance k sqrt(s_A^2/n_A + s_B^2/n_B) + floor")->check(CLI::PositiveNumber);
  compare->add_option("--divergence-threshold", co.divergence_threshold,
                      "max position difference, in smallest radii, that marks the runs as diverged")->check(CLI::PositiveNumber);
  compare->add_option("--axial-bins", co.axial_bins, "axial bins of the segregation ratio")->check(CLI::PositiveNumber);
  compare->add_flag("--allow-different-scenes", co.allow_different_scenes,
                    "compare the statistics of runs of different scenes (e.g. two frictions)");

  auto* info = app.add_subcommand("info", "Print the version, Kokkos version, backends, threads and precisions");
  info->add_option("--threads,-t", threads, threads_help);

  if (argc > 1 && argv[1][0] != '-') {
    const std::string cmd = argv[1];
    if (cmd != "run" && cmd != "check" && cmd != "analyze" && cmd != "compare" && cmd != "info") {
      fmt::print(stderr, "tumbler: error: unknown command '{}' (valid: run, check, analyze, compare, info; see tumbler --help)\n", cmd);
      return tumbler::app::kExitError;
    }
  }
  CLI11_PARSE(app, argc, argv);
  int rc = 0;
  try {
    const int ranks = tumbler::world()->size();
    if (ranks > 1 && threads <= 0 && std::getenv("OMP_NUM_THREADS") == nullptr) {
      // The ranks on this node share its cores: each takes its share of the OpenMP threads.
      const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
      const int on_node = local != nullptr ? std::max(1, std::atoi(local)) : ranks;
      threads = std::max(1, int(std::thread::hardware_concurrency()) / on_node);
    }
    tumbler::initialize_kokkos(threads, ranks > 1);
    // Only `run` divides among ranks; the other commands run once, on the first rank.
    if (ranks > 1 && !*run && !*info) {
      if (tumbler::world()->rank() != 0) { Kokkos::finalize(); tumbler::mpi_stop(); return 0; }
    }
    if (*info) rc = tumbler::app::cmd_info();
    else if (*run) rc = tumbler::app::cmd_run(ro);
    else if (*check) rc = tumbler::app::cmd_check(check_scene, check_backend, sample, check_ranks);
    else if (*analyze) rc = tumbler::app::cmd_analyze(adir, bins, !no_plots, stride, snapshot_times);
    else if (*compare) rc = tumbler::app::cmd_compare(co);
  } catch (const std::exception& e) {
    const auto w = tumbler::world();
    if (w->size() > 1) {
      // One rank cannot go on: it says why and takes the others down (they may be waiting on it).
      fmt::print(stderr, "tumbler: error (rank {} of {}): {}\n", w->rank(), w->size(), e.what());
      w->abort(tumbler::app::kExitError);
    }
    fmt::print(stderr, "tumbler: error: {}\n", e.what());
    rc = tumbler::app::kExitError;
  }
  if (Kokkos::is_initialized()) Kokkos::finalize();
  tumbler::mpi_stop();
  return rc;
}
