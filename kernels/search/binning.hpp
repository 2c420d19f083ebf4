// Uniform-grid binning: a cell index per particle and a counting sort (parallel scan) that groups
// particles by cell. Cells are at least `cell_size` wide; within a cell particles are ordered by
// index, so the result is deterministic on every backend.
#pragma once

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <string>

#include "core/vec3.hpp"
#include "kernels/search/domain.hpp"

namespace tumbler {

// One ensemble member's grid inside a batch's (kernels/engine/members.hpp): the grid the member
// would bin into alone (origin, cell edges and dims from its own particles), its z layers after
// the previous member's with one empty layer between. The stencil (neighbor_list.hpp) walks the
// batch's dims, so it never reaches another member, and a cell's neighbours come in the order they
// come alone: a member's lists and particle order are those of its run alone.
template <class Real>
struct MemberGrid {
  Real origin[3] = {0, 0, 0};
  Real cell[3] = {1, 1, 1};
  int dims[3] = {1, 1, 1};
  int zbase = 0;
};

template <class Real, class Exec>
struct CellGrid {
  using mem = typename Exec::memory_space;
  Real origin[3] = {0, 0, 0};
  Real cell[3] = {1, 1, 1};  // cell edge per direction
  int dims[3] = {1, 1, 1};
  bool periodic[3] = {false, false, false};
  Kokkos::View<int*, mem> cell_of;     // (N) cell index of each particle
  Kokkos::View<int*, mem> offsets;     // (ncells + 1) start of each cell in `sorted`
  Kokkos::View<int*, mem> sorted;      // (N) particle indices grouped by cell
  Kokkos::View<int*, mem> scratch;     // (N) scratch for callers that reorder particles
  Kokkos::View<MemberGrid<Real>*, mem> members;  // a batch's member grids (bin_member_particles), else empty
  Kokkos::View<Real* [6], mem> member_boxes;     // bin_member_particles' scratch: each member's box
  Kokkos::View<int*, mem> member_counts;         // ... and particle count
  int ncells() const { return dims[0] * dims[1] * dims[2]; }

  KOKKOS_INLINE_FUNCTION int coord(int d, Real xd) const {
    int c = int(kmath::floor((xd - origin[d]) / cell[d]));
    if (periodic[d]) { c %= dims[d]; if (c < 0) c += dims[d]; }
    return c < 0 ? 0 : (c >= dims[d] ? dims[d] - 1 : c);  // outliers join the edge cells
  }
  KOKKOS_INLINE_FUNCTION int index(int cx, int cy, int cz) const { return (cz * dims[1] + cy) * dims[0] + cx; }
};

namespace detail {
template <class Real>
struct MinMax3 {
  Real lo[3], hi[3];
  KOKKOS_INLINE_FUNCTION MinMax3() {
    for (int d = 0; d < 3; ++d) { lo[d] = Kokkos::reduction_identity<Real>::min(); hi[d] = Kokkos::reduction_identity<Real>::max(); }
  }
  KOKKOS_INLINE_FUNCTION MinMax3& operator+=(const MinMax3& o) {
    for (int d = 0; d < 3; ++d) { lo[d] = tmin(lo[d], o.lo[d]); hi[d] = tmax(hi[d], o.hi[d]); }
    return *this;
  }
  // Kokkos 3.4 joins reductions through volatile references.
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile MinMax3& o) volatile {
    for (int d = 0; d < 3; ++d) {
      lo[d] = o.lo[d] < lo[d] ? o.lo[d] : lo[d];
      hi[d] = hi[d] < o.hi[d] ? o.hi[d] : hi[d];
    }
  }
};
}  // namespace detail
}  // namespace tumbler

namespace Kokkos {
template <class Real>
struct reduction_identity<tumbler::detail::MinMax3<Real>> {
  KOKKOS_FORCEINLINE_FUNCTION static tumbler::detail::MinMax3<Real> sum() { return {}; }
};
}  // namespace Kokkos

