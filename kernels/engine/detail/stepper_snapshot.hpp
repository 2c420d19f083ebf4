// The stepper's state as a checkpoint holds it, and back (included from kernels/engine/stepper.hpp).
// Contact history is stored by (owner id, partner id): pair state from the typed lists
// (kHistoryWidth values each: the spring, then for superquadric pairs the warm start and the gap
// bound), and wall springs per particle with partner -1 - wall slot. restore() rebuilds the lists
// from the build positions in the stored order, so a resumed run on Serial is bitwise identical
// to an uninterrupted one.
#pragma once

#include <algorithm>
#include <array>
#include <map>
#include <utility>
#include <vector>

namespace tumbler {

namespace detail {
// One open contact into the flattened history (contacts whose values are all zero are closed).
inline void emit_history(HostContactHistory& h, std::int64_t owner, std::int64_t partner, const std::vector<double>& vals) {
  bool any = false;
  for (double v : vals) any = any || v != 0.0;
  if (!any) return;
  h.owner_id.push_back(owner);
  h.partner_id.push_back(partner);
  h.values.insert(h.values.end(), vals.begin(), vals.end());
}
using HistoryLookup = std::map<std::pair<std::int64_t, std::int64_t>, std::size_t>;
}  // namespace detail

// The clock, the counters and the insertion's state: the same on every rank.
template <class Real, class Exec, bool HasSQ>
RunState Simulation<Real, Exec, HasSQ>::clock_state() const {
  RunState s;
  s.step = step_;
  s.time = time_;
  s.drum_angle = drum_angle_;
  s.next_id = next_id_;
  s.inserted = insertion_.inserted;
  s.inserted_per_species = insertion_.inserted_per_species;
  s.rng_state = insertion_.rng.state;
  s.newton_fallbacks = report_.newton_fallbacks;
  s.scene_text = scene_.source_text;
  s.precision = sizeof(Real) == 8 ? "double" : "float";
  return s;
}

template <class Real, class Exec, bool HasSQ>
RunState Simulation<Real, Exec, HasSQ>::state() const {
  if (distributed()) return gather_state();
  RunState s = clock_state();
  s.particles = host_particles();
  const std::size_t n = p_.size;
  auto xb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.x_build);
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.f);
  auto t = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.torque);
  s.build_positions.resize(3 * n);
  s.forces.resize(3 * n);
  s.torques.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      s.build_positions[3 * i + d] = double(xb(i, d));
      s.forces[3 * i + d] = double(f(i, d));
      s.torques[3 * i + d] = double(t(i, d));
    }
  s.history.width = history_width();
  const std::vector<std::int64_t> ids(s.particles.id.data(), s.particles.id.data() + n);
  export_pair_history(ids, s.history);
  auto wh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall_history_);
  const std::size_t width = std::size_t(history_width());
  std::vector<double> vals(width);
  for (std::size_t i = 0; i < n; ++i)
    for (int wl = 0; wl < dev_.nwalls; ++wl) {
      std::fill(vals.begin(), vals.end(), 0.0);
      for (int c = 0; c < 3; ++c) vals[c] = double(wh(i, 3 * wl + c));
      detail::emit_history(s.history, ids[i], -1 - wl, vals);
    }
  return s;
}

// Pair state in owner-row order (list 0, 1, 2 for each owner), as the lists hold it.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::export_pair_history(const std::vector<std::int64_t>& ids, HostContactHistory& out) const {
  visit_pair_history([&](int i, int j, const std::vector<double>& vals, bool) { detail::emit_history(out, ids[std::size_t(i)], ids[std::size_t(j)], vals); });
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::restore(const RunState& s) {
  if (distributed()) restore_ranks(s);
  else restore_local(s);
}

