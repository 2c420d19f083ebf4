// The broad phase and the contact history it carries: the cell grid, the typed neighbour lists
// (0: sphere–sphere, 1: sphere–superquadric, 2: superquadric–superquadric) and each list's
// per-pair state, as built now and at the previous rebuild, and the positions of the last build
// that decide when the next is due. Algorithms from kernels/search/; this stage only owns and
// sequences them.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>
#include <utility>

#include "core/particles.hpp"
#include "kernels/engine/reports.hpp"
#include "kernels/forces/superquadric_pair.hpp"
#include "kernels/search/binning.hpp"
#include "kernels/search/contact_history.hpp"
#include "kernels/search/domain.hpp"
#include "kernels/search/neighbor_list.hpp"

namespace tumbler {

template <class Real, class Exec>
struct RadiusOf {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  KOKKOS_INLINE_FUNCTION Real operator()(int i) const { return sp(species(i)).radius; }
};

// Which typed list a pair goes to: 0 sphere–sphere, 1 sphere–superquadric, 2 superquadric–superquadric.
template <class Real, class Exec>
struct PairTypeOf {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  KOKKOS_INLINE_FUNCTION int operator()(int i, int j) const { return sp(species(i)).shape + sp(species(j)).shape; }
};

template <class Real, class Exec, bool HasSQ>
struct ContactSearch {
  using mem = typename Exec::memory_space;
  using PositionView = typename ParticleStore<Real, Exec>::PositionView;
  using IdView = typename ParticleStore<Real, Exec>::IdView;
  static constexpr int kTypes = HasSQ ? 3 : 1;

  Real skin = 0, cell_size = 0;
  Domain<Real> domain;
  CellGrid<Real, Exec> grid;
  // The spring lists (0, and 1 with superquadrics) are rebuilt in their own storage, what they
  // carry held meanwhile in `live`; list 2 keeps its previous build (lists_prev[2]).
  static constexpr int kSpringLists = HasSQ ? 2 : 1;
  static constexpr bool kSphereListsByCell = !HasSQ;
  NeighborList<Exec> lists[kTypes], lists_prev[kTypes];
  EntryState<Real, 3, Exec> spring[2];  // per entry, lists 0 and 1
  LiveEntries<Real, 3, Exec> live[2];   // rebuild scratch: each spring list's touching entries
  EntryState<float, 1, Exec> gap, gap_prev;             // per entry, list 2, in float (gap_bound_store)
  ContactPool<Real, kSqPoolWidth, Exec> pool;  // list 2 (its values held once, contact_history.hpp)
  Kokkos::View<int*, mem> pool_slot_prev;       // list 2: each previous entry's slot
  int pool_boost = 0;  // extra pool room after an overflow
  int prev_n = 0;      // particles at the previous build
  Kokkos::View<int*, mem> row_of_id, match;
  PositionView x_build;  // positions at the last list build
  bool due = true;       // the next step rebuilds before its forces
  int ghost_begin = INT_MAX;  // a rank's ghosts from this row on: no ghost-ghost pairs (neighbor_list.hpp)

  // Room for n particles' build positions (contents kept).
  void grow(std::size_t n) {
    const std::size_t old = x_build.extent(0);
    if (n <= old) return;
    PositionView xb("x_build", n);
    if (old > 0) Kokkos::deep_copy(Kokkos::subview(xb, std::make_pair(std::size_t(0), old), Kokkos::ALL()), x_build);
    x_build = xb;
  }

  // The typed lists of the n particles at positions x (the build positions on a restore). The
  // sphere list is evaluated by rows and needs no entry owners; the superquadric lists are
  // evaluated entry by entry (stepper_forces.hpp) and do. A spheres-only run's half list takes
  // its owners by cell (neighbor_list.hpp: half the candidates; a sphere spring is antisymmetric);
  // with superquadrics every list takes them by id (their pair state has a frame).
  // keep, kept: rows copied from the previous lists (neighbor_list.hpp, KeptRows).
  template <class Keep = NoKeptRows>
  void build_lists(const PositionView& x, const IdView& id, const Kokkos::View<int*, mem>& species,
                   const Kokkos::View<SpeciesParams<Real>*, mem>& sp, int n, bool half, const Keep& keep = {},
                   const KeptRows<kTypes, Exec>& kept = {}) {
    const RadiusOf<Real, Exec> radius_of{species, sp};
    if constexpr (HasSQ) {
      build_typed_neighbor_lists<3>(x, id, n, radius_of, PairTypeOf<Real, Exec>{species, sp}, skin, domain, grid, half, lists, 0b110u, false,
                                    keep, kept, ghost_begin);
    } else {
      build_neighbor_list(x, id, n, radius_of, skin, domain, grid, half, lists[0], false, kSphereListsByCell, keep, kept, ghost_begin);
    }
  }

