// The particle store: structure of arrays in Kokkos Views, with capacity that grows on insertion.
#pragma once

#include <algorithm>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "core/kokkos_compat.hpp"

#include <cstdint>
#include <cstddef>

namespace tumbler {

// Positions are stored in double at either precision: a float run computes every contact in
// coordinates centred on a particle (differences of double positions, then rounded), so its
// geometry is as accurate 1.6 m from the origin as beside it (docs/stability.md).
using Position = double;

template <class Real, class ExecSpace>
struct ParticleStore {
  using execution_space = ExecSpace;
  using memory_space = typename ExecSpace::memory_space;
  using Vec3View = Kokkos::View<Real* [3], memory_space>;
  using PositionView = Kokkos::View<Position* [3], memory_space>;
  using QuatView = Kokkos::View<Real* [4], memory_space>;
  using IntView = Kokkos::View<int*, memory_space>;
  using IdView = Kokkos::View<std::int64_t*, memory_space>;

  PositionView x;   // position (m), world frame, in double at either precision
  Vec3View v;       // velocity (m/s)
  Vec3View omega;   // angular velocity (rad/s), world frame
  QuatView q;       // orientation, body -> world
  Vec3View f;       // force (N)
  Vec3View torque;  // torque (N m), world frame
  IntView species;  // index into the species table
  IdView id;        // persistent id, unique over the run, assigned in insertion order

  std::size_t size = 0;      // live particles: indices [0, size)
  std::size_t capacity = 0;  // allocated length of every View

  ParticleStore() = default;
  explicit ParticleStore(std::size_t cap) { reserve(cap); }

  // Grows every View to at least `cap`, keeping the entries already there; geometric growth
  // so batched insertion costs amortised O(1) per particle. New Views are allocated and the old
  // contents copied rather than `Kokkos::resize`d: resizing a default-constructed View crashes
  // with the mdspan-based View of newer Kokkos (docs/kokkos.md), so no path depends on it.
  void reserve(std::size_t cap) {
    if (cap <= capacity) return;
    std::size_t c = capacity == 0 ? cap : capacity;
    while (c < cap) c = c + c / 2 + 1;
    grow(x, "x", c); grow(v, "v", c); grow(omega, "omega", c);
    grow(q, "q", c); grow(f, "f", c); grow(torque, "torque", c);
    grow(species, "species", c); grow(id, "id", c);
    capacity = c;
  }

 private:
  // `view` replaced by a zero-filled View of length c that starts with its old contents.
  template <class V>
  static void grow(V& view, const char* label, std::size_t c) {
    V bigger(std::string(label), c);
    const std::size_t n = std::min<std::size_t>(view.extent(0), c);
    if (n > 0) {
      const auto old = std::make_pair(std::size_t(0), n);
      if constexpr (unsigned(V::rank) == 1u) {
        Kokkos::deep_copy(Kokkos::subview(bigger, old), Kokkos::subview(view, old));
      } else {
        Kokkos::deep_copy(Kokkos::subview(bigger, old, Kokkos::ALL()), Kokkos::subview(view, old, Kokkos::ALL()));
      }
    }
    view = bigger;
  }
};

// Host copy of the particle state, used by I/O, checkpoints, analysis and tests.
struct HostParticles {
  std::size_t n = 0;
  Kokkos::View<double* [3], Kokkos::HostSpace> x, v, omega;
  Kokkos::View<double* [4], Kokkos::HostSpace> q;
  Kokkos::View<int*, Kokkos::HostSpace> species;
  Kokkos::View<std::int64_t*, Kokkos::HostSpace> id;

  // Zero-filled by this thread: a View's own initialisation would run on the default host
  // execution space (OpenMP), which a Serial run must not wake, least of all on a loaded machine.
  void allocate(std::size_t count) {
    n = count;
    make(x, "hx"); make(v, "hv"); make(omega, "homega"); make(q, "hq"); make(species, "hspecies"); make(id, "hid");
  }

 private:
  template <class V>
  void make(V& view, const char* label) {
    view = V(Kokkos::view_alloc(std::string(label), Kokkos::WithoutInitializing), n);
    std::fill_n(view.data(), view.span(), typename V::non_const_value_type{});
  }
};

// The same particles in increasing id (a copy; h itself when it already is).
inline HostParticles in_id_order(const HostParticles& h) {
  bool sorted = true;
  for (std::size_t i = 1; i < h.n && sorted; ++i) sorted = h.id(i - 1) < h.id(i);
  if (sorted) return h;
  std::vector<std::size_t> o(h.n);
  std::iota(o.begin(), o.end(), std::size_t(0));
  std::sort(o.begin(), o.end(), [&](std::size_t a, std::size_t b) { return h.id(a) < h.id(b); });
  HostParticles s;
  s.allocate(h.n);
  for (std::size_t k = 0; k < h.n; ++k) {
    const std::size_t i = o[k];
    for (int d = 0; d < 3; ++d) { s.x(k, d) = h.x(i, d); s.v(k, d) = h.v(i, d); s.omega(k, d) = h.omega(i, d); }
    for (int d = 0; d < 4; ++d) s.q(k, d) = h.q(i, d);
    s.species(k) = h.species(i);
    s.id(k) = h.id(i);
  }
  return s;
}

}  // namespace tumbler
