// A batch's own stages (kernels/engine/members.hpp; included from kernels/engine/stepper.hpp):
// insertion per member, the rebuild that keeps every member's own rebuild steps, the guard per
// member.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace tumbler {

namespace detail {
// A batch particle's member, or -1 for one whose member the guard stopped (it leaves the store).
template <class Real, class Exec>
struct BatchMemberOf {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  Kokkos::View<const int*, typename Exec::memory_space> gone;
  KOKKOS_INLINE_FUNCTION int operator()(int i) const {
    const int m = sp(species(i)).member;
    return gone(m) ? -1 : m;
  }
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
      existing[std::size_t(s / S)].push_back({double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2)), tables_.species[s].radius});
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
    }
    if (b.plans[m].done()) { b.due[m] = 1; continue; }
    NewParticles batch = b.plans[m].next_batch(b.scenes[m], b.tables[m], existing[m]);
    shift(batch);
    ensure_capacity(p_.size + batch.size());
    append_particles(p_, wall_history_, batch, b.next_id[m]);
    b.due[m] = 1;
  }
  search_.due = true;
  report_.inserted = report_.short_batches = 0;
  for (const auto& pl : b.plans) { report_.inserted += pl.inserted; report_.short_batches += pl.short_batches; }
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::hold_build_positions(int n) {
  detail::ensure_rows(x_hold_, p_.capacity, "x_hold");
  auto x = p_.x; auto xb = search_.x_build; auto hold = x_hold_;
  auto species = p_.species; auto sp = dev_.species; auto now = member_due_;
  Kokkos::parallel_for("tumbler::hold_positions", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    for (int d = 0; d < 3; ++d) hold(i, d) = x(i, d);
    if (!now(sp(species(i)).member))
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
  const detail::BatchMemberOf<Real, Exec> member_of{p_.species, dev_.species, member_gone_};
  const int kept = bin_member_particles(p_.x, n, member_of, b.count, search_.cell_size, search_.grid);
  const typename ParticleStore<Real, Exec>::IdView old_ids =
      reorder_.apply(p_, wall_history_, search_.grid, kept, search_.x_build, keep_old ? &x_hold_ : nullptr);
  p_.size = std::size_t(kept);
  // old_ids still holds the leaving particles' rows: their entries are found by no one.
  search_.rebuild(p_, old_ids, dev_.species, !acc_.wants_full_list(), next_id_, report_);
  if (keep_old) restore_held_positions(kept);
  Kokkos::deep_copy(member_due_, 0);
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
  std::vector<double> limit(std::size_t(b.count));
  double lowest = 1e300;
  for (int m = 0; m < b.count; ++m) {
    limit[m] = nm.guard_speed_factor * guard_reference_speed(b.scenes[m], time_);
    if (!b.stopped[m] && limit[m] > 0) lowest = std::min(lowest, limit[m]);
  }
  const bool moving = report_.nonfinite > 0 || report_.max_speed > lowest;
  const bool pair = report_.max_overlap_ratio > nm.guard_max_overlap;
  const bool wall = report_.max_wall_overlap_ratio > nm.guard_max_overlap;
  if (!moving && !pair && !wall) return;
  const int S = b.species_per_member;
  const int n = int(p_.size);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  std::vector<GuardReport> found(std::size_t(b.count));
  const auto local_id = [&](int i) { return hid(i) - b.id_base[std::size_t(hs(i) / S)]; };
  if (moving) {
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
    auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
    std::vector<double> fastest(std::size_t(b.count), 0.0);
    std::vector<int> worst(std::size_t(b.count), -1), nonfinite(std::size_t(b.count), 0);
    for (int i = 0; i < n; ++i) {
      const int m = hs(i) / S;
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
    const int m = hs(worst) / S;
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
    search_.due = true;  // its particles leave at the next rebuild; no other member's lists change
  }
}

}  // namespace tumbler