// The state onto this rank's store, its rows as given (on several ranks: owned, then ghosts).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::restore_local(const RunState& s) {
  const std::size_t n = s.particles.n;
  // A narrower history is an earlier layout whose trailing values are caches (zero = none).
  if (s.history.width != 0 && (s.history.width > kHistoryWidth || s.history.width < 3))
    throw Error("checkpoint", "contact history has " + std::to_string(s.history.width) + " values per contact",
                std::to_string(kHistoryWidth) + " for this engine");
  if (s.build_positions.size() != 3 * n || s.forces.size() != 3 * n)
    throw Error("checkpoint", "particle arrays have inconsistent lengths");
  step_ = s.step; time_ = s.time; drum_angle_ = s.drum_angle; next_id_ = s.next_id;
  insertion_.inserted = s.inserted;
  if (!s.inserted_per_species.empty()) insertion_.inserted_per_species = s.inserted_per_species;
  insertion_.rng.state = s.rng_state;
  report_.inserted = insertion_.inserted;
  report_.to_insert = insertion_.total;
  fallbacks_before_ = s.newton_fallbacks;
  for (auto& c : newton_totals_) c = 0;
  report_.guard = GuardReport{};
  report_.newton_fallbacks = s.newton_fallbacks;
  ensure_capacity(std::max<std::size_t>(n, 16));
  p_.size = n;
  auto x = Kokkos::create_mirror_view(p_.x); auto v = Kokkos::create_mirror_view(p_.v);
  auto w = Kokkos::create_mirror_view(p_.omega); auto q = Kokkos::create_mirror_view(p_.q);
  auto sp = Kokkos::create_mirror_view(p_.species); auto id = Kokkos::create_mirror_view(p_.id);
  auto f = Kokkos::create_mirror_view(p_.f); auto t = Kokkos::create_mirror_view(p_.torque);
  auto xb = Kokkos::create_mirror_view(search_.x_build);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      x(i, d) = s.particles.x(i, d); v(i, d) = Real(s.particles.v(i, d)); w(i, d) = Real(s.particles.omega(i, d));
      f(i, d) = Real(s.forces[3 * i + d]); t(i, d) = Real(s.torques[3 * i + d]); xb(i, d) = s.build_positions[3 * i + d];
    }
    for (int d = 0; d < 4; ++d) q(i, d) = Real(s.particles.q(i, d));
    sp(i) = s.particles.species(i);
    id(i) = s.particles.id(i);
  }
  Kokkos::deep_copy(p_.x, x); Kokkos::deep_copy(p_.v, v); Kokkos::deep_copy(p_.omega, w); Kokkos::deep_copy(p_.q, q);
  Kokkos::deep_copy(p_.species, sp); Kokkos::deep_copy(p_.id, id); Kokkos::deep_copy(p_.f, f); Kokkos::deep_copy(p_.torque, t);
  Kokkos::deep_copy(search_.x_build, xb);
  forces_zeroed_ = false;
  update_drum(time_);
  // The lists exactly as they were: from the build positions, in the stored order.
  const int ni = int(n);
  if (batch_.enabled()) {
    Kokkos::deep_copy(Exec(), member_due_, 0);
    bin_member_particles(search_.x_build, ni, detail::BatchMemberOf<Real, Exec>{p_.species, dev_.species, member_gone_, batch_.materials_per_member}, batch_.count,
                         search_.cell_size, search_.grid);
    rebuild_all_ = false;
  } else {
    bin_particles(search_.x_build, ni, search_.cell_size, search_.domain, search_.grid);
  }
  search_.build_lists(search_.x_build, p_.id, p_.species, dev_.species, ni, !acc_.wants_full_list());
  for (int ty = 0; ty < kTypes; ++ty) search_.lists_prev[ty] = NeighborList<Exec>{};
  search_.prev_n = ni;
  const std::vector<std::int64_t> ids(id.data(), id.data() + n);
  import_pair_history(s, ids);
  search_.count_pairs(report_);
  search_.due = false;
  predict_rebuild();
  apply_growth(time_);  // a run stopped while its particles grew goes on growing them
}

