// Per-pair contact state carried across neighbour-list rebuilds. What the values mean is the
// force model's business; these kernels only move them.
//
//  - EntryState<W>: W reals per list entry (sphere–sphere and sphere–superquadric springs,
//    superquadric gap bounds). Only touching pairs read or write a spring: a far pair leaves it
//    alone once it is zero.
//  - ContactPool<W>: W reals per *active* pair in a compact pool, reached through a slot per list
//    entry (superquadric pairs: spring, warm start). A pair takes a slot when it first needs one
//    and keeps it across rebuilds: the values are held once (a carried pair's slot number moves
//    to its new entry, nothing is copied), the slots nobody carried are handed out again first,
//    and the pool grows at a rebuild when the free slots fall short of the room for new contacts.
//    A pair that finds it full is counted (the run then rebuilds with a larger pool).
//
// Matching: a half list by id keeps each pair in the row of its smaller persistent id
// (neighbor_list.hpp), so the new entry of a pair is found in the old row of the same particle,
// with the same roles; a full list keeps each side's own copy the same way. A half list by cell
// may swap a pair's roles: its entry is then found in the partner's old row, the state negated.
// Old partner indices are translated to ids through the id array as it was at the previous build.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>
#include <utility>

#include "kernels/search/neighbor_list.hpp"

namespace tumbler {

template <class Real, int W, class Exec>
struct EntryState {
  using mem = typename Exec::memory_space;
  static constexpr int width = W;
  Kokkos::View<Real* [W], mem> values;  // per list entry
};

// Where a pair kernel takes a free slot: first the slots freed at the last rebuild, then fresh
// ones from `top` up to the capacity; -1 when none is left (the caller counts that).
template <class mem>
struct SlotSource {
  Kokkos::View<int, mem> used;  // slots handed out since the rebuild (may exceed what is free: overflow)
  Kokkos::View<const int*, mem> free_slots;
  int nfree = 0, top = 0, capacity = 0;
  KOKKOS_INLINE_FUNCTION int acquire() const {
    const int t = Kokkos::atomic_fetch_add(&used(), 1);
    if (t < nfree) return free_slots(t);
    const int s = top + (t - nfree);
    return s < capacity ? s : -1;
  }
};

template <class Real, int W, class Exec>
struct ContactPool {
  using mem = typename Exec::memory_space;
  static constexpr int max_width = W;
  int width = W;                         // reals per slot in use (at most W): the model's choice
  Kokkos::View<int*, mem> slot;          // per list entry: index into values, -1 = none
  Kokkos::View<Real**, mem> values;      // per slot: width reals (one generation)
  Kokkos::View<int, mem> used;           // slots handed out since the rebuild
  Kokkos::View<int*, mem> free_slots;    // slots below top that no pair held at the rebuild
  Kokkos::View<unsigned char*, mem> held;  // rebuild scratch: which slots a carried pair holds
  int nfree = 0;
  int top = 0;       // slots from top up were never handed out
  int capacity = 0;  // values.extent(0)
  SlotSource<mem> source() const { return {used, free_slots, nfree, top, capacity}; }
  // After values was filled from scratch with n pairs in slots [0, n): none free, none taken.
  void hold_first(int n) {
    if (used.data() == nullptr) used = Kokkos::View<int, mem>("pool_used");
    Kokkos::deep_copy(used, 0);
    capacity = int(values.extent(0));
    top = n;
    nfree = 0;
  }
  // Slots ever handed out: those below top, and what the kernels took from top up.
  int high_water() const {
    int u = 0;
    if (used.data() != nullptr) Kokkos::deep_copy(u, used);
    const int fresh = u > nfree ? u - nfree : 0;
    return top + fresh < capacity ? top + fresh : capacity;
  }
};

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

// The live entries of a list (state nonzero in [0, probe)) row by row, each with its partner's
// row: all a rebuild carries of a per-entry state, held while the list and the state are rebuilt
// in their own storage (so neither needs a second copy: a sphere's springs are the largest
// per-entry state, 24 B an entry in double).
template <class Real, int W, class Exec>
struct LiveEntries {
  using mem = typename Exec::memory_space;
  Kokkos::View<int*, mem> offsets;      // (rows + 1) start of each row's live entries
  Kokkos::View<int*, mem> partner;      // (>= count) the partner's row, as the list had it
  Kokkos::View<Real* [W], mem> values;  // (>= count) the state
  int rows = 0, count = 0;
};

template <class V>
KOKKOS_INLINE_FUNCTION bool entry_is_live(const V& v, int k, int probe) {
  bool any = false;
  for (int w = 0; w < probe; ++w) any = any || v(k, w) != typename V::non_const_value_type(0);
  return any;
}

// `live` := the live entries of list l with state s.
template <class Real, int W, class Exec>
void gather_live_entries(const NeighborList<Exec>& l, const EntryState<Real, W, Exec>& s, int probe, LiveEntries<Real, W, Exec>& live) {
  using mem = typename Exec::memory_space;
  const int n = (l.pairs > 0 && s.values.extent(0) > 0) ? l.n : 0;
  live.rows = n;
  live.count = 0;
  if (n == 0) return;
  if (int(live.offsets.extent(0)) < n + 1)
    live.offsets = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "live_offsets"), n + n / 4 + 1);
  auto off = live.offsets;
  auto loff = l.offsets;
  auto nb = l.neighbors;
  auto v = s.values;
  Kokkos::parallel_for("tumbler::live_count", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    int c = 0;
    for (int k = loff(i); k < loff(i + 1); ++k) c += entry_is_live(v, k, probe) ? 1 : 0;
    off(i) = c;
  });
  int total = 0;
  Kokkos::parallel_scan(
      "tumbler::live_scan", Kokkos::RangePolicy<Exec>(0, n + 1), KOKKOS_LAMBDA(int i, int& acc, bool final) {
        const int c = i < n ? off(i) : 0;
        if (final) off(i) = acc;
        acc += c;
      },
      total);
  live.count = total;
  if (int(live.partner.extent(0)) < total) {  // (the old storage released first: nothing in it is kept)
    live.partner = Kokkos::View<int*, mem>();
    live.values = Kokkos::View<Real* [W], mem>();
    live.partner = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "live_partner"), total + total / 8 + 16);
    live.values = Kokkos::View<Real* [W], mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "live_values"), total + total / 8 + 16);
  }
  auto lp = live.partner;
  auto lv = live.values;
  Kokkos::parallel_for("tumbler::live_gather", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    int q = off(i);
    for (int k = loff(i); k < loff(i + 1); ++k) {
      if (!entry_is_live(v, k, probe)) continue;
      lp(q) = nb(k);
      for (int w = 0; w < W; ++w) lv(q, w) = v(k, w);
      ++q;
    }
  });
}