namespace tumbler {

namespace detail {
// The counting sort of n particles into g's cells, cell_fn(i) giving particle i's cell (< 0: in
// none, and then not in `sorted`, which lists the particles in cells first to last).
template <class Real, class Exec, class CellFn>
void sort_into_cells(CellGrid<Real, Exec>& g, int n, const CellFn& cell_fn) {
  using mem = typename Exec::memory_space;
  const int nc = g.ncells();
  // Storage grows by a quarter when it must and is kept between calls.
  const int ncap = n + n / 4 + 16;
  if (int(g.cell_of.extent(0)) < n) g.cell_of = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "cell_of"), ncap);
  if (int(g.sorted.extent(0)) < n) g.sorted = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "cell_sorted"), ncap);
  if (int(g.scratch.extent(0)) < n) g.scratch = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "cell_scratch"), ncap);
  if (int(g.offsets.extent(0)) < nc + 1) g.offsets = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "cell_offsets"), nc + nc / 4 + 1);
  auto cell_of = g.cell_of;
  auto sorted = g.sorted;
  auto offsets = g.offsets;
  // A counting sort in one array: the counts, their running sums in place (the end of each
  // cell), and a fill that counts each cell's cursor down from its end to its start.
  Kokkos::deep_copy(Exec(), Kokkos::subview(offsets, std::make_pair(0, nc + 1)), 0);
  Kokkos::parallel_for(
      "tumbler::bin_count", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const int c = cell_fn(i);
        cell_of(i) = c;
        if (c >= 0) Kokkos::atomic_add(&offsets(c), 1);
      });
  Kokkos::parallel_scan(
      "tumbler::bin_scan", Kokkos::RangePolicy<Exec>(0, nc + 1), KOKKOS_LAMBDA(int c, int& acc, bool final) {
        acc += offsets(c);
        if (final) offsets(c) = acc;
      });
  Kokkos::parallel_for(
      "tumbler::bin_fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int r) {
        const int i = n - 1 - r;  // on one thread each cell fills in index order (the sort below then moves nothing)
        const int c = cell_of(i);
        if (c >= 0) sorted(Kokkos::atomic_fetch_sub(&offsets(c), 1) - 1) = i;
      });
  // Deterministic order inside each cell (cells hold a handful of particles: insertion sort).
  Kokkos::parallel_for(
      "tumbler::bin_order", Kokkos::RangePolicy<Exec>(0, nc), KOKKOS_LAMBDA(int c) {
        const int b = offsets(c), e = offsets(c + 1);
        for (int k = b + 1; k < e; ++k) {
          const int v = sorted(k);
          int m = k - 1;
          while (m >= b && sorted(m) > v) { sorted(m + 1) = sorted(m); --m; }
          sorted(m + 1) = v;
        }
      });
}

// A particle's cell in an open or periodic grid.
template <class Real, class Exec, class XView>
struct GridCellOf {
  CellGrid<Real, Exec> grid;
  XView x;
  KOKKOS_INLINE_FUNCTION int operator()(int i) const { return grid.index(grid.coord(0, x(i, 0)), grid.coord(1, x(i, 1)), grid.coord(2, x(i, 2))); }
};
}  // namespace detail


// Bounding box of the first n positions.
template <class Real, class Exec, class XView>
detail::MinMax3<Real> bounding_box(const XView& x, int n) {
  detail::MinMax3<Real> box;
  Kokkos::parallel_reduce(
      "tumbler::bounding_box", Kokkos::RangePolicy<Exec>(0, n),
      KOKKOS_LAMBDA(int i, detail::MinMax3<Real>& b) {
        for (int d = 0; d < 3; ++d) { b.lo[d] = tmin(b.lo[d], Real(x(i, d))); b.hi[d] = tmax(b.hi[d], Real(x(i, d))); }
      },
      Kokkos::Sum<detail::MinMax3<Real>>(box));
  return box;
}

