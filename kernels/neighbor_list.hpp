// Verlet neighbour list in compressed rows (CSR), built from a CellGrid: pairs whose bounding
// spheres come within `skin`. A half list holds each pair once (j > i); a full list holds it
// from both sides. The list knows nothing of physics; contact_history.hpp carries per-pair state.
#pragma once

#include <Kokkos_Core.hpp>

#include "kernels/binning.hpp"

namespace tumbler {

template <class Exec>
struct NeighborList {
  using mem = typename Exec::memory_space;
  Kokkos::View<int*, mem> offsets;    // (n + 1)
  Kokkos::View<int*, mem> neighbors;  // (offsets(n))
  int n = 0;
  int pairs = 0;
  bool half = true;
};

// Visits every candidate partner j of particle i within the cutoff r_i + r_j + skin.
template <class Real, class Exec, class XView, class RadiusFn>
struct PairStencil {
  XView x;
  RadiusFn radius_of;
  Real skin;
  Domain<Real> domain;
  CellGrid<Real, Exec> g;
  bool half;

  template <class F>
  KOKKOS_INLINE_FUNCTION void visit(int i, F& f) const {
    const Vec3<Real> xi = load3<Real>(x, i);
    const Real ri = radius_of(i);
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
          int xx = cx + dx;
          if (g.periodic[0]) xx = (xx + nx) % nx; else if (xx < 0 || xx >= nx) continue;
          const int cc = g.index(xx, y, z);
          for (int k = g.offsets(cc); k < g.offsets(cc + 1); ++k) {
            const int j = g.sorted(k);
            if (half ? j <= i : j == i) continue;
            const Real cut = ri + radius_of(j) + skin;
            const Vec3<Real> d = domain.separation(xi, load3<Real>(x, j));
            if (norm2(d) < cut * cut) f(j);
          }
        }
      }
    }
  }
};

// radius_of(i) gives the bounding radius of particle i (a functor, so species tables stay out).
template <class Real, class Exec, class XView, class RadiusFn>
void build_neighbor_list(const XView& x, int n, const RadiusFn& radius_of, Real skin, const Domain<Real>& dom,
                         const CellGrid<Real, Exec>& grid, bool half, NeighborList<Exec>& list) {
  using mem = typename Exec::memory_space;
  list.n = n;
  list.half = half;
  if (int(list.offsets.extent(0)) < n + 1) list.offsets = Kokkos::View<int*, mem>("nl_offsets", n + 1);
  auto offsets = list.offsets;
  const PairStencil<Real, Exec, XView, RadiusFn> stencil{x, radius_of, skin, dom, grid, half};

  Kokkos::parallel_for(
      "tumbler::nl_count", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        int count = 0;
        auto counter = [&](int) { ++count; };
        stencil.visit(i, counter);
        offsets(i) = count;
      });
  int total = 0;
  Kokkos::parallel_scan(
      "tumbler::nl_scan", Kokkos::RangePolicy<Exec>(0, n + 1), KOKKOS_LAMBDA(int i, int& acc, bool final) {
        const int k = i < n ? offsets(i) : 0;
        if (final) offsets(i) = acc;
        acc += k;
      },
      total);
  list.pairs = total;
  if (int(list.neighbors.extent(0)) < total) list.neighbors = Kokkos::View<int*, mem>("nl_neighbors", total + total / 4 + 16);
  auto neighbors = list.neighbors;
  Kokkos::parallel_for(
      "tumbler::nl_fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        int slot = offsets(i);
        auto filler = [&](int j) { neighbors(slot++) = j; };
        stencil.visit(i, filler);
      });
}

}  // namespace tumbler
