// Per-pair contact state carried across neighbour-list rebuilds. What the values mean is the
// force model's business; these kernels only move them.
//
//  - EntryState<W>: W reals per list entry (sphere–sphere and sphere–superquadric springs). Only
//    touching pairs read or write it: a far pair leaves it alone once it is zero.
//  - ContactPool<W>: W reals per *active* pair in a compact pool, reached through a slot per list
//    entry (superquadric pairs: spring, warm start). A pair takes a slot when it first needs one;
//    the pool is sized at each rebuild from what was carried, with room for new contacts, and
//    a pair that finds it full is counted (the run then rebuilds with a larger pool).
//
// Matching: a half list keeps each pair in the row of its smaller persistent id
// (neighbor_list.hpp), so the new entry of a pair is found in the old row of the same particle,
// with the same roles; a full list keeps each side's own copy the same way. Old partner indices
// are translated to ids through the id array as it was at the previous build.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>

#include "kernels/search/neighbor_list.hpp"

namespace tumbler {

template <class Real, int W, class Exec>
struct EntryState {
  using mem = typename Exec::memory_space;
  static constexpr int width = W;
  Kokkos::View<Real* [W], mem> values;  // per list entry
};

template <class Real, int W, class Exec>
struct ContactPool {
  using mem = typename Exec::memory_space;
  static constexpr int max_width = W;
  int width = W;                         // reals per slot in use (at most W): the model's choice
  Kokkos::View<int*, mem> slot;          // per list entry: index into values, -1 = none
  Kokkos::View<Real**, mem> values;      // per slot: width reals
  Kokkos::View<int, mem> used;           // slots handed out since the rebuild (may exceed capacity: overflow)
  int capacity = 0;
};

// Takes a free slot of the pool, or -1 when it is full (the caller counts that).
template <class SlotCounter>
KOKKOS_INLINE_FUNCTION int acquire_slot(const SlotCounter& used, int capacity) {
  const int s = Kokkos::atomic_fetch_add(&used(), 1);
  return s < capacity ? s : -1;
}

// Where each particle's row was in the previous build: row_of_id(prev_id(r)) = r.
template <class Exec, class IdView>
void index_rows_by_id(const IdView& prev_id, int prev_n, std::int64_t max_id, Kokkos::View<int*, typename Exec::memory_space>& row_of_id) {
  using mem = typename Exec::memory_space;
  if (std::int64_t(row_of_id.extent(0)) < max_id) row_of_id = Kokkos::View<int*, mem>("row_of_id", max_id + max_id / 4 + 16);
  Kokkos::deep_copy(Exec(), row_of_id, -1);
  auto map = row_of_id;
  Kokkos::parallel_for("tumbler::row_of_id", Kokkos::RangePolicy<Exec>(0, prev_n), KOKKOS_LAMBDA(int r) { map(prev_id(r)) = r; });
}

// match(k) = the entry of the previous list that holds the same pair as entry k of `next`, or -1.
template <class Exec, class IdView, class PrevIdView>
void match_entries(const NeighborList<Exec>& prev, const PrevIdView& prev_id, const Kokkos::View<int*, typename Exec::memory_space>& row_of_id,
                   const NeighborList<Exec>& next, const IdView& id, Kokkos::View<int*, typename Exec::memory_space>& match) {
  using mem = typename Exec::memory_space;
  if (int(match.extent(0)) < next.pairs) match = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "history_match"), next.pairs + next.pairs / 4 + 16);
  auto m = match;
  auto off = next.offsets;
  auto nb = next.neighbors;
  auto old_off = prev.offsets;
  auto old_nb = prev.neighbors;
  const bool have_old = prev.n > 0 && prev.pairs > 0;
  const int old_n = prev.n;
  const std::int64_t map_len = std::int64_t(row_of_id.extent(0));
  auto map = row_of_id;
  Kokkos::parallel_for(
      "tumbler::history_match", Kokkos::RangePolicy<Exec>(0, next.n), KOKKOS_LAMBDA(int i) {
        int ob = 0, oe = 0;
        const std::int64_t my_id = id(i);
        if (have_old && my_id < map_len) {
          const int orow = map(my_id);
          if (orow >= 0 && orow < old_n) { ob = old_off(orow); oe = old_off(orow + 1); }
        }
        for (int k = off(i); k < off(i + 1); ++k) {
          const std::int64_t pid = id(nb(k));
          int found = -1;
          for (int q = ob; q < oe; ++q)
            if (prev_id(old_nb(q)) == pid) { found = q; break; }
          m(k) = found;
        }
      });
}

template <class Real, int W>
KOKKOS_INLINE_FUNCTION bool any_nonzero(const Real (&v)[W]) {
  bool any = false;
  for (int c = 0; c < W; ++c) any = any || v[c] != Real(0);
  return any;
}