  // A rebuild: the particles (already binned into grid, and reordered with old_ids the ids in the
  // previous order) get new lists, and each list's state is carried from the previous lists by
  // persistent ids. Counts touching pairs carried and lost.
  template <class Keep = NoKeptRows>
  void rebuild(const ParticleStore<Real, Exec>& p, const IdView& old_ids, const Kokkos::View<SpeciesParams<Real>*, mem>& sp, bool half,
               std::int64_t next_id, StepReport& report, const Keep& keep = {}, const KeptRows<kTypes, Exec>& kept = {}) {
    const int n = int(p.size);
    index_rows_by_id<Exec>(old_ids, prev_n, next_id, row_of_id);
    // The superquadric list's previous build is kept for its rows and partners (the history
    // carry); its entry owners are not needed, so one owner array serves every build.
    for (int t = kSpringLists; t < kTypes; ++t) {
      std::swap(lists[t], lists_prev[t]);
      lists[t].owner = lists_prev[t].owner;
      lists_prev[t].owner = Kokkos::View<int*, mem>();
    }
    // The spring lists: their touching entries set aside, then rebuilt in place.
    std::int64_t before = 0, after = 0;
    for (int t = 0; t < kSpringLists; ++t) {
      gather_live_entries(lists[t], spring[t], 3, live[t]);
      before += live[t].count;
    }
    build_lists(p.x, p.id, p.species, sp, n, half, keep, kept);
    for (int t = 0; t < kSpringLists; ++t)
      after += carry_live_entries(live[t], old_ids, row_of_id, lists[t], p.id, spring[t], kSphereListsByCell && lists[t].half);
    carry_history(old_ids, p.id, before, after);
    report.history_carried += after;
    report.history_lost += before - after;
    prev_n = n;
    // A kernel, not deep_copy: Kokkos copies between host Views on the default host space
    // (OpenMP) whatever space it is given, which would wake a Serial run's idle threads.
    auto xb = x_build;
    auto x = p.x;
    Kokkos::parallel_for("tumbler::build_positions", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      xb(i, 0) = x(i, 0); xb(i, 1) = x(i, 1); xb(i, 2) = x(i, 2);
    });
    due = false;
    report.rebuilds += 1;
    count_pairs(report);
  }

  void count_pairs(StepReport& report) const {
    report.neighbor_pairs = 0;
    for (int t = 0; t < kTypes; ++t) {
      report.pairs_by_type[t] = lists[t].pairs;
      report.neighbor_pairs += lists[t].pairs;
    }
  }

  // A full contact pool: the next step rebuilds with more room.
  void pool_overflowed(int overflows) {
    pool_boost += 2 * overflows + pool_boost / 2 + 64;
    due = true;
  }

 private:
  // The superquadric list's state into the new list; before/after: touching pairs.
  void carry_history(const IdView& old_ids, const IdView& ids, std::int64_t& before, std::int64_t& after) {
    if constexpr (HasSQ) {
      std::swap(gap, gap_prev);
      std::swap(pool.slot, pool_slot_prev);
      before += count_live_slots<Real, Exec>(lists_prev[2].pairs, pool_slot_prev, pool.values, 3);
      match_entries(lists_prev[2], old_ids, row_of_id, lists[2], ids, match);
      carry_entry_state(match, lists[2].pairs, gap_prev, gap, 1);
      int touching = 0;
      const int room = lists[2].pairs / 8 + 64 + pool_boost;
      carry_pool(match, lists[2].pairs, pool_slot_prev, pool, room, 3, touching);
      after += touching;
    }
  }
};

}  // namespace tumbler
