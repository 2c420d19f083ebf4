// A batch's own stages (kernels/engine/members.hpp; included from kernels/engine/stepper.hpp):
// insertion per member, the rebuild that keeps every member's own rebuild steps, the guard per
// member.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace tumbler {

namespace detail {
// A batch particle's member, or -1 for one whose member the guard stopped (it leaves the store).
template <class Real, class Exec>
struct BatchMemberOf {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  Kokkos::View<const int*, typename Exec::memory_space> gone;
  int materials_per_member;
  KOKKOS_INLINE_FUNCTION int operator()(int i) const {
    const int m = sp(species(i)).material / materials_per_member;
    return gone(m) ? -1 : m;
  }
};
// Whether a batch particle's member keeps its lists at this rebuild (not in the rebuild mask).
template <class Real, class Exec>
struct BatchKeeps {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  Kokkos::View<const int*, typename Exec::memory_space> rebuilt;
  int materials_per_member;
  KOKKOS_INLINE_FUNCTION bool operator()(int i) const { return !rebuilt(sp(species(i)).material / materials_per_member); }
};
}  // namespace detail

// Each member's insertion as it runs alone: its given particles and first batch at set-up, then a
// batch whenever its own schedule says, placed clear of its own particles.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::insert_member_batches(bool first) {
  BatchMembers& b = batch_;
  std::vector<int> due;
  for (int m = 0; m < b.count; ++m) {
    if (b.stopped[m]) continue;
    if (first || b.plans[m].due(b.scenes[m], step_)) due.push_back(m);
  }
  if (due.empty()) return;
  const int S = b.species_per_member;
  std::vector<std::vector<std::array<double, 4>>> existing(std::size_t(b.count));
  if (p_.size > 0) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
    auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
    for (std::size_t i = 0; i < p_.size; ++i) {
      const int s = hs(i);
      existing[std::size_t(b.member_of_species(s))].push_back({double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2)), tables_.species[s].radius});
    }
  }
  for (const int m : due) {
    const auto shift = [&](NewParticles& add) {
      for (int& s : add.species) s += m * S;
    };
    if (first && !b.scenes[m].particles.empty()) {
      NewParticles given = given_particles(b.scenes[m], b.tables[m]);
      for (std::size_t k = 0; k < given.size(); ++k)
        existing[m].push_back({given.x[3 * k], given.x[3 * k + 1], given.x[3 * k + 2], b.tables[m].species[given.species[k]].radius});
      shift(given);
      ensure_capacity(p_.size + given.size());
      append_particles(p_, wall_history_, given, b.next_id[m]);
      b.size[m] += std::int64_t(given.size());
    }
    if (b.plans[m].done()) { b.due[m] = 1; continue; }
    NewParticles batch = b.plans[m].next_batch(b.scenes[m], b.tables[m], existing[m]);
    shift(batch);
    ensure_capacity(p_.size + batch.size());
    append_particles(p_, wall_history_, batch, b.next_id[m]);
    b.size[m] += std::int64_t(batch.size());
    b.due[m] = 1;
  }
  search_.due = true;
  report_.inserted = report_.short_batches = 0;
  for (const auto& pl : b.plans) { report_.inserted += pl.inserted; report_.short_batches += pl.short_batches; }
}

