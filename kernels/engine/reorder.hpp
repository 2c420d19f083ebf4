// Particles reordered by cell at a rebuild, for memory locality: every per-particle array moves
// with them (ids, orientations, wall springs), through scratch arrays kept between rebuilds and
// swapped in. Force and torque are not moved: the opening pass has cleared them and the pair
// pass sums them anew.
#pragma once

#include <Kokkos_Core.hpp>

#include <string>
#include <type_traits>
#include <utility>

#include "core/particles.hpp"
#include "kernels/search/binning.hpp"

namespace tumbler {

namespace detail {
// View of at least n rows (the contents are not kept).
template <class V>
void ensure_rows(V& v, std::size_t n, const char* label) {
  if (v.extent(0) < n) v = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), n);
}
template <class V>
void ensure_rows(V& v, std::size_t n, std::size_t cols, const char* label) {
  if (v.extent(0) < n || v.extent(1) != cols) v = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), n, cols);
}
// v's first n rows in the order perm (v(i) = old v(perm(i))), through scratch, which is swapped in.
// A function, not a lambda: nvcc takes no device lambda inside a generic lambda.
template <class Exec, class V, class Perm>
void permute_rows3(V& v, V& scratch, const Perm& perm, int n) {
  auto tmp = scratch;
  auto src = v;
  Kokkos::parallel_for("tumbler::permute3", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    const int s = perm(i);
    tmp(i, 0) = src(s, 0); tmp(i, 1) = src(s, 1); tmp(i, 2) = src(s, 2);
  });
  std::swap(v, scratch);
}
}  // namespace detail

template <class Real, class Exec>
struct ParticleReorder {
  using mem = typename Exec::memory_space;
  using Store = ParticleStore<Real, Exec>;
  typename Store::Vec3View scratch3;
  typename Store::PositionView scratch_x;  // float runs only (positions are double)
  typename Store::QuatView scratch4;
  typename Store::IntView scratch_species;
  typename Store::IdView scratch_id;  // after apply(): the ids in the previous order
  Kokkos::View<Real**, mem> scratch_wall;

  // Reorders the first n particles as grid.sorted lists them; returns the ids in the previous
  // order. The grid is left describing the reordered particles: particle k now in cell
  // cell_of(sorted(k)), each cell's particles consecutive (no second binning).
  typename Store::IdView apply(Store& p, Kokkos::View<Real**, mem>& wall_history, CellGrid<Real, Exec>& grid, int n) {
    auto perm = grid.sorted;
    detail::ensure_rows(scratch3, p.capacity, "perm3");
    if constexpr (std::is_same_v<typename Store::PositionView, typename Store::Vec3View>) {
      detail::permute_rows3<Exec>(p.x, scratch3, perm, n);
    } else {
      detail::ensure_rows(scratch_x, p.capacity, "permx");
      detail::permute_rows3<Exec>(p.x, scratch_x, perm, n);
    }
    detail::permute_rows3<Exec>(p.v, scratch3, perm, n);
    detail::permute_rows3<Exec>(p.omega, scratch3, perm, n);
    permute_rest(p, wall_history, perm, n);
    auto cell_of = grid.cell_of;
    auto sorted = grid.sorted;
    auto cell_new = grid.scratch;
    Kokkos::parallel_for("tumbler::permute_cells", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int k) { cell_new(k) = cell_of(sorted(k)); });
    Kokkos::parallel_for("tumbler::identity_order", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int k) { sorted(k) = k; });
    std::swap(grid.cell_of, grid.scratch);
    return scratch_id;
  }

  // Public because nvcc rejects an extended (KOKKOS_LAMBDA) lambda whose enclosing member function
  // is private or protected; a step of apply(), not part of the interface.
  void permute_rest(Store& p, Kokkos::View<Real**, mem>& wall_history, const Kokkos::View<int*, mem>& perm, int n) {
    detail::ensure_rows(scratch4, p.capacity, "perm4");
    detail::ensure_rows(scratch_species, p.capacity, "perms");
    detail::ensure_rows(scratch_id, p.capacity, "permi");
    const std::size_t wc = wall_history.extent(1);
    detail::ensure_rows(scratch_wall, p.capacity, wc, "permw");
    auto tq = scratch4; auto sq = p.q;
    auto ts = scratch_species; auto ss = p.species;
    auto ti = scratch_id; auto si = p.id;
    auto tw = scratch_wall; auto sw = wall_history;
    const int nwc = int(wc);
    Kokkos::parallel_for("tumbler::permute_misc", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      const int s = perm(i);
      for (int d = 0; d < 4; ++d) tq(i, d) = sq(s, d);
      ts(i) = ss(s); ti(i) = si(s);
      for (int c = 0; c < nwc; ++c) tw(i, c) = sw(s, c);
    });
    std::swap(p.q, scratch4);
    std::swap(p.species, scratch_species);
    std::swap(p.id, scratch_id);  // scratch_id now holds the ids in the previous order
    std::swap(wall_history, scratch_wall);
  }
};

}  // namespace tumbler