// The state of every entry of `next` (ids: the particles' ids now): the live entry of the same
// pair, found in the old row of the same particle (prev_id: ids in the old order; row_of_id: as
// index_rows_by_id made it), or zero. swapped_roles (a half list by cell, whose pairs may change
// owner): a pair not in its owner's old row is looked for in its partner's, and its state taken
// negated (an antisymmetric state: a sphere's spring). Returns the entries carried.
template <class Real, int W, class Exec, class IdView, class PrevIdView>
int carry_live_entries(const LiveEntries<Real, W, Exec>& live, const PrevIdView& prev_id,
                       const Kokkos::View<int*, typename Exec::memory_space>& row_of_id, const NeighborList<Exec>& next, const IdView& id,
                       EntryState<Real, W, Exec>& state, bool swapped_roles = false) {
  using mem = typename Exec::memory_space;
  const int npairs = next.pairs;
  if (int(state.values.extent(0)) < npairs) {  // every entry is written below: the old storage goes first
    state.values = Kokkos::View<Real* [W], mem>();
    state.values = Kokkos::View<Real* [W], mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "entry_state"), npairs + npairs / 4 + 16);
  }
  if (npairs == 0) return 0;
  auto nv = state.values;
  auto off = next.offsets;
  auto nb = next.neighbors;
  auto loff = live.offsets;
  auto lp = live.partner;
  auto lv = live.values;
  auto map = row_of_id;
  const int old_n = live.count > 0 ? live.rows : 0;
  const std::int64_t map_len = std::int64_t(row_of_id.extent(0));
  int carried = 0;
  Kokkos::parallel_reduce(
      "tumbler::history_carry_live", Kokkos::RangePolicy<Exec>(0, next.n),
      KOKKOS_LAMBDA(int i, int& c) {
        int ob = 0, oe = 0;
        const std::int64_t my_id = id(i);
        if (old_n > 0 && my_id < map_len) {
          const int orow = map(my_id);
          if (orow >= 0 && orow < old_n) { ob = loff(orow); oe = loff(orow + 1); }
        }
        for (int k = off(i); k < off(i + 1); ++k) {
          int found = -1;
          Real sign = Real(1);
          const std::int64_t pid = id(nb(k));
          for (int q = ob; q < oe; ++q)
            if (prev_id(lp(q)) == pid) { found = q; break; }
          if (found < 0 && swapped_roles && old_n > 0 && pid < map_len) {
            const int prow = map(pid);
            if (prow >= 0 && prow < old_n)
              for (int q = loff(prow); q < loff(prow + 1); ++q)
                if (prev_id(lp(q)) == my_id) { found = q; sign = Real(-1); break; }
          }
          for (int w = 0; w < W; ++w) nv(k, w) = found >= 0 ? sign * lv(found, w) : Real(0);
          if (found >= 0) c += 1;
        }
      },
      carried);
  return carried;
}

