// The stepper's force stages: pair forces over the typed lists, then wall forces with the
// closing half-kick in one particle pass, and the step's one read of statistics (included from
// kernels/engine/stepper.hpp).
#pragma once

#include <cmath>

namespace tumbler {

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::pair_forces() {
  if (!forces_zeroed_) {
    Kokkos::deep_copy(Exec(), p_.f, Real(0));
    Kokkos::deep_copy(Exec(), p_.torque, Real(0));
  }
  forces_zeroed_ = false;
  acc_.begin_step();
  const Domain<Position> dom = domain_cast<Position>(search_.domain);
  const SphereContact<Real, Exec> sc{p_.x, p_.v, p_.omega, p_.species, dev_.species, dev_.pairs, dom, dt_};
  acc_.rows(search_.lists[0], SpherePairEval<Real, Exec>{sc, search_.spring[0].values}, p_.f, p_.torque, pair_stats_[0]);
  if constexpr (HasSQ) {
    const bool bounding = scene_.numerics.curvature == CurvatureRule::Bounding;
    auto& pool = search_.pool;
    acc_.pairs(search_.lists[1], SphereSqPairEval<Real, Exec>{sc, p_.q, search_.spring[1].values, sq_options_, bounding}, p_.f, p_.torque,
               pair_stats_[1]);
    acc_.pairs(search_.lists[2],
               SqSqPairEval<Real, Exec>{sc, p_.q, search_.gap.values, pool.slot, pool.values, pool.source(), sq_options_, bounding,
                                        scene_.numerics.separation_cache, pool.width == kSqCompactWidth},
               p_.f, p_.torque, pair_stats_[2]);
  }
}

// Each mesh's pose (a cosine and a sine for a rotating one) once per step, not per particle.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::update_mesh_poses() {
  if (dev_.nmeshes == 0) return;
  auto walls = dev_.meshes.walls;
  auto poses = dev_.meshes.poses;
  const double now = time_;
  Kokkos::parallel_for("tumbler::mesh_poses", Kokkos::RangePolicy<Exec>(0, dev_.nmeshes),
                       KOKKOS_LAMBDA(int m) { poses(m) = mesh_pose(walls(m), now); });
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::wall_forces_and_close_kick(bool kick) {
  update_mesh_poses();
  WallForces<Real, Exec, HasSQ> walls;
  walls.sp = dev_.species;
  walls.pp = dev_.pairs;
  walls.planes = dev_.planes;
  walls.drum = dev_.drum;
  walls.has_drum = dev_.has_drum;
  walls.nplanes = dev_.nplanes;
  walls.nmeshes = dev_.nmeshes;
  walls.mesh_slot0 = dev_.mesh_slot0();
  walls.mwalls = dev_.meshes.walls;
  walls.mposes = dev_.meshes.poses;
  walls.mtris = dev_.meshes.triangles;
  walls.mcell_off = dev_.meshes.cell_offsets;
  walls.mcell_tris = dev_.meshes.cell_triangles;
  walls.medges = dev_.meshes.vertex_edges;
  walls.history = wall_history_;
  walls.omega_d = Real(drum_omega_now_);
  walls.dt = dt_;
  walls.bounding = scene_.numerics.curvature == CurvatureRule::Bounding;
  if (batch_.enabled()) {
    walls.member_omega = member_omega_;
    walls.member_materials = batch_.materials_per_member;
  }
  ClosingPass<Real, Exec, HasSQ> pass{p_.x, search_.x_build, p_.v, p_.omega, p_.f, p_.torque, p_.q, p_.species, dev_.species,
                                      acc_.copies.fold(), walls, domain_cast<Position>(search_.domain), gravity_, dt_,
                                      Real(0.5) * dt_, kick};
  if (distributed()) pass.owned = n_own_;
  if (batch_.enabled()) {
    pass.member_due = member_due_;
    pass.limit2 = Real(0.25) * search_.skin * search_.skin;
    pass.member_materials = batch_.materials_per_member;
  }
  Kokkos::parallel_reduce("tumbler::walls_and_kick", Kokkos::RangePolicy<Exec>(0, int(p_.size)), pass,
                          Kokkos::Sum<detail::KickStats<Real>, mem>(kick_stats_));
  read_step_stats();
}

// The step's one synchronisation: pair and particle statistics from the device.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::read_step_stats() {
  ContactStats<Real> cs;
  for (int k = 0; k < kTypes; ++k) {
    ContactStats<Real> part;
    Kokkos::deep_copy(part, pair_stats_[k]);
    cs += part;
  }
  detail::KickStats<Real> ks;
  Kokkos::deep_copy(ks, kick_stats_);
  if (acc_.wants_full_list()) cs.contacts /= 2;  // each contact was seen from both sides
  if (distributed()) reduce_step_stats(cs, ks);
  for (int k = 0; k < 5; ++k) newton_totals_[k] += cs.newton[k];
  if constexpr (HasSQ) {
    report_.newton_solves = newton_totals_[0];
    report_.newton_iterations = newton_totals_[1];
    report_.newton_fallbacks = fallbacks_before_ + newton_totals_[2];
    report_.newton_unconverged = newton_totals_[3];
    report_.contact_reuses = newton_totals_[4];
    if (cs.pool_overflow > 0) {
      report_.pool_overflows += cs.pool_overflow;
      search_.pool_overflowed(cs.pool_overflow);
      rebuild_all_ = true;
    }
  }
  report_.contacts = cs.contacts;
  report_.wall_contacts = ks.wall_contacts;
  report_.nonfinite = ks.nonfinite;
  report_.max_overlap_ratio = double(cs.max_overlap_ratio);
  report_.max_wall_overlap_ratio = double(ks.wall_ratio);
  report_.max_speed = std::sqrt(double(ks.speed2));
  worst_pair_index_ = cs.worst_pair_first;
  worst_wall_index_ = ks.worst_wall;
  fastest_index_ = ks.fastest;
  nonfinite_index_ = ks.first_nonfinite;
  if (ks.disp2 > Real(0.25) * search_.skin * search_.skin) search_.due = true;
}

// The rebuild test for the state as it is (after restore(), where no step has made it).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::predict_rebuild() {
  const int n = int(p_.size);
  auto x = p_.x; auto v = p_.v; auto f = p_.f; auto xb = search_.x_build;
  auto species = p_.species; auto sp = dev_.species;
  const Domain<Position> dom = domain_cast<Position>(search_.domain);
  const Real dt = dt_, half = Real(0.5) * dt_;
  const Real limit2 = Real(0.25) * search_.skin * search_.skin;
  auto member_due = member_due_;  // a batch's members flag themselves (members.hpp)
  const int mats = std::max(1, batch_.materials_per_member);
  Real m2 = 0;
  Kokkos::parallel_reduce(
      "tumbler::predict_rebuild", Kokkos::RangePolicy<Exec>(0, n),
      KOKKOS_LAMBDA(int i, Real& m) {
        const SpeciesParams<Real>& s = sp(species(i));
        const Real d2 = Real(norm2(dom.separation(drift_position(load3<Position>(x, i), load3<Real>(v, i), load3<Real>(f, i), s.inv_mass, dt, half),
                                                  load3<Position>(xb, i))));
        if (d2 > m) m = d2;
        if (member_due.data() != nullptr && d2 > limit2) member_due(s.material / mats) = 1;
      },
      Kokkos::Max<Real>(m2));
  if (distributed()) m2 = Real(comm_->max(double(m2)));
  if (m2 > Real(0.25) * search_.skin * search_.skin) search_.due = true;
}

}  // namespace tumbler
