// Instantiation of the engine for the Cuda backend in float precision.
#include "kernels/detail/engine_impl.hpp"

namespace tumbler::detail {
#ifdef KOKKOS_ENABLE_CUDA
std::unique_ptr<Engine> make_engine_cuda_float(const Scene& s) { return make_engine_for<float, Kokkos::Cuda>(s, "cuda"); }
#endif
}  // namespace tumbler::detail
