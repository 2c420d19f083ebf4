// Configure-time probe (CMakeLists.txt): assigns an allocated View to a default-constructed one,
// the pattern of every View member Tumbler fills later. With Kokkos's mdspan-based View built by
// g++ 12 with [[no_unique_address]] this crashes (docs/kokkos.md); the probe lets CMake say so
// instead of every `tumbler run` crashing.
#include <Kokkos_Core.hpp>

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  int extent = 0;
  {
    Kokkos::View<double*, Kokkos::HostSpace> v;
    v = Kokkos::View<double*, Kokkos::HostSpace>("probe", 4);
    Kokkos::View<double*, Kokkos::HostSpace> w;
    w = v;
    extent = static_cast<int>(w.extent(0));
  }
  Kokkos::finalize();
  return extent == 4 ? 0 : 1;
}
