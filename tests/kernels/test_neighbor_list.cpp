// Binning + Verlet list against brute force: for random polydisperse configurations (size ratio
// 3:1) in open (walled) and periodic boxes, the list holds exactly the pairs within
// r_i + r_j + skin, no more, no less, on every backend, as half and as full list. A half list
// puts each pair in the row of the particle with the smaller persistent id (ids are a random
// permutation here, unrelated to the index); a half list by cell holds each pair once, in the row
// whose cell comes first; typed lists split the pairs by a classifier without losing or
// repeating any.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>
#include <set>
#include <utility>

#include "backends.hpp"
#include "kernels/search/contact_history.hpp"
#include "kernels/search/neighbor_list.hpp"

namespace tumbler {
namespace {

template <class C>
class NeighborListTest : public ::testing::Test {};
TYPED_TEST_SUITE(NeighborListTest, test::AllConfigs);

template <class Real, class Exec>
struct RadiusView {
  Kokkos::View<const Real*, typename Exec::memory_space> r;
  KOKKOS_INLINE_FUNCTION Real operator()(int i) const { return r(i); }
};

struct Config { int n; bool periodic[3]; double box; };

struct ModThree {
  KOKKOS_INLINE_FUNCTION int operator()(int i, int j) const { return (i + j) % 3; }
};

template <class Real, class Exec>
void check_against_brute_force(const Config& cfg, unsigned seed, bool half) {
  using mem = typename Exec::memory_space;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = cfg.n;
  Kokkos::View<Real* [3], mem> x("x", n);
  Kokkos::View<Real*, mem> r("r", n);
  Kokkos::View<std::int64_t*, mem> id("id", n);
  auto hx = Kokkos::create_mirror_view(x);
  auto hr = Kokkos::create_mirror_view(r);
  auto hid = Kokkos::create_mirror_view(id);
  std::vector<std::int64_t> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), std::int64_t(0));
  std::shuffle(perm.begin(), perm.end(), gen);
  for (int i = 0; i < n; ++i) hid(i) = perm[std::size_t(i)];
  Kokkos::deep_copy(id, hid);
  const double rmin = 0.01, rmax = 0.03;  // size ratio 3:1
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) hx(i, d) = Real(cfg.box * u(gen));
    hr(i) = Real(rmin + (rmax - rmin) * u(gen));
  }
  Kokkos::deep_copy(x, hx);
  Kokkos::deep_copy(r, hr);
  Domain<Real> dom;
  for (int d = 0; d < 3; ++d) { dom.lo[d] = 0; dom.hi[d] = Real(cfg.box); dom.periodic[d] = cfg.periodic[d]; }
  const Real skin = Real(0.005);
  CellGrid<Real, Exec> grid;
  bin_particles(x, n, Real(2 * rmax) + skin, dom, grid);
  NeighborList<Exec> nl;
  build_neighbor_list(x, id, n, RadiusView<Real, Exec>{r}, skin, dom, grid, half, nl);

  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.neighbors);
  std::set<std::pair<int, int>> got, want;
  for (int i = 0; i < n; ++i)
    for (int k = off(i); k < off(i + 1); ++k) {
      const bool fresh = got.insert({i, nb(k)}).second;
      EXPECT_TRUE(fresh) << "duplicate entry " << i << "," << nb(k);
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j || (half && hid(j) < hid(i))) continue;
      const Vec3<Real> d = dom.separation(Vec3<Real>{hx(i, 0), hx(i, 1), hx(i, 2)}, Vec3<Real>{hx(j, 0), hx(j, 1), hx(j, 2)});
      const Real cut = hr(i) + hr(j) + skin;
      if (norm2(d) < cut * cut) want.insert({i, j});
    }
  EXPECT_EQ(got, want) << "n = " << n << " half = " << half;
  EXPECT_EQ(nl.pairs, int(want.size()));
  auto own = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.owner);
  for (int i = 0; i < n; ++i)
    for (int k = off(i); k < off(i + 1); ++k) ASSERT_EQ(own(k), i) << "owner of entry " << k;

  // Typed: three lists by (i + j) % 3; together they hold the same pairs, each in its list.
  NeighborList<Exec> typed[3];
  build_typed_neighbor_lists<3>(x, id, n, RadiusView<Real, Exec>{r}, ModThree{}, skin, dom, grid, half, typed);
  std::set<std::pair<int, int>> all;
  int total = 0;
  for (int t = 0; t < 3; ++t) {
    auto to = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), typed[t].offsets);
    auto tn = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), typed[t].neighbors);
    auto tw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), typed[t].owner);
    for (int i = 0; i < n; ++i)
      for (int k = to(i); k < to(i + 1); ++k) {
        EXPECT_EQ((i + tn(k)) % 3, t);
        EXPECT_EQ(tw(k), i);
        all.insert({i, tn(k)});
      }
    total += typed[t].pairs;
  }
  EXPECT_EQ(all, want);
  EXPECT_EQ(total, int(want.size()));
}