// The rows of the members that keep their lists: the previous lists (copied: the spring lists
// are rebuilt in place) and where each row goes in the new order (grid.sorted, before the
// reorder resets it).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::keep_previous_lists(int n, int kept) {
  const auto rows = [](Kokkos::View<int*, mem>& v, std::size_t k, const char* label) {
    if (v.extent(0) < k) v = Kokkos::View<int*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), k + k / 4 + 16);
  };
  rows(kept_perm_, std::size_t(kept), "kept_prev_row");
  rows(kept_now_, std::size_t(n), "kept_now_row");
  auto perm = kept_perm_; auto now = kept_now_; auto sorted = search_.grid.sorted;
  Kokkos::parallel_for("tumbler::kept_rows_clear", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int r) { now(r) = -1; });
  Kokkos::parallel_for("tumbler::kept_rows", Kokkos::RangePolicy<Exec>(0, kept), KOKKOS_LAMBDA(int k) {
    perm(k) = sorted(k);
    now(sorted(k)) = k;
  });
  kept_rows_.prev_row = kept_perm_;
  kept_rows_.now_row = kept_now_;
  for (int t = 0; t < kTypes; ++t) {
    const NeighborList<Exec>& l = search_.lists[t];
    const int rows_prev = l.n, pairs = l.pairs;
    rows(kept_off_[t], std::size_t(rows_prev + 1), "kept_prev_offsets");
    rows(kept_nb_[t], std::size_t(std::max(pairs, 1)), "kept_prev_neighbors");
    auto po = kept_off_[t]; auto pn = kept_nb_[t]; auto lo = l.offsets; auto ln = l.neighbors;
    if (rows_prev > 0)
      Kokkos::parallel_for("tumbler::kept_offsets", Kokkos::RangePolicy<Exec>(0, rows_prev + 1), KOKKOS_LAMBDA(int r) { po(r) = lo(r); });
    else
      Kokkos::parallel_for("tumbler::kept_offsets", Kokkos::RangePolicy<Exec>(0, 1), KOKKOS_LAMBDA(int r) { po(r) = 0; });
    Kokkos::parallel_for("tumbler::kept_neighbors", Kokkos::RangePolicy<Exec>(0, pairs), KOKKOS_LAMBDA(int e) { pn(e) = ln(e); });
    kept_rows_.prev_offsets[t] = kept_off_[t];
    kept_rows_.prev_neighbors[t] = kept_nb_[t];
  }
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::hold_build_positions(int n) {
  detail::ensure_rows(x_hold_, p_.capacity, "x_hold");
  auto x = p_.x; auto xb = search_.x_build; auto hold = x_hold_;
  auto species = p_.species; auto sp = dev_.species; auto now = member_due_;
  const int mats = batch_.materials_per_member;
  Kokkos::parallel_for("tumbler::hold_positions", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    for (int d = 0; d < 3; ++d) hold(i, d) = x(i, d);
    if (!now(sp(species(i)).material / mats))
      for (int d = 0; d < 3; ++d) x(i, d) = xb(i, d);
  });
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::restore_held_positions(int n) {
  auto x = p_.x; auto hold = x_hold_;
  Kokkos::parallel_for("tumbler::restore_positions", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    for (int d = 0; d < 3; ++d) x(i, d) = hold(i, d);
  });
}

// The batch's rebuild. The members that need one (their particles moved half the skin, new
// particles, set-up or restore) are listed from where they are; the others from their last build
// positions, which gives them back the order and lists they had. Members the guard stopped leave.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::rebuild_members() {
  BatchMembers& b = batch_;
  const int n = int(p_.size);
  auto hdue = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), member_due_);
  auto mask = Kokkos::create_mirror_view(member_due_);
  auto gone = Kokkos::create_mirror_view(member_gone_);
  bool keep_old = false;
  for (int m = 0; m < b.count; ++m) {
    mask(m) = (rebuild_all_ || b.due[m] || hdue(m)) ? 1 : 0;
    gone(m) = b.stopped[m] ? 1 : 0;
    keep_old = keep_old || (!mask(m) && !b.stopped[m]);
  }
  Kokkos::deep_copy(member_due_, mask);
  Kokkos::deep_copy(member_gone_, gone);
  if (keep_old) hold_build_positions(n);
  const detail::BatchMemberOf<Real, Exec> member_of{p_.species, dev_.species, member_gone_, b.materials_per_member};
  const int kept = bin_member_particles(p_.x, n, member_of, b.count, search_.cell_size, search_.grid);
  if (keep_old) keep_previous_lists(n, kept);
  const typename ParticleStore<Real, Exec>::IdView old_ids =
      reorder_.apply(p_, wall_history_, search_.grid, kept, search_.x_build, keep_old ? &x_hold_ : nullptr);
  p_.size = std::size_t(kept);
  // old_ids still holds the leaving particles' rows: their entries are found by no one.
  if (keep_old) {
    const detail::BatchKeeps<Real, Exec> keeps{p_.species, dev_.species, member_due_, b.materials_per_member};
    search_.rebuild(p_, old_ids, dev_.species, !acc_.wants_full_list(), next_id_, report_, keeps, kept_rows_);
    restore_held_positions(kept);
  } else {
    search_.rebuild(p_, old_ids, dev_.species, !acc_.wants_full_list(), next_id_, report_);
  }
  Kokkos::deep_copy(Exec(), member_due_, 0);
  std::fill(b.due.begin(), b.due.end(), 0);
  rebuild_all_ = false;
}

