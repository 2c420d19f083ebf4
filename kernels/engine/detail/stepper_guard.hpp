// The stability guard's stage (included from kernels/engine/stepper.hpp): host-side comparisons
// of what the step's reductions already brought back, so no extra kernel runs unless it trips.
// What it checks and why: GuardReport in kernels/engine/reports.hpp.
#pragma once

#include <algorithm>
#include <vector>

namespace tumbler {

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::check_guard() {
  if (batch_.enabled()) { check_member_guard(); return; }
  GuardReport& g = report_.guard;
  report_.peak_overlap_ratio = std::max(report_.peak_overlap_ratio, report_.max_overlap_ratio);
  report_.peak_wall_overlap_ratio = std::max(report_.peak_wall_overlap_ratio, report_.max_wall_overlap_ratio);
  if (!scene_.numerics.guard || g.trip != GuardTrip::None) return;
  const double limit = scene_.numerics.guard_speed_factor * guard_reference_speed(scene_, time_);
  const double max_overlap = scene_.numerics.guard_max_overlap;
  GuardTrip trip = GuardTrip::None;
  int worst = -1;
  if (report_.nonfinite > 0) { trip = GuardTrip::NonFinite; worst = nonfinite_index_; }
  else if (limit > 0 && report_.max_speed > limit) { trip = GuardTrip::Speed; worst = fastest_index_; }
  else if (report_.max_overlap_ratio > max_overlap) { trip = GuardTrip::Overlap; worst = worst_pair_index_; }
  else if (report_.max_wall_overlap_ratio > max_overlap) { trip = GuardTrip::WallOverlap; worst = worst_wall_index_; }
  if (trip == GuardTrip::None) return;
  g.trip = trip;
  g.step = step_;
  g.time = time_;
  g.nonfinite = report_.nonfinite;
  g.max_speed = report_.max_speed;
  g.speed_limit = limit;
  g.overlap_ratio = report_.max_overlap_ratio;
  g.wall_overlap_ratio = report_.max_wall_overlap_ratio;
  guard_offenders(trip, limit, worst);
  if (distributed()) gather_offenders(worst >= 0);
}

// The ids of the offenders: the worst particle, then up to 7 more with a non-finite or too-large
// velocity.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::guard_offenders(GuardTrip trip, double limit, int worst) {
  constexpr int kMore = 7;
  const int n = int(p_.size);
  Kokkos::View<int*, mem> found("tumbler::guard_offenders", kMore + 1);
  if (trip == GuardTrip::NonFinite || trip == GuardTrip::Speed) {
    auto v = p_.v; auto w = p_.omega;
    const Real lim2 = trip == GuardTrip::Speed ? Real(limit * limit) : Real(-1);
    Kokkos::parallel_for("tumbler::guard_offenders", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      const Vec3<Real> vi = load3<Real>(v, i), wi = load3<Real>(w, i);
      const bool bad = !kmath::isfinite(vi.x + vi.y + vi.z + wi.x + wi.y + wi.z) || (lim2 > Real(0) && norm2(vi) > lim2);
      if (bad && i != worst) {
        const int k = Kokkos::atomic_fetch_add(&found(0), 1);
        if (k < kMore) found(1 + k) = i;
      }
    });
  }
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), found);
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  GuardReport& g = report_.guard;
  g.particle_ids.clear();
  if (worst >= 0 && worst < n) g.particle_ids.push_back(hid(worst));
  std::vector<std::int64_t> more;
  for (int k = 0; k < std::min(hf(0), kMore); ++k) more.push_back(hid(hf(1 + k)));
  std::sort(more.begin(), more.end());
  g.particle_ids.insert(g.particle_ids.end(), more.begin(), more.end());
}

}  // namespace tumbler
