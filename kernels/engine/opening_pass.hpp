// The step's opening pass over particles: velocity Verlet's opening half-kick and drift, the
// free-rotor turn of aspherical bodies (kernels/physics/verlet.hpp), then f and t cleared for
// this step's force sum (no separate zeroing pass).
#pragma once

#include <Kokkos_Core.hpp>

#include "core/particles.hpp"
#include "kernels/physics/verlet.hpp"

namespace tumbler {

template <class Real, class Exec, bool HasSQ>
struct OpeningPass {
  using mem = typename Exec::memory_space;
  Kokkos::View<Position* [3], mem> x;
  Kokkos::View<Real* [3], mem> v, w, f, t;
  Kokkos::View<Real* [4], mem> q;
  Kokkos::View<const int*, mem> species;
  Kokkos::View<const SpeciesParams<Real>*, mem> sp;
  Real dt, half;

  KOKKOS_INLINE_FUNCTION void operator()(int i) const {
    const SpeciesParams<Real>& s = sp(species(i));
    const Vec3<Real> fi = load3<Real>(f, i);
    const Vec3<Real> vn = half_kicked(load3<Real>(v, i), fi, s.inv_mass, half);
    store3(v, i, vn);
    store3(x, i, load3<Position>(x, i) + Vec3<Position>(dt * vn));
    const Vec3<Real> ti = load3<Real>(t, i);
    if (HasSQ && s.shape == kSuperquadric) {
      Quat<Real> qi = load4<Real>(q, i);
      const Vec3<Real> wn = open_rotation(s, qi, load3<Real>(w, i), ti, dt, half);
      store4(q, i, qi);
      store3(w, i, wn);
    } else {
      store3(w, i, sphere_spin_kicked(s, load3<Real>(w, i), ti, half));
    }
    store3(f, i, Vec3<Real>{});
    store3(t, i, Vec3<Real>{});
  }
};

}  // namespace tumbler