// The guard per member: a member whose particles went non-finite or too fast for its own drum,
// or that holds the step's deepest overlap past the limit, is stopped (named, with the step) and
// leaves the store at the next rebuild; the others go on.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::check_member_guard() {
  report_.peak_overlap_ratio = std::max(report_.peak_overlap_ratio, report_.max_overlap_ratio);
  report_.peak_wall_overlap_ratio = std::max(report_.peak_wall_overlap_ratio, report_.max_wall_overlap_ratio);
  if (!scene_.numerics.guard) return;
  BatchMembers& b = batch_;
  const NumericsSpec& nm = scene_.numerics;
  const bool pair = report_.max_overlap_ratio > nm.guard_max_overlap;
  const bool wall = report_.max_wall_overlap_ratio > nm.guard_max_overlap;
  // A reference speed never falls with time (kernels/engine/reports.hpp), so the members' lowest
  // limit at an earlier step bounds this step's: the limits are computed again only past it.
  if (report_.nonfinite == 0 && report_.max_speed <= b.lowest_limit && !pair && !wall) return;
  std::vector<double> limit(std::size_t(b.count));
  double lowest = 1e300;
  for (int m = 0; m < b.count; ++m) {
    limit[m] = nm.guard_speed_factor * guard_reference_speed(b.scenes[m], time_);
    if (!b.stopped[m] && limit[m] > 0) lowest = std::min(lowest, limit[m]);
  }
  b.lowest_limit = lowest;
  const bool moving = report_.nonfinite > 0 || report_.max_speed > lowest;
  if (!moving && !pair && !wall) return;
  const int n = int(p_.size);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  std::vector<GuardReport> found(std::size_t(b.count));
  const auto local_id = [&](int i) { return hid(i) - b.id_base[std::size_t(b.member_of_species(hs(i)))]; };
  if (moving) {
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
    auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
    std::vector<double> fastest(std::size_t(b.count), 0.0);
    std::vector<int> worst(std::size_t(b.count), -1), nonfinite(std::size_t(b.count), 0);
    for (int i = 0; i < n; ++i) {
      const int m = b.member_of_species(hs(i));
      if (b.stopped[m]) continue;
      double v2 = 0, all = 0;
      for (int d = 0; d < 3; ++d) { v2 += double(hv(i, d)) * double(hv(i, d)); all += double(hv(i, d)) + double(hw(i, d)); }
      if (!std::isfinite(all)) { if (nonfinite[m]++ == 0) worst[m] = i; continue; }
      if (nonfinite[m] == 0 && v2 > fastest[m]) { fastest[m] = v2; worst[m] = i; }
    }
    for (int m = 0; m < b.count; ++m) {
      GuardReport& g = found[m];
      g.nonfinite = nonfinite[m];
      g.max_speed = std::sqrt(fastest[m]);
      g.speed_limit = limit[m];
      if (nonfinite[m] > 0) g.trip = GuardTrip::NonFinite;
      else if (limit[m] > 0 && g.max_speed > limit[m]) g.trip = GuardTrip::Speed;
      if (g.trip != GuardTrip::None && worst[m] >= 0) g.particle_ids.push_back(local_id(worst[m]));
    }
  }
  const auto blame = [&](int worst, GuardTrip trip) {
    if (worst < 0 || worst >= n) return;
    const int m = b.member_of_species(hs(worst));
    if (b.stopped[m] || found[m].trip != GuardTrip::None) return;
    found[m].trip = trip;
    found[m].particle_ids.push_back(local_id(worst));
  };
  if (pair) blame(worst_pair_index_, GuardTrip::Overlap);
  if (wall) blame(worst_wall_index_, GuardTrip::WallOverlap);
  for (int m = 0; m < b.count; ++m) {
    GuardReport& g = found[m];
    if (g.trip == GuardTrip::None || b.stopped[m]) continue;
    g.step = step_;
    g.time = time_;
    g.speed_limit = limit[m];
    g.overlap_ratio = g.trip == GuardTrip::Overlap ? report_.max_overlap_ratio : 0.0;
    g.wall_overlap_ratio = g.trip == GuardTrip::WallOverlap ? report_.max_wall_overlap_ratio : 0.0;
    b.trips[m] = g;
    b.stopped[m] = 1;
    b.size[m] = 0;
    search_.due = true;  // its particles leave at the next rebuild; no other member's lists change
  }
}

