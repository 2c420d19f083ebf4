// Every difference between Kokkos 3.4.1 and 4.x that Tumbler relies on lives here.
// (Measured differences: see docs/kokkos.md.)
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdlib>
#include <string>

namespace tumbler {

// Math functions moved from Kokkos::Experimental to Kokkos in 3.7.
#if KOKKOS_VERSION >= 30700
namespace kmath = ::Kokkos;
#else
namespace kmath = ::Kokkos::Experimental;
#endif

// min/max/clamp/abs for scalars: missing in 3.4.1, so Tumbler uses its own.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION constexpr T tmin(T a, T b) { return b < a ? b : a; }
template <class T>
KOKKOS_FORCEINLINE_FUNCTION constexpr T tmax(T a, T b) { return a < b ? b : a; }
template <class T>
KOKKOS_FORCEINLINE_FUNCTION constexpr T tclamp(T v, T lo, T hi) { return v < lo ? lo : (hi < v ? hi : v); }
template <class T>
KOKKOS_FORCEINLINE_FUNCTION constexpr T tabs(T a) { return a < T(0) ? -a : a; }

template <class T>
inline constexpr T pi_v = T(3.141592653589793238462643383279502884L);

// Kokkos 3.4 has InitArguments, 4.x InitializationSettings.
// threads <= 0 leaves the choice to Kokkos (environment: OMP_NUM_THREADS / KOKKOS_NUM_THREADS).
// quiet: no Kokkos warnings (a rank of an MPI run: every rank would print them).
inline void initialize_kokkos(int threads, bool quiet = false) {
  if (Kokkos::is_initialized()) return;
  // Without a binding policy Kokkos prints a warning on every start; leave the user's choice.
  setenv("OMP_PROC_BIND", "false", 0);
#if KOKKOS_VERSION >= 30700
  Kokkos::InitializationSettings s;
  if (threads > 0) s.set_num_threads(threads);
  if (quiet) s.set_disable_warnings(true);
  Kokkos::initialize(s);
#else
  Kokkos::InitArguments a;
  a.num_threads = threads > 0 ? threads : -1;
  a.disable_warnings = quiet;
  Kokkos::initialize(a);
#endif
}

// Concurrency is a static member in 3.4, an instance member in 4.x; an instance call works in both.
template <class ExecSpace>
inline int concurrency() { return ExecSpace().concurrency(); }

inline std::string kokkos_version_string() {
  const int v = KOKKOS_VERSION;
  return std::to_string(v / 10000) + "." + std::to_string(v / 100 % 100) + "." + std::to_string(v % 100);
}

// create_mirror_view(WithoutInitializing, v) is missing in 3.4.1.
template <class View>
inline auto mirror_uninit(const View& v) {
  return Kokkos::create_mirror_view(Kokkos::view_alloc(Kokkos::HostSpace(), Kokkos::WithoutInitializing), v);
}

}  // namespace tumbler
