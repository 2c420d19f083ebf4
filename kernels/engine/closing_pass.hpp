// The step's closing pass over particles: one kernel that reads each particle once for four
// stages' work, in this order:
//   1. the force sum: this step's pair forces, gravity, and the partners' shares left in the
//      accumulator's per-thread copies (folded in and cleared);
//   2. wall forces (kernels/forces/wall_forces.hpp);
//   3. the closing half-kick of velocity Verlet (kernels/physics/verlet.hpp) and what the guard
//      reads (the fastest particle, non-finite velocities);
//   4. the rebuild test: the displacement from the build positions the next drift will reach.
// Fused because each is a few loads and adds per particle: a pass each would read x, v, f again
// (docs/architecture.md).
#pragma once

#include <climits>

#include <Kokkos_Core.hpp>

#include "core/particles.hpp"
#include "kernels/forces/force_sinks.hpp"
#include "kernels/forces/particle_stats.hpp"
#include "kernels/forces/wall_forces.hpp"
#include "kernels/physics/verlet.hpp"
#include "kernels/search/domain.hpp"

namespace tumbler {

template <class Real, class Exec, bool HasSQ>
struct ClosingPass {
  using mem = typename Exec::memory_space;
  Kokkos::View<const Position* [3], mem> x, x_build;
  Kokkos::View<Real* [3], mem> v, w, f, t;
  Kokkos::View<const Real* [4], mem> q;
  Kokkos::View<const int*, mem> species;
  Kokkos::View<const SpeciesParams<Real>*, mem> sp;
  typename ForceCopies<Real, Exec>::Fold copies;
  WallForces<Real, Exec, HasSQ> walls;
  Domain<Position> domain;
  Vec3<Real> gravity;
  Real dt, half;
  bool kick;  // false at set-up: forces only
  // A batch (kernels/engine/members.hpp): the members whose particles reach half the skin
  // (limit2: its square) are flagged for the next rebuild.
  Kokkos::View<int*, mem> member_due = {};
  Real limit2 = 0;
  int member_materials = 1;  // a particle's member: its material / member_materials
  // A rank's ghosts (rows from `owned` on) are integrated too (their state is replaced before it
  // is used) but count in no statistic: their owner counts them.
  int owned = INT_MAX;

  KOKKOS_INLINE_FUNCTION void operator()(int i, detail::KickStats<Real>& owner_stats) const {
    detail::KickStats<Real> ghost_stats;
    detail::KickStats<Real>& st = i < owned ? owner_stats : ghost_stats;
    const SpeciesParams<Real>& s = sp(species(i));
    const Vec3<Position> xp = load3<Position>(x, i);
    const Vec3<Real> vi = load3<Real>(v, i), wi = load3<Real>(w, i);
    Vec3<Real> fi = load3<Real>(f, i) + s.mass * gravity;
    Vec3<Real> ti = load3<Real>(t, i);
    copies(i, fi, ti);
    const bool sq = HasSQ && s.shape == kSuperquadric;
    const Quat<Real> qi = sq ? load4<Real>(q, i) : Quat<Real>{};
    walls(typename WallForces<Real, Exec, HasSQ>::Particle{s, i, vi, wi, fi, ti, st}, xp, sq, qi);
    store3(f, i, fi);
    store3(t, i, ti);
    Vec3<Real> vn = vi;
    if (kick) {
      vn = half_kicked(vi, fi, s.inv_mass, half);
      const Vec3<Real> wn = sq ? close_rotation(s, qi, wi, ti, half) : sphere_spin_kicked(s, wi, ti, half);
      store3(v, i, vn);
      store3(w, i, wn);
      const Real v2 = norm2(vn);
      if (v2 > st.speed2) { st.speed2 = v2; st.fastest = i; }
      if (!kmath::isfinite(vn.x + vn.y + vn.z + wn.x + wn.y + wn.z)) {
        st.nonfinite += 1;
        if (st.first_nonfinite < 0 || i < st.first_nonfinite) st.first_nonfinite = i;
      }
    }
    // The next opening half-kick and drift move x by dt (v + dt/2 f / m): the same expression.
    const Real d2 = Real(norm2(domain.separation(drift_position(xp, vn, fi, s.inv_mass, dt, half), load3<Position>(x_build, i))));
    if (d2 > st.disp2) st.disp2 = d2;
    if (member_due.data() != nullptr && d2 > limit2) member_due(s.material / member_materials) = 1;
  }
};

}  // namespace tumbler