template <class Real, class Exec, bool HasSQ>
HostParticles Simulation<Real, Exec, HasSQ>::member_particles(const HostParticles& all, int m) const {
  const int S = batch_.species_per_member;
  const std::int64_t base = batch_.id_base[std::size_t(m)];
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < all.n; ++i)
    if (batch_.member_of_species(all.species(i)) == m) rows.push_back(i);
  HostParticles h;
  h.allocate(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::size_t i = rows[k];
    for (int d = 0; d < 3; ++d) { h.x(k, d) = all.x(i, d); h.v(k, d) = all.v(i, d); h.omega(k, d) = all.omega(i, d); }
    for (int d = 0; d < 4; ++d) h.q(k, d) = all.q(i, d);
    h.species(k) = all.species(i) - m * S;
    h.id(k) = all.id(i) - base;
  }
  return h;
}

template <class Real, class Exec, bool HasSQ>
RunState Simulation<Real, Exec, HasSQ>::member_state(const RunState& all, int m) const {
  const BatchMembers& b = batch_;
  const std::size_t mm = std::size_t(m);
  const std::int64_t base = b.id_base[mm], end = mm + 1 < b.id_base.size() ? b.id_base[mm + 1] : next_id_;
  RunState s;
  s.step = all.step;
  s.time = all.time;
  s.drum_angle = b.angle[mm];
  s.next_id = b.next_id[mm] - base;
  s.inserted = b.plans[mm].inserted;
  s.inserted_per_species = b.plans[mm].inserted_per_species;
  s.rng_state = b.plans[mm].rng.state;
  s.scene_text = b.scenes[mm].source_text;
  s.precision = all.precision;
  s.particles = member_particles(all.particles, m);
  for (std::size_t i = 0; i < all.particles.n; ++i) {
    if (b.member_of_species(all.particles.species(i)) != m) continue;
    for (int d = 0; d < 3; ++d) {
      s.build_positions.push_back(all.build_positions[3 * i + d]);
      s.forces.push_back(all.forces[3 * i + d]);
      s.torques.push_back(all.torques[3 * i + d]);
    }
  }
  const std::size_t w = std::size_t(all.history.width);
  s.history.width = all.history.width;
  for (std::size_t c = 0; c < all.history.owner_id.size(); ++c) {
    const std::int64_t o = all.history.owner_id[c], p = all.history.partner_id[c];
    if (o < base || o >= end) continue;
    s.history.owner_id.push_back(o - base);
    s.history.partner_id.push_back(p >= 0 ? p - base : p);
    s.history.values.insert(s.history.values.end(), all.history.values.begin() + std::ptrdiff_t(c * w),
                            all.history.values.begin() + std::ptrdiff_t((c + 1) * w));
  }
  return s;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::restore_members(const std::vector<const RunState*>& members) {
  BatchMembers& b = batch_;
  if (int(members.size()) != b.count) throw Error("batch", "restore needs a state for every member (or none for a stopped one)");
  const RunState* first = nullptr;
  for (const RunState* s : members) if (s && !first) first = s;
  if (!first) throw Error("batch", "no member has a state to go on from");
  const int S = b.species_per_member;
  RunState all;
  all.step = first->step;
  all.time = first->time;
  all.next_id = next_id_;
  all.precision = first->precision;
  all.history.width = first->history.width;
  std::size_t n = 0;
  for (const RunState* s : members) if (s) n += s->particles.n;
  all.particles.allocate(n);
  std::size_t row = 0;
  for (int m = 0; m < b.count; ++m) {
    const RunState* s = members[std::size_t(m)];
    b.stopped[m] = s == nullptr;
    b.size[m] = 0;
    if (!s) continue;
    if (s->step != first->step)
      throw Error("batch", "member " + std::to_string(m) + "'s state is at step " + std::to_string(s->step) + ", another's at step " +
                  std::to_string(first->step), "states written together (a batch's checkpoints)");
    if (s->history.width != all.history.width && !s->history.owner_id.empty())
      throw Error("batch", "member " + std::to_string(m) + "'s contact history has another width");
    const std::int64_t base = b.id_base[std::size_t(m)];
    for (std::size_t i = 0; i < s->particles.n; ++i, ++row) {
      for (int d = 0; d < 3; ++d) {
        all.particles.x(row, d) = s->particles.x(i, d); all.particles.v(row, d) = s->particles.v(i, d);
        all.particles.omega(row, d) = s->particles.omega(i, d);
      }
      for (int d = 0; d < 4; ++d) all.particles.q(row, d) = s->particles.q(i, d);
      all.particles.species(row) = s->particles.species(i) + m * S;
      all.particles.id(row) = s->particles.id(i) + base;
    }
    all.build_positions.insert(all.build_positions.end(), s->build_positions.begin(), s->build_positions.end());
    all.forces.insert(all.forces.end(), s->forces.begin(), s->forces.end());
    all.torques.insert(all.torques.end(), s->torques.begin(), s->torques.end());
    for (std::size_t c = 0; c < s->history.owner_id.size(); ++c) {
      all.history.owner_id.push_back(s->history.owner_id[c] + base);
      const std::int64_t p = s->history.partner_id[c];
      all.history.partner_id.push_back(p >= 0 ? p + base : p);
    }
    all.history.values.insert(all.history.values.end(), s->history.values.begin(), s->history.values.end());
    InsertionPlan& pl = b.plans[std::size_t(m)];
    pl.inserted = s->inserted;
    if (!s->inserted_per_species.empty()) pl.inserted_per_species = s->inserted_per_species;
    pl.rng.state = s->rng_state;
    b.next_id[m] = base + s->next_id;
    b.angle[m] = s->drum_angle;
    b.size[m] = std::int64_t(s->particles.n);
  }
  auto gone = Kokkos::create_mirror_view(member_gone_);
  for (int m = 0; m < b.count; ++m) gone(m) = b.stopped[m] ? 1 : 0;
  Kokkos::deep_copy(member_gone_, gone);
  std::fill(b.due.begin(), b.due.end(), 0);
  restore(all);
  report_.inserted = report_.to_insert = 0;
  for (const auto& pl : b.plans) { report_.inserted += pl.inserted; report_.to_insert += pl.total; }
}

}  // namespace tumbler
