#include "apps/commands.hpp"

#include <fmt/core.h>

#include "core/comm.hpp"
#include "core/kokkos_compat.hpp"
#include "core/version.hpp"

namespace tumbler::app {

int cmd_info() {
  // Under mpirun the first rank speaks for all.
  if (world()->rank() != 0) return 0;
  fmt::print("tumbler {}\n", TUMBLER_VERSION);
  fmt::print("Kokkos {}\n", kokkos_version_string());
  std::string backends;
#ifdef KOKKOS_ENABLE_SERIAL
  backends += " serial";
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  backends += " openmp";
#endif
#ifdef KOKKOS_ENABLE_CUDA
  backends += " cuda";
#endif
  fmt::print("backends:{}\n", backends);
  fmt::print("default execution space: {}\n", Kokkos::DefaultExecutionSpace::name());
#ifdef KOKKOS_ENABLE_OPENMP
  fmt::print("openmp threads: {}\n", concurrency<Kokkos::OpenMP>());
#endif
  fmt::print("precisions: double float\n");
  // MPI: compiled in, and this process's ranks (mpirun -np P tumbler info shows P).
  if (mpi_compiled()) fmt::print("mpi: yes, {}\n", world()->describe());
  else fmt::print("mpi: no (a build without MPI runs on one rank; scripts/setup installs Open MPI)\n");
  fmt::print("host instruction set: {}\n", TUMBLER_HOST_ARCH);
#ifdef TUMBLER_SPHERES_ONLY
  fmt::print("shapes: sphere (built with -DTUMBLER_SUPERQUADRICS=OFF)\n");
#else
  fmt::print("shapes: sphere superquadric\n");
#endif
  return 0;
}

}  // namespace tumbler::app