TYPED_TEST(NeighborListTest, OpenBoxMatchesBruteForce) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  for (unsigned seed : {1u, 2u, 3u}) {
    check_against_brute_force<R, E>({600, {false, false, false}, 0.6}, seed, true);
    check_against_brute_force<R, E>({600, {false, false, false}, 0.6}, seed, false);
  }
}

TYPED_TEST(NeighborListTest, PeriodicBoxMatchesBruteForce) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  for (unsigned seed : {4u, 5u}) {
    check_against_brute_force<R, E>({500, {true, true, true}, 0.5}, seed, true);
    check_against_brute_force<R, E>({500, {true, false, true}, 0.5}, seed, false);
  }
  // A box only a little larger than three cells: the stencil must not visit a cell twice.
  check_against_brute_force<R, E>({120, {true, true, true}, 0.2}, 9u, true);
}

// A half list by cell (the spheres-only engine's): every pair within reach exactly once, in the
// row of the particle whose cell comes first in the stencil's order (the same cell: the smaller
// row), with no id read (the ids here are all equal).
template <class Real, class Exec>
void check_by_cell_against_brute_force(const Config& cfg, unsigned seed) {
  using mem = typename Exec::memory_space;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = cfg.n;
  Kokkos::View<Real* [3], mem> x("x", n);
  Kokkos::View<Real*, mem> r("r", n);
  Kokkos::View<std::int64_t*, mem> id("id", n);  // all 0: an id rule would keep no pair
  auto hx = Kokkos::create_mirror_view(x);
  auto hr = Kokkos::create_mirror_view(r);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) hx(i, d) = Real(cfg.box * u(gen));
    hr(i) = Real(0.01 + 0.02 * u(gen));
  }
  Kokkos::deep_copy(x, hx);
  Kokkos::deep_copy(r, hr);
  Domain<Real> dom;
  for (int d = 0; d < 3; ++d) { dom.lo[d] = 0; dom.hi[d] = Real(cfg.box); dom.periodic[d] = cfg.periodic[d]; }
  const Real skin = Real(0.005);
  CellGrid<Real, Exec> grid;
  bin_particles(x, n, Real(0.06) + skin, dom, grid);
  NeighborList<Exec> nl;
  build_neighbor_list(x, id, n, RadiusView<Real, Exec>{r}, skin, dom, grid, true, nl, true, true);
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.neighbors);
  auto cell = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), grid.cell_of);
  std::set<std::pair<int, int>> got, want;
  for (int i = 0; i < n; ++i)
    for (int k = off(i); k < off(i + 1); ++k) {
      const int j = nb(k);
      const bool fresh = got.insert({std::min(i, j), std::max(i, j)}).second;
      EXPECT_TRUE(fresh) << "pair " << i << "," << j << " held twice";
      // The owner's cell comes first: the partner's cell offset from it is forward.
      int c[2] = {cell(i), cell(j)}, o = 0;
      for (int d = 2; d >= 0; --d) {
        const int stride = d == 0 ? 1 : (d == 1 ? grid.dims[0] : grid.dims[0] * grid.dims[1]);
        const int ci = (c[0] / stride) % grid.dims[d], cj = (c[1] / stride) % grid.dims[d];
        int dd = cj - ci;
        if (grid.periodic[d]) { if (dd > 1) dd -= grid.dims[d]; if (dd < -1) dd += grid.dims[d]; }
        o = 3 * o + dd;
      }
      EXPECT_TRUE(o > 0 || (o == 0 && j > i)) << "pair " << i << "," << j << " in the later particle's row";
    }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Vec3<Real> d = dom.separation(Vec3<Real>{hx(i, 0), hx(i, 1), hx(i, 2)}, Vec3<Real>{hx(j, 0), hx(j, 1), hx(j, 2)});
      const Real cut = hr(i) + hr(j) + skin;
      if (norm2(d) < cut * cut) want.insert({i, j});
    }
  EXPECT_EQ(got, want) << "n = " << n;
  EXPECT_EQ(nl.pairs, int(want.size()));
}

TYPED_TEST(NeighborListTest, HalfListByCellHoldsEveryPairOnce) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  check_by_cell_against_brute_force<R, E>({600, {false, false, false}, 0.6}, 11u);
  check_by_cell_against_brute_force<R, E>({500, {true, false, true}, 0.5}, 12u);
  check_by_cell_against_brute_force<R, E>({120, {true, true, true}, 0.2}, 13u);  // three cells a side
}

// Dense cluster: most particles in a tiny corner, one far away (the grid must stay bounded).
TYPED_TEST(NeighborListTest, FarOutlierKeepsGridBounded) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  using mem = typename E::memory_space;
  const int n = 200;
  Kokkos::View<R* [3], mem> x("x", n);
  auto hx = Kokkos::create_mirror_view(x);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(0, 0.1);
  for (int i = 0; i < n; ++i) for (int d = 0; d < 3; ++d) hx(i, d) = R(u(gen));
  hx(n - 1, 0) = R(1e4);
  Kokkos::deep_copy(x, hx);
  Domain<R> dom;
  CellGrid<R, E> grid;
  bin_particles(x, n, R(0.01), dom, grid);
  EXPECT_LE(long(grid.ncells()), 8L * n + 27);
}

}  // namespace
}  // namespace tumbler
