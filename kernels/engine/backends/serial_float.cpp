// Instantiation of the engine for the Serial backend in float precision (spheres only, and with
// superquadrics): the only place these Simulation types are compiled.
#define TUMBLER_INSTANTIATE_SIMULATION
#include "kernels/engine/detail/engine_impl.hpp"

#ifdef KOKKOS_ENABLE_SERIAL
template class tumbler::Simulation<float, Kokkos::Serial, false>;
#ifndef TUMBLER_SPHERES_ONLY
template class tumbler::Simulation<float, Kokkos::Serial, true>;
#endif

namespace tumbler::detail {
std::unique_ptr<Engine> make_engine_serial_float(const Scene& s) { return make_engine_for<float, Kokkos::Serial>(s, "serial"); }
std::unique_ptr<BatchEngine> make_batch_engine_serial_float(const std::vector<Scene>& m) { return make_batch_engine_for<float, Kokkos::Serial>(m, "serial"); }
}  // namespace tumbler::detail
#endif
