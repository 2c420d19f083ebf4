// Verlet neighbour lists in compressed rows (CSR), built from a CellGrid: pairs whose bounding
// spheres come within `skin`. A half list holds each pair once, in one of two ways:
//  - by id: in the row of the particle with the smaller persistent id, so a pair keeps its owner
//    when a rebuild renumbers the particles (the per-pair state in contact_history.hpp is then
//    found in the same owner's old row, with the same roles: no sign or frame swap). Every
//    particle looks through all 27 cells around it. Pairs whose state has a frame (superquadrics)
//    need it.
//  - by cell: in the row of the particle whose cell comes first (the same cell: the smaller
//    row), so each particle looks through its own cell and the 13 after it, half the candidates
//    and no id read. A pair's roles may swap at a rebuild; its state must then be antisymmetric
//    (a sphere's spring: the other particle's spring is its negative) and the carry finds it in
//    the partner's old row.
// A full list holds each pair from both sides.
//
// Lists are typed: a classifier puts every pair into one of NT lists (for instance sphere–sphere,
// sphere–superquadric, superquadric–superquadric), each evaluated by its own kernel. The lists
// know nothing of physics; contact_history.hpp carries per-pair state.
#pragma once

#include <Kokkos_Core.hpp>

#include <climits>
#include <cstdint>
#include <type_traits>

#include "kernels/search/binning.hpp"

namespace tumbler {

template <class Exec>
struct NeighborList {
  using mem = typename Exec::memory_space;
  Kokkos::View<int*, mem> offsets;    // (n + 1) start of each owner's row
  Kokkos::View<int*, mem> neighbors;  // (>= pairs) partner of each entry
  Kokkos::View<int*, mem> owner;      // (>= pairs) owner row of each entry, for pair-parallel kernels;
                                      // empty for a list built without it (row kernels only)
  int n = 0;
  int pairs = 0;
  bool half = true;
};

// Every pair goes to list 0.
struct SingleListType {
  KOKKOS_INLINE_FUNCTION int operator()(int, int) const { return 0; }
};

// Visits every candidate partner j of particle i within the cutoff r_i + r_j + skin (half list:
// only partners with a larger id, or by_cell only those in a later cell or later in i's own).
template <class Real, class Exec, class XView, class IdView, class RadiusFn>
struct PairStencil {
  XView x;
  IdView id;
  RadiusFn radius_of;
  Real skin;
  Domain<Real> domain;
  CellGrid<Real, Exec> g;
  bool half;
  bool by_cell = false;  // a half list's owner by cell order, not by id (above)
  // Particles from this index on are another rank's (ghosts): a pair of two ghosts is that rank's
  // business, and none is listed here.
  int ghost_begin = INT_MAX;

  // Distances in the positions' own precision (double positions in a float run).
  using P = std::remove_const_t<typename XView::value_type>;

  template <class F>
  KOKKOS_INLINE_FUNCTION void visit(int i, F& f) const {
    const Domain<P> pd = domain_cast<P>(domain);
    const Vec3<P> xi = load3<P>(x, i);
    const Real ri = radius_of(i);
    const bool forward = half && by_cell;
    const bool by_id = half && !by_cell;
    const std::int64_t idi = by_id ? std::int64_t(id(i)) : std::int64_t(0);
    const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
    const int c = g.cell_of(i);
    const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
    for (int dz = -1; dz <= 1; ++dz) {
      int z = cz + dz;
      if (g.periodic[2]) z = (z + nz) % nz; else if (z < 0 || z >= nz) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        int y = cy + dy;
        if (g.periodic[1]) y = (y + ny) % ny; else if (y < 0 || y >= ny) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int order = (dz * 3 + dy) * 3 + dx;  // < 0: a cell before i's, 0: i's own
          if (forward && order < 0) continue;
          int xx = cx + dx;
          if (g.periodic[0]) xx = (xx + nx) % nx; else if (xx < 0 || xx >= nx) continue;
          const int cc = g.index(xx, y, z);
          for (int k = g.offsets(cc); k < g.offsets(cc + 1); ++k) {
            const int j = g.sorted(k);
            if (j == i || (by_id && id(j) <= idi) || (forward && order == 0 && j < i) || (i >= ghost_begin && j >= ghost_begin)) continue;
            const Real cut = ri + radius_of(j) + skin;
            const Vec3<Real> d(pd.separation(xi, load3<P>(x, j)));
            if (norm2(d) < cut * cut) f(j);
          }
        }
      }
    }
  }
};

namespace detail {
template <int NT, class Exec>
struct ListViews {
  Kokkos::View<int*, typename Exec::memory_space> v[NT];
};
}  // namespace detail

// Rows a build copies from the previous lists instead of searching (a batch's members that need
// no rebuild, kernels/engine/members.hpp): keep(i) says whether row i does; its previous row is
// prev_row(i) and a previous partner row r is now row now_row(r). The copy is what the search
// would find: the same particles at the same build positions, in the same order.
template <int NT, class Exec>
struct KeptRows {
  using mem = typename Exec::memory_space;
  Kokkos::View<const int*, mem> prev_row, now_row;
  Kokkos::View<const int*, mem> prev_offsets[NT], prev_neighbors[NT];
};
struct NoKeptRows {
  KOKKOS_INLINE_FUNCTION bool operator()(int) const { return false; }
};

