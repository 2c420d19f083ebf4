// Instantiation of the engine for the Cuda backend in float precision (spheres only, and with
// superquadrics): the only place these Simulation types are compiled.
#define TUMBLER_INSTANTIATE_SIMULATION
#include "kernels/engine/detail/engine_impl.hpp"

#ifdef KOKKOS_ENABLE_CUDA
template class tumbler::Simulation<float, Kokkos::Cuda, false>;
#ifndef TUMBLER_SPHERES_ONLY
template class tumbler::Simulation<float, Kokkos::Cuda, true>;
#endif

namespace tumbler::detail {
std::unique_ptr<Engine> make_engine_cuda_float(const Scene& s) { return make_engine_for<float, Kokkos::Cuda>(s, "cuda"); }
std::unique_ptr<BatchEngine> make_batch_engine_cuda_float(const std::vector<Scene>& m) { return make_batch_engine_for<float, Kokkos::Cuda>(m, "cuda"); }
}  // namespace tumbler::detail
#endif