// Pair state and wall springs from the checkpoint's history, by (owner id, partner id).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::import_pair_history(const RunState& s, const std::vector<std::int64_t>& id) {
  detail::HistoryLookup lookup;
  for (std::size_t c = 0; c < s.history.owner_id.size(); ++c) lookup[{s.history.owner_id[c], s.history.partner_id[c]}] = c;
  const int width = s.history.width;
  auto value = [&](std::size_t entry, int c) { return c < width ? Real(s.history.values[entry * std::size_t(width) + std::size_t(c)]) : Real(0); };
  const int ni = int(id.size());
  for (int ty = 0; ty < kTypes; ++ty) {
    const NeighborList<Exec>& l = search_.lists[ty];
    auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), l.offsets);
    auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), l.neighbors);
    const std::size_t np = std::size_t(l.pairs);
    if (ty < 2) {
      auto& spring = search_.spring[ty].values;
      spring = Kokkos::View<Real* [3], mem>("entry_state", np + np / 4 + 16);
      auto hv = Kokkos::create_mirror_view(spring);
      std::fill_n(hv.data(), hv.span(), Real(0));
      for (int i = 0; i < ni; ++i)
        for (int k = off(i); k < off(i + 1); ++k) {
          auto it = lookup.find({id[std::size_t(i)], id[std::size_t(nb(k))]});
          Real sign = Real(1);
          // A half list may hold the pair the other way round from the run that wrote it (owners
          // by cell, or by id before): a spring seen from the other side is its negative.
          if (it == lookup.end() && l.half) {
            it = lookup.find({id[std::size_t(nb(k))], id[std::size_t(i)]});
            sign = Real(-1);
          }
          if (it == lookup.end()) continue;
          for (int c = 0; c < 3; ++c) hv(k, c) = sign * value(it->second, c);
        }
      Kokkos::deep_copy(spring, hv);
    } else if constexpr (HasSQ) {
      auto& gap = search_.gap;
      auto& pool = search_.pool;
      gap.values = Kokkos::View<float* [1], mem>("gap_bound", np + np / 4 + 16);
      pool.slot = Kokkos::View<int*, mem>("pool_slot", np + np / 4 + 16);
      auto hg = Kokkos::create_mirror_view(gap.values);
      auto hslot = Kokkos::create_mirror_view(pool.slot);
      std::fill_n(hg.data(), hg.span(), 0.0f);
      std::fill_n(hslot.data(), hslot.span(), -1);
      std::vector<std::array<Real, kSqPoolWidth>> live;
      for (int i = 0; i < ni; ++i)
        for (int k = off(i); k < off(i + 1); ++k) {
          auto it = lookup.find({id[std::size_t(i)], id[std::size_t(nb(k))]});
          if (it == lookup.end()) continue;
          hg(k, 0) = gap_bound_below(value(it->second, kSqGapSlot));
          std::array<Real, kSqPoolWidth> a{};
          bool any = false;
          for (int c = 0; c < pool.width; ++c) {
            a[std::size_t(c)] = value(it->second, sq_history_column(c, pool.width == kSqCompactWidth));
            any = any || a[std::size_t(c)] != Real(0);
          }
          if (!any) continue;
          hslot(k) = int(live.size());
          live.push_back(a);
        }
      const int cap = int(live.size()) + l.pairs / 8 + 64 + search_.pool_boost;
      pool.values = Kokkos::View<Real**, mem>("pool_values", std::size_t(cap + cap / 4 + 16), std::size_t(pool.width));
      auto hp = Kokkos::create_mirror_view(pool.values);
      std::fill_n(hp.data(), hp.span(), Real(0));
      for (std::size_t m = 0; m < live.size(); ++m)
        for (int c = 0; c < pool.width; ++c) hp(m, c) = live[m][std::size_t(c)];
      Kokkos::deep_copy(pool.values, hp);
      Kokkos::deep_copy(gap.values, hg);
      Kokkos::deep_copy(pool.slot, hslot);
      pool.hold_first(int(live.size()));
    }
  }
  auto wh = Kokkos::create_mirror_view(wall_history_);
  std::fill_n(wh.data(), wh.span(), Real(0));
  for (int i = 0; i < ni; ++i)
    for (int wl = 0; wl < dev_.nwalls; ++wl) {
      auto it = lookup.find({id[std::size_t(i)], std::int64_t(-1 - wl)});
      if (it == lookup.end()) continue;
      for (int c = 0; c < 3; ++c) wh(i, 3 * wl + c) = value(it->second, c);
    }
  Kokkos::deep_copy(wall_history_, wh);
}

}  // namespace tumbler