// Builds NT typed lists: list type_of(i, j) receives the pair. radius_of(i) gives the bounding
// radius of particle i, id(i) its persistent id. Storage is kept between builds (it grows by a
// quarter when it must), so a rebuild allocates nothing in the steady state. Only the lists whose
// bit is set in owner_lists get the owner of each entry (pair-parallel kernels need it; row
// kernels do not, and it costs 4 B an entry). by_cell: a half list's owners by cell (above).
// keep, kept: rows copied from the previous lists (KeptRows; NoKeptRows: none). ghost_begin: the
// first ghost row (PairStencil).
template <int NT, class Real, class Exec, class XView, class IdView, class RadiusFn, class TypeFn, class Keep = NoKeptRows>
void build_typed_neighbor_lists(const XView& x, const IdView& id, int n, const RadiusFn& radius_of, const TypeFn& type_of,
                                Real skin, const Domain<Real>& dom, const CellGrid<Real, Exec>& grid, bool half,
                                NeighborList<Exec>* lists, unsigned owner_lists = ~0u, bool by_cell = false, const Keep& keep = {},
                                const KeptRows<NT, Exec>& kept = {}, int ghost_begin = INT_MAX) {
  using mem = typename Exec::memory_space;
  detail::ListViews<NT, Exec> off, nb, own;
  for (int t = 0; t < NT; ++t) {
    NeighborList<Exec>& l = lists[t];
    l.n = n;
    l.half = half;
    // Storage that must grow is released first: a build writes all of it anew.
    if (int(l.offsets.extent(0)) < n + 1) {
      l.offsets = Kokkos::View<int*, mem>();
      l.offsets = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "nl_offsets"), n + n / 4 + 1);
    }
    off.v[t] = l.offsets;
  }
  const PairStencil<Real, Exec, XView, IdView, RadiusFn> stencil{x, id, radius_of, skin, dom, grid, half, by_cell, ghost_begin};
  Kokkos::parallel_for(
      "tumbler::nl_count", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        if (keep(i)) {
          const int r = kept.prev_row(i);
          for (int t = 0; t < NT; ++t) off.v[t](i) = kept.prev_offsets[t](r + 1) - kept.prev_offsets[t](r);
          return;
        }
        int count[NT];
        for (int t = 0; t < NT; ++t) count[t] = 0;
        auto counter = [&](int j) { count[type_of(i, j)] += 1; };
        stencil.visit(i, counter);
        for (int t = 0; t < NT; ++t) off.v[t](i) = count[t];
      });
  for (int t = 0; t < NT; ++t) {
    auto offsets = off.v[t];
    int total = 0;
    Kokkos::parallel_scan(
        "tumbler::nl_scan", Kokkos::RangePolicy<Exec>(0, n + 1), KOKKOS_LAMBDA(int i, int& acc, bool final) {
          const int k = i < n ? offsets(i) : 0;
          if (final) offsets(i) = acc;
          acc += k;
        },
        total);
    NeighborList<Exec>& l = lists[t];
    l.pairs = total;
    if (int(l.neighbors.extent(0)) < total) {
      l.neighbors = Kokkos::View<int*, mem>();
      l.neighbors = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "nl_neighbors"), total + total / 4 + 16);
    }
    if (!((owner_lists >> t) & 1u)) {
      l.owner = Kokkos::View<int*, mem>();
    } else if (int(l.owner.extent(0)) < total) {
      l.owner = Kokkos::View<int*, mem>();
      l.owner = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "nl_owner"), total + total / 4 + 16);
    }
    nb.v[t] = l.neighbors;
    own.v[t] = l.owner;
  }
  Kokkos::parallel_for(
      "tumbler::nl_fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        int slot[NT];
        for (int t = 0; t < NT; ++t) slot[t] = off.v[t](i);
        if (keep(i)) {
          const int r = kept.prev_row(i);
          for (int t = 0; t < NT; ++t)
            for (int e = kept.prev_offsets[t](r); e < kept.prev_offsets[t](r + 1); ++e) {
              nb.v[t](slot[t]) = kept.now_row(kept.prev_neighbors[t](e));
              if (own.v[t].data() != nullptr) own.v[t](slot[t]) = i;
              slot[t] += 1;
            }
          return;
        }
        auto filler = [&](int j) {
          const int t = type_of(i, j);
          nb.v[t](slot[t]) = j;
          if (own.v[t].data() != nullptr) own.v[t](slot[t]) = i;
          slot[t] += 1;
        };
        stencil.visit(i, filler);
      });
}

// One untyped list.
template <class Real, class Exec, class XView, class IdView, class RadiusFn, class Keep = NoKeptRows>
void build_neighbor_list(const XView& x, const IdView& id, int n, const RadiusFn& radius_of, Real skin,
                         const Domain<Real>& dom, const CellGrid<Real, Exec>& grid, bool half, NeighborList<Exec>& list,
                         bool with_owner = true, bool by_cell = false, const Keep& keep = {}, const KeptRows<1, Exec>& kept = {},
                         int ghost_begin = INT_MAX) {
  build_typed_neighbor_lists<1>(x, id, n, radius_of, SingleListType{}, skin, dom, grid, half, &list, with_owner ? 1u : 0u, by_cell, keep, kept,
                                ghost_begin);
}

}  // namespace tumbler
