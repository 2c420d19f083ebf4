#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <exception>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "core/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Tumbler: discrete element simulation of spheres and superquadrics in rotating drums"};
  app.require_subcommand(1);
  app.set_version_flag("--version", TUMBLER_VERSION);
  auto* info = app.add_subcommand("info", "Print the version, Kokkos version, backends, threads and precisions");
  int threads = -1;
  info->add_option("--threads", threads, "OpenMP threads");
  CLI11_PARSE(app, argc, argv);
  try {
    tumbler::initialize_kokkos(threads);
    int rc = 0;
    if (*info) rc = tumbler::app::cmd_info();
    Kokkos::finalize();
    return rc;
  } catch (const std::exception& e) {
    fmt::print(stderr, "tumbler: error: {}\n", e.what());
    if (Kokkos::is_initialized()) Kokkos::finalize();
    return 1;
  }
}