// Entries (of npairs, through their slots) whose pool values have a nonzero value in [0, probe).
template <class Real, class Exec>
int count_live_slots(int npairs, const Kokkos::View<int*, typename Exec::memory_space>& slot,
                     const Kokkos::View<Real**, typename Exec::memory_space>& v, int probe) {
  int live = 0;
  if (npairs == 0 || slot.extent(0) == 0 || v.extent(0) == 0) return 0;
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

// Pool: a pair whose old slot (prev_slot of its matched entry) holds any nonzero value keeps that
// slot in its new entry; every other slot below the high-water mark becomes free. The pool then
// has room for `room` more pairs (it grows, keeping its values, when the free slots and those
// above the mark fall short). Returns the carried pairs with a nonzero value in [0, probe) (in
// `touching`) and all carried pairs (return value).
template <class Real, int W, class Exec>
int carry_pool(const Kokkos::View<int*, typename Exec::memory_space>& match, int npairs,
               const Kokkos::View<int*, typename Exec::memory_space>& prev_slot, ContactPool<Real, W, Exec>& pool, int room, int probe,
               int& touching) {
  using mem = typename Exec::memory_space;
  const int width = pool.width;
  if (pool.used.data() == nullptr) pool.used = Kokkos::View<int, mem>("pool_used");
  int hw = pool.high_water();
  if (int(pool.values.extent(1)) != width) { pool.values = Kokkos::View<Real**, mem>(); hw = 0; }  // a new layout: nothing to keep
  const int capacity = int(pool.values.extent(0));
  if (int(pool.slot.extent(0)) < npairs)
    pool.slot = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "pool_slot"), npairs + npairs / 4 + 16);
  if (int(pool.held.extent(0)) < hw) pool.held = Kokkos::View<unsigned char*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "pool_held"), hw + hw / 4 + 16);
  auto held = pool.held;
  Kokkos::parallel_for("tumbler::pool_clear_held", Kokkos::RangePolicy<Exec>(0, hw), KOKKOS_LAMBDA(int s) { held(s) = 0; });
  auto ns = pool.slot;
  auto os = prev_slot;
  auto v = pool.values;
  const bool have_old = hw > 0 && os.extent(0) > 0;
  // Both counts in one sum: carried pairs in the low 32 bits, touching ones above.
  std::int64_t counts = 0;
  Kokkos::parallel_reduce(
      "tumbler::history_carry_pool", Kokkos::RangePolicy<Exec>(0, npairs),
      KOKKOS_LAMBDA(int k, std::int64_t& c) {
        const int m = match(k);
        const int s_old = (have_old && m >= 0) ? os(m) : -1;
        int s_new = -1;
        if (s_old >= 0 && s_old < hw) {
          bool any = false, live = false;
          for (int w = 0; w < width; ++w) {
            any = any || v(s_old, w) != Real(0);
            if (w < probe && v(s_old, w) != Real(0)) live = true;
          }
          if (any) {
            s_new = s_old;
            held(s_old) = 1;  // one old entry per slot, one new entry per old entry: no race
            c += 1 + (live ? (std::int64_t(1) << 32) : 0);
          }
        }
        ns(k) = s_new;
      },
      counts);
  const int carried = int(counts & 0xffffffff);
  touching = int(counts >> 32);
  // The free list: every slot below the mark that no carried pair holds, in slot order.
  const int nfree = hw - carried;
  if (int(pool.free_slots.extent(0)) < nfree)
    pool.free_slots = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "pool_free"), nfree + nfree / 4 + 16);
  auto fs = pool.free_slots;
  Kokkos::parallel_scan(
      "tumbler::pool_free_list", Kokkos::RangePolicy<Exec>(0, hw), KOKKOS_LAMBDA(int s, int& acc, bool final) {
        if (held(s)) return;
        if (final) fs(acc) = s;
        acc += 1;
      });
  // Room: the free slots and those above the mark; grow (keeping the values) when they fall short.
  const int need = hw + (room > nfree ? room - nfree : 0);
  if (capacity < need) {
    Kokkos::View<Real**, mem> bigger(Kokkos::view_alloc(Kokkos::WithoutInitializing, "pool_values"), need + need / 4 + 16, width);
    if (hw > 0) {
      const auto rows = std::make_pair(0, hw);
      Kokkos::deep_copy(Exec(), Kokkos::subview(bigger, rows, Kokkos::ALL()), Kokkos::subview(pool.values, rows, Kokkos::ALL()));
    }
    pool.values = bigger;
  }
  pool.capacity = int(pool.values.extent(0));
  pool.nfree = nfree;
  pool.top = hw;
  Kokkos::deep_copy(Exec(), pool.used, 0);
  return carried;
}

}  // namespace tumbler