namespace detail {
// One open direction of a grid: from the particles' lo to hi (none: lo = hi = 0), half a cell
// of margin each side, cells of cell_size.
template <class Real>
void fit_open_direction(Real lo, Real hi, Real cell_size, Real& origin, Real& cell, int& dims) {
  origin = lo - Real(0.5) * cell_size;
  const Real extent = hi - lo + cell_size;
  dims = int(kmath::ceil(extent / cell_size));
  if (dims < 1) dims = 1;
  cell = cell_size;
}
// Coarsens the open directions (the longest first) until the grid holds at most max_cells.
template <class Real>
void coarsen_to_cap(int dims[3], Real cell[3], const bool periodic[3], long max_cells) {
  while (long(dims[0]) * dims[1] * dims[2] > max_cells) {
    int d = 0;
    for (int k = 1; k < 3; ++k) if (!periodic[k] && dims[k] > dims[d]) d = k;
    if (periodic[d] || dims[d] <= 1) break;
    dims[d] = (dims[d] + 1) / 2;
    cell[d] *= Real(2);
  }
}
}  // namespace detail

// Bins n particles. Open directions span the particles' bounding box; periodic directions span
// the domain with at least 3 cells (so the 27-cell stencil never visits a cell twice).
// max_cells caps the grid (a particle far away must not make it huge): cells grow instead.
template <class Real, class Exec, class XView>
void bin_particles(const XView& x, int n, Real cell_size, const Domain<Real>& dom, CellGrid<Real, Exec>& g,
                   long max_cells = -1) {
  const auto box = bounding_box<Real, Exec>(x, n);
  if (max_cells < 0) max_cells = 8L * (n > 0 ? n : 1) + 27;
  for (int d = 0; d < 3; ++d) {
    g.periodic[d] = dom.periodic[d];
    if (dom.periodic[d]) {
      const Real L = dom.length(d);
      g.origin[d] = dom.lo[d];
      int m = int(L / cell_size);
      g.dims[d] = m < 3 ? 3 : m;
      g.cell[d] = L / Real(g.dims[d]);
    } else {
      detail::fit_open_direction(n > 0 ? box.lo[d] : Real(0), n > 0 ? box.hi[d] : Real(0), cell_size, g.origin[d], g.cell[d], g.dims[d]);
    }
  }
  detail::coarsen_to_cap(g.dims, g.cell, g.periodic, max_cells);
  detail::sort_into_cells(g, n, detail::GridCellOf<Real, Exec, XView>{g, x});
}

namespace detail {
// Atomic min and max of a real (compare-and-swap: Kokkos has them for integers only).
template <class Real>
KOKKOS_INLINE_FUNCTION void atomic_min_real(Real* dest, Real v) {
  Real old = *dest;
  while (v < old) {
    const Real seen = Kokkos::atomic_compare_exchange(dest, old, v);
    if (seen == old) break;
    old = seen;
  }
}
template <class Real>
KOKKOS_INLINE_FUNCTION void atomic_max_real(Real* dest, Real v) {
  Real old = *dest;
  while (v > old) {
    const Real seen = Kokkos::atomic_compare_exchange(dest, old, v);
    if (seen == old) break;
    old = seen;
  }
}

// A batch particle's cell: its member's grid, placed in the batch's (MemberGrid).
template <class Real, class Exec, class XView, class MemberOf>
struct MemberCellOf {
  Kokkos::View<const MemberGrid<Real>*, typename Exec::memory_space> members;
  int nx, ny;
  MemberOf member_of;
  XView x;
  KOKKOS_INLINE_FUNCTION int operator()(int i) const {
    const int m = member_of(i);
    if (m < 0) return -1;
    const MemberGrid<Real>& g = members(m);
    int c[3];
    for (int d = 0; d < 3; ++d) {
      const int k = int(kmath::floor((Real(x(i, d)) - g.origin[d]) / g.cell[d]));
      c[d] = k < 0 ? 0 : (k >= g.dims[d] ? g.dims[d] - 1 : k);  // outliers join the edge cells
    }
    return ((g.zbase + c[2]) * ny + c[1]) * nx + c[0];
  }
};
}  // namespace detail

