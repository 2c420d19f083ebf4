#pragma once
// Lists of typed-test configurations for the enabled backends. Serial and OpenMP are required
// for the standard build (scripts/setup builds Kokkos with both); CUDA is added where enabled.
namespace tumbler::test {
#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP) && defined(KOKKOS_ENABLE_CUDA)
using Backends = ::testing::Types<Kokkos::Serial, Kokkos::OpenMP, Kokkos::Cuda>;
using DoubleConfigs = ::testing::Types<Config<Kokkos::Serial, double>, Config<Kokkos::OpenMP, double>, Config<Kokkos::Cuda, double>>;
using AllConfigs = ::testing::Types<Config<Kokkos::Serial, double>, Config<Kokkos::OpenMP, double>, Config<Kokkos::Cuda, double>,
                                    Config<Kokkos::Serial, float>, Config<Kokkos::OpenMP, float>, Config<Kokkos::Cuda, float>>;
#elif defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
using Backends = ::testing::Types<Kokkos::Serial, Kokkos::OpenMP>;
using DoubleConfigs = ::testing::Types<Config<Kokkos::Serial, double>, Config<Kokkos::OpenMP, double>>;
using AllConfigs = ::testing::Types<Config<Kokkos::Serial, double>, Config<Kokkos::OpenMP, double>,
                                    Config<Kokkos::Serial, float>, Config<Kokkos::OpenMP, float>>;
#elif defined(KOKKOS_ENABLE_SERIAL)
using Backends = ::testing::Types<Kokkos::Serial>;
using DoubleConfigs = ::testing::Types<Config<Kokkos::Serial, double>>;
using AllConfigs = ::testing::Types<Config<Kokkos::Serial, double>, Config<Kokkos::Serial, float>>;
#else
#error "Tumbler's tests need at least the Serial backend"
#endif
}  // namespace tumbler::test
