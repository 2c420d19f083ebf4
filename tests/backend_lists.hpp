#pragma once
// Typed-test configurations for the enabled backends, as global types with short names so that
// ctest shows e.g. "HertzImpact.Restitution<OpenMP_double>". Serial and OpenMP are in the
// standard build (scripts/setup builds Kokkos with both); CUDA is added where enabled.
#ifdef KOKKOS_ENABLE_SERIAL
struct Serial_double : tumbler::test::Config<Kokkos::Serial, double> {};
struct Serial_float : tumbler::test::Config<Kokkos::Serial, float> {};
#endif
#ifdef KOKKOS_ENABLE_OPENMP
struct OpenMP_double : tumbler::test::Config<Kokkos::OpenMP, double> {};
struct OpenMP_float : tumbler::test::Config<Kokkos::OpenMP, float> {};
#endif
#ifdef KOKKOS_ENABLE_CUDA
struct Cuda_double : tumbler::test::Config<Kokkos::Cuda, double> {};
struct Cuda_float : tumbler::test::Config<Kokkos::Cuda, float> {};
#endif

namespace tumbler::test {
#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP) && defined(KOKKOS_ENABLE_CUDA)
using DoubleConfigs = ::testing::Types<Serial_double, OpenMP_double, Cuda_double>;
using AllConfigs = ::testing::Types<Serial_double, OpenMP_double, Cuda_double, Serial_float, OpenMP_float, Cuda_float>;
#elif defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
using DoubleConfigs = ::testing::Types<Serial_double, OpenMP_double>;
using AllConfigs = ::testing::Types<Serial_double, OpenMP_double, Serial_float, OpenMP_float>;
#elif defined(KOKKOS_ENABLE_SERIAL)
using DoubleConfigs = ::testing::Types<Serial_double>;
using AllConfigs = ::testing::Types<Serial_double, Serial_float>;
#else
#error "Tumbler's tests need at least the Serial backend"
#endif
}  // namespace tumbler::test
