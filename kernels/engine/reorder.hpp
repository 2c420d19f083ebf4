// Particles reordered by cell at a rebuild, for memory locality: every per-particle array moves
// with them (ids, orientations, wall springs). Force and torque are not moved: the opening pass
// has cleared them and the pair pass sums them anew.
//
// One scratch array of three double columns serves every array: a three-column array of the
// scratch's own type (positions; in a double run also velocities and spins) is gathered into it
// and swapped in; any other array is gathered three columns at a time and copied back. The
// scratch is the caller's: the engine lends the build positions, which the rebuild overwrites
// next (no memory of its own, instead of a copy of every array: 140 B a particle in double).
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
// Element (i, c) of a one- or two-column-indexed array (a rank-1 array has one column).
template <class V>
KOKKOS_INLINE_FUNCTION auto& column_ref(const V& v, int i, int c) {
  if constexpr (unsigned(V::rank) == 1u) return v(i);
  else return v(i, c);
}
template <class V>
int columns_of(const V& v) {
  if constexpr (unsigned(V::rank) == 1u) return 1;
  else return int(v.extent(1));
}

// v's first n rows in the order perm (v(i) = old v(perm(i))). An array shaped and typed like the
// scratch is gathered into it and swapped in; any other (values that fit a double exactly: reals
// and ints) is gathered three columns at a time and copied back.
// A function, not a lambda: nvcc takes no device lambda inside a generic lambda.
template <class Exec, class V, class S, class Perm>
void permute_rows(V& v, S& scratch, const Perm& perm, int n) {
  auto tmp = scratch;
  auto src = v;
  if constexpr (std::is_same_v<V, S>) {
    Kokkos::parallel_for("tumbler::permute3", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      const int s = perm(i);
      tmp(i, 0) = src(s, 0); tmp(i, 1) = src(s, 1); tmp(i, 2) = src(s, 2);
    });
    std::swap(v, scratch);
  } else {
    using T = typename V::non_const_value_type;
    const int cols = columns_of(v);
    for (int c0 = 0; c0 < cols; c0 += 3) {
      const int nc = cols - c0 < 3 ? cols - c0 : 3;
      Kokkos::parallel_for("tumbler::permute_gather", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const int s = perm(i);
        for (int c = 0; c < nc; ++c) tmp(i, c) = double(column_ref(src, s, c0 + c));
      });
      Kokkos::parallel_for("tumbler::permute_back", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        for (int c = 0; c < nc; ++c) column_ref(src, i, c0 + c) = T(tmp(i, c));
      });
    }
  }
}
}  // namespace detail

template <class Real, class Exec>
struct ParticleReorder {
  using mem = typename Exec::memory_space;
  using Store = ParticleStore<Real, Exec>;
  typename Store::IdView scratch_id;  // after apply(): the ids in the previous order

  // Reorders the first n particles as grid.sorted lists them; returns the ids in the previous
  // order. The grid is left describing the reordered particles: particle k now in cell
  // cell_of(sorted(k)), each cell's particles consecutive (no second binning). scratch: three
  // double columns of at least p.capacity rows whose contents may be lost (it may come back
  // holding another array's storage). also: one more position array moved with the particles.
  typename Store::IdView apply(Store& p, Kokkos::View<Real**, mem>& wall_history, CellGrid<Real, Exec>& grid, int n,
                               typename Store::PositionView& scratch, typename Store::PositionView* also = nullptr) {
    auto perm = grid.sorted;
    detail::ensure_rows(scratch, p.capacity, "permute_scratch");
    detail::permute_rows<Exec>(p.x, scratch, perm, n);
    if (also != nullptr) detail::permute_rows<Exec>(*also, scratch, perm, n);
    detail::permute_rows<Exec>(p.v, scratch, perm, n);
    detail::permute_rows<Exec>(p.omega, scratch, perm, n);
    detail::permute_rows<Exec>(p.q, scratch, perm, n);
    detail::permute_rows<Exec>(p.species, scratch, perm, n);
    if (wall_history.extent(1) > 0) detail::permute_rows<Exec>(wall_history, scratch, perm, n);
    permute_ids(p, perm, n);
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
  void permute_ids(Store& p, const Kokkos::View<int*, mem>& perm, int n) {
    detail::ensure_rows(scratch_id, p.capacity, "permi");
    auto ti = scratch_id; auto si = p.id;
    Kokkos::parallel_for("tumbler::permute_ids", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) { ti(i) = si(perm(i)); });
    std::swap(p.id, scratch_id);  // scratch_id now holds the ids in the previous order
  }
};

}  // namespace tumbler
