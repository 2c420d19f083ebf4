// Instantiation of the engine for the Serial backend in float precision.
#include "kernels/detail/engine_impl.hpp"

namespace tumbler::detail {
#ifdef KOKKOS_ENABLE_SERIAL
std::unique_ptr<Engine> make_engine_serial_float(const Scene& s) { return make_engine_for<float, Kokkos::Serial>(s, "serial"); }
#endif
}  // namespace tumbler::detail
