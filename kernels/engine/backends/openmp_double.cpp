// Instantiation of the engine for the OpenMP backend in double precision (spheres only, and with
// superquadrics): the only place these Simulation types are compiled.
#define TUMBLER_INSTANTIATE_SIMULATION
#include "kernels/engine/detail/engine_impl.hpp"

#ifdef KOKKOS_ENABLE_OPENMP
template class tumbler::Simulation<double, Kokkos::OpenMP, false>;
#ifndef TUMBLER_SPHERES_ONLY
template class tumbler::Simulation<double, Kokkos::OpenMP, true>;
#endif

namespace tumbler::detail {
std::unique_ptr<Engine> make_engine_openmp_double(const Scene& s) { return make_engine_for<double, Kokkos::OpenMP>(s, "openmp"); }
std::unique_ptr<BatchEngine> make_batch_engine_openmp_double(const std::vector<Scene>& m) { return make_batch_engine_for<double, Kokkos::OpenMP>(m, "openmp"); }
}  // namespace tumbler::detail
#endif
