// Typed-test configurations: every kernel test runs on each enabled backend (and precision)
// in one binary; the name generator puts the backend in the test name.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "core/kokkos_compat.hpp"

namespace tumbler::test {

template <class Exec, class Real>
struct Config {
  using execution_space = Exec;
  using real_type = Real;
};

template <class Exec> constexpr const char* backend_name();
#ifdef KOKKOS_ENABLE_SERIAL
template <> constexpr const char* backend_name<Kokkos::Serial>() { return "Serial"; }
#endif
#ifdef KOKKOS_ENABLE_OPENMP
template <> constexpr const char* backend_name<Kokkos::OpenMP>() { return "OpenMP"; }
#endif
#ifdef KOKKOS_ENABLE_CUDA
template <> constexpr const char* backend_name<Kokkos::Cuda>() { return "Cuda"; }
#endif

template <class Real> constexpr const char* real_name() { return sizeof(Real) == 8 ? "double" : "float"; }

}  // namespace tumbler::test

// Type lists, built from the enabled backends.
#include "backend_lists.hpp"
