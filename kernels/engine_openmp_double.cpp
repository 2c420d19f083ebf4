// Instantiation of the engine for the OpenMP backend in double precision.
#include "kernels/detail/engine_impl.hpp"

namespace tumbler::detail {
#ifdef KOKKOS_ENABLE_OPENMP
std::unique_ptr<Engine> make_engine_openmp_double(const Scene& s) { return make_engine_for<double, Kokkos::OpenMP>(s, "openmp"); }
#endif
}  // namespace tumbler::detail