// Bins the n particles of a batch of ensemble members (kernels/engine/members.hpp) in open space:
// member_of(i) is particle i's member, < 0 for one leaving the batch (it goes in no cell). Each
// member gets the grid bin_particles would give it alone: its own bounding box, the same cap on
// cells, the same coarsening. Returns how many particles are in cells (those listed in g.sorted).
template <class Real, class Exec, class XView, class MemberOf>
int bin_member_particles(const XView& x, int n, const MemberOf& member_of, int members, Real cell_size, CellGrid<Real, Exec>& g) {
  using mem = typename Exec::memory_space;
  const auto raw = [](const char* label) { return Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)); };
  if (int(g.member_boxes.extent(0)) < members) {
    g.member_boxes = Kokkos::View<Real* [6], mem>(raw("member_boxes"), members);
    g.member_counts = Kokkos::View<int*, mem>(raw("member_counts"), members);
  }
  auto box = g.member_boxes;
  auto count = g.member_counts;
  Kokkos::parallel_for("tumbler::member_boxes_init", Kokkos::RangePolicy<Exec>(0, members), KOKKOS_LAMBDA(int m) {
    for (int d = 0; d < 3; ++d) { box(m, d) = Kokkos::reduction_identity<Real>::min(); box(m, 3 + d) = Kokkos::reduction_identity<Real>::max(); }
    count(m) = 0;
  });
  // Runs of particles of one member (the store is in member order after a rebuild, new particles
  // at its end) are boxed in registers, each run then merged by atomics: a handful a chunk.
  constexpr int kChunk = 64;
  Kokkos::parallel_for("tumbler::member_boxes", Kokkos::RangePolicy<Exec>(0, (n + kChunk - 1) / kChunk), KOKKOS_LAMBDA(int c) {
    const int end = (c + 1) * kChunk < n ? (c + 1) * kChunk : n;
    int cur = -1, k = 0;
    Real lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    const auto flush = [&]() {
      if (cur < 0 || k == 0) return;
      for (int d = 0; d < 3; ++d) {
        detail::atomic_min_real(&box(cur, d), lo[d]);
        detail::atomic_max_real(&box(cur, 3 + d), hi[d]);
      }
      Kokkos::atomic_add(&count(cur), k);
    };
    for (int i = c * kChunk; i < end; ++i) {
      const int m = member_of(i);
      if (m < 0) continue;
      if (m != cur) {
        flush();
        cur = m;
        k = 0;
        for (int d = 0; d < 3; ++d) { lo[d] = Kokkos::reduction_identity<Real>::min(); hi[d] = Kokkos::reduction_identity<Real>::max(); }
      }
      for (int d = 0; d < 3; ++d) { lo[d] = tmin(lo[d], Real(x(i, d))); hi[d] = tmax(hi[d], Real(x(i, d))); }
      ++k;
    }
    flush();
  });
  const auto hbox = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), box);
  const auto hcount = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), count);
  if (int(g.members.extent(0)) < members) g.members = Kokkos::View<MemberGrid<Real>*, mem>(raw("member_grids"), members);
  auto hg = Kokkos::create_mirror_view(g.members);
  int kept = 0, nx = 1, ny = 1, nz = 0;
  for (int m = 0; m < members; ++m) {
    const int nm = hcount(m);
    kept += nm;
    MemberGrid<Real> mg;
    for (int d = 0; d < 3; ++d)
      detail::fit_open_direction(nm > 0 ? hbox(m, d) : Real(0), nm > 0 ? hbox(m, 3 + d) : Real(0), cell_size, mg.origin[d], mg.cell[d], mg.dims[d]);
    const bool open[3] = {false, false, false};
    detail::coarsen_to_cap(mg.dims, mg.cell, open, 8L * (nm > 0 ? nm : 1) + 27);
    mg.zbase = nz;
    nz += mg.dims[2] + 1;  // one empty layer before the next member
    nx = std::max(nx, mg.dims[0]);
    ny = std::max(ny, mg.dims[1]);
    hg(m) = mg;
  }
  Kokkos::deep_copy(g.members, hg);
  for (int d = 0; d < 3; ++d) { g.periodic[d] = false; g.origin[d] = 0; g.cell[d] = cell_size; }
  g.dims[0] = nx; g.dims[1] = ny; g.dims[2] = std::max(1, nz - 1);
  detail::sort_into_cells(g, n, detail::MemberCellOf<Real, Exec, XView, MemberOf>{g.members, nx, ny, member_of, x});
  return kept;
}

}  // namespace tumbler