// Per-entry state: next(k) = prev(match(k)) or zero. Returns how many carried entries had a
// nonzero value in [0, probe) (e.g. a spring: a touching pair).
template <class Real, int W, class Exec>
int carry_entry_state(const Kokkos::View<int*, typename Exec::memory_space>& match, int npairs, const EntryState<Real, W, Exec>& prev,
                      EntryState<Real, W, Exec>& next, int probe) {
  using mem = typename Exec::memory_space;
  if (int(next.values.extent(0)) < npairs)
    next.values = Kokkos::View<Real* [W], mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "entry_state"), npairs + npairs / 4 + 16);
  auto nv = next.values;
  auto ov = prev.values;
  int carried = 0;
  Kokkos::parallel_reduce(
      "tumbler::history_carry_entries", Kokkos::RangePolicy<Exec>(0, npairs),
      KOKKOS_LAMBDA(int k, int& c) {
        const int m = match(k);
        bool live = false;
        for (int w = 0; w < W; ++w) {
          const Real val = m >= 0 ? ov(m, w) : Real(0);
          nv(k, w) = val;
          if (w < probe && val != Real(0)) live = true;
        }
        if (live) c += 1;
      },
      carried);
  return carried;
}

// Entries of `list` whose state has a nonzero value in [0, probe).
template <class Real, int W, class Exec>
int count_live_entries(int npairs, const EntryState<Real, W, Exec>& s, int probe) {
  auto v = s.values;
  int live = 0;
  if (npairs == 0 || v.extent(0) == 0) return 0;
  Kokkos::parallel_reduce(
      "tumbler::history_count_entries", Kokkos::RangePolicy<Exec>(0, npairs),
      KOKKOS_LAMBDA(int k, int& c) {
        bool any = false;
        for (int w = 0; w < probe; ++w) any = any || v(k, w) != Real(0);
        if (any) c += 1;
      },
      live);
  return live;
}

template <class Real, int W, class Exec>
int count_live_slots(int npairs, const ContactPool<Real, W, Exec>& p, int probe) {
  auto slot = p.slot;
  auto v = p.values;
  int live = 0;
  if (npairs == 0 || slot.extent(0) == 0) return 0;
  Kokkos::parallel_reduce(
      "tumbler::history_count_slots", Kokkos::RangePolicy<Exec>(0, npairs),
      KOKKOS_LAMBDA(int k, int& c) {
        const int s = slot(k);
        if (s < 0) return;
        bool any = false;
        for (int w = 0; w < probe; ++w) any = any || v(s, w) != Real(0);
        if (any) c += 1;
      },
      live);
  return live;
}

// Pool: a pair whose old slot holds any nonzero value gets a new slot with those values. The new
// pool has room for `room` more pairs than were carried. Returns the carried pairs with a
// nonzero value in [0, probe) (in `touching`) and all carried pairs (return value).
template <class Real, int W, class Exec>
int carry_pool(const Kokkos::View<int*, typename Exec::memory_space>& match, int npairs, const ContactPool<Real, W, Exec>& prev,
               int prev_used, ContactPool<Real, W, Exec>& next, int room, int probe, int& touching) {
  using mem = typename Exec::memory_space;
  if (int(next.slot.extent(0)) < npairs)
    next.slot = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "pool_slot"), npairs + npairs / 4 + 16);
  if (next.used.data() == nullptr) next.used = Kokkos::View<int, mem>("pool_used");
  // Every carried pair held a slot before, so prev_used bounds what is carried.
  const int cap = (prev_used < npairs ? prev_used : npairs) + room;
  const int width = next.width;
  if (int(next.values.extent(0)) < cap || int(next.values.extent(1)) != width)
    next.values = Kokkos::View<Real**, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "pool_values"), cap + cap / 4 + 16, width);
  next.capacity = int(next.values.extent(0));
  Kokkos::deep_copy(Exec(), next.used, 0);
  auto ns = next.slot;
  auto nv = next.values;
  auto used = next.used;
  auto os = prev.slot;
  auto ov = prev.values;
  const bool have_old = os.extent(0) > 0 && ov.extent(0) > 0;
  const int old_width = int(ov.extent(1)) < width ? int(ov.extent(1)) : width;
  const int capacity = next.capacity;
  int carried_touching = 0;
  Kokkos::parallel_reduce(
      "tumbler::history_carry_pool", Kokkos::RangePolicy<Exec>(0, npairs),
      KOKKOS_LAMBDA(int k, int& c) {
        const int m = match(k);
        const int s_old = (have_old && m >= 0) ? os(m) : -1;
        int s_new = -1;
        if (s_old >= 0) {
          bool any = false, live = false;
          for (int w = 0; w < old_width; ++w) {
            any = any || ov(s_old, w) != Real(0);
            if (w < probe && ov(s_old, w) != Real(0)) live = true;
          }
          if (any) {
            s_new = acquire_slot(used, capacity);  // never full: capacity >= carried
            if (s_new >= 0) {
              for (int w = 0; w < width; ++w) nv(s_new, w) = w < old_width ? ov(s_old, w) : Real(0);
              if (live) c += 1;
            }
          }
        }
        ns(k) = s_new;
      },
      carried_touching);
  touching = carried_touching;
  int carried = 0;
  Kokkos::deep_copy(carried, next.used);
  return carried;
}

}  // namespace tumbler
