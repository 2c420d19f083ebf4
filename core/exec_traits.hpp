// Backend traits: which execution space a kernel runs on, as compile-time constants, so that
// choices such as plain adds on Serial or atomics on a GPU are made once per instantiation.
#pragma once

#include <Kokkos_Core.hpp>

#include <type_traits>

namespace tumbler {

template <class Exec>
constexpr bool exec_is_serial() {
#ifdef KOKKOS_ENABLE_SERIAL
  return std::is_same<Exec, Kokkos::Serial>::value;
#else
  return false;
#endif
}

template <class Exec>
constexpr bool exec_is_openmp() {
#ifdef KOKKOS_ENABLE_OPENMP
  return std::is_same<Exec, Kokkos::OpenMP>::value;
#else
  return false;
#endif
}

template <class Exec>
constexpr bool exec_is_device() {
#ifdef KOKKOS_ENABLE_CUDA
  return std::is_same<Exec, Kokkos::Cuda>::value;
#else
  return false;
#endif
}

}  // namespace tumbler
