// Instantiation of the engine for the Cuda backend in double precision.
#include "kernels/detail/engine_impl.hpp"

namespace tumbler::detail {
#ifdef KOKKOS_ENABLE_CUDA
std::unique_ptr<Engine> make_engine_cuda_double(const Scene& s) { return make_engine_for<double, Kokkos::Cuda>(s, "cuda"); }
#endif
}  // namespace tumbler::detail
