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

  // The translational half-kick and drift of particle i.
  KOKKOS_INLINE_FUNCTION void kick_and_drift(int i, const SpeciesParams<Real>& s) const {
    const Vec3<Real> vn = half_kicked(load3<Real>(v, i), load3<Real>(f, i), s.inv_mass, half);
    store3(v, i, vn);
    store3(x, i, load3<Position>(x, i) + Vec3<Position>(dt * vn));
  }

  KOKKOS_INLINE_FUNCTION void operator()(int i) const {
    const SpeciesParams<Real>& s = sp(species(i));
    kick_and_drift(i, s);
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

  // Host backends: kLanes particles at a time, the rotations of a block of superquadrics side by
  // side (free_rotor_step_taylor, which the compiler vectorises across the block); a block with a
  // sphere, a tail block, or one whose turn leaves the polynomials' range goes particle by particle.
  // Both give the same bits.
  static constexpr int kLanes = 8;
  KOKKOS_INLINE_FUNCTION void block(int b, int n) const {
    constexpr int W = kLanes;
    const int i0 = b * W;
    const int i1 = i0 + W < n ? i0 + W : n;
    if (!HasSQ || i1 - i0 < W) { for (int i = i0; i < i1; ++i) (*this)(i); return; }
    Real in0[W], in1[W], in2[W], iv0[W], iv1[W], iv2[W];
    Real qw[W], qx[W], qy[W], qz[W], wx[W], wy[W], wz[W], tx[W], ty[W], tz[W];
    for (int k = 0; k < W; ++k) {
      const int i = i0 + k;
      const SpeciesParams<Real>& s = sp(species(i));
      if (s.shape != kSuperquadric) { for (int m = i0; m < i1; ++m) (*this)(m); return; }
      in0[k] = s.inertia[0]; in1[k] = s.inertia[1]; in2[k] = s.inertia[2];
      iv0[k] = s.inv_inertia[0]; iv1[k] = s.inv_inertia[1]; iv2[k] = s.inv_inertia[2];
      qw[k] = q(i, 0); qx[k] = q(i, 1); qy[k] = q(i, 2); qz[k] = q(i, 3);
      wx[k] = w(i, 0); wy[k] = w(i, 1); wz[k] = w(i, 2);
      tx[k] = t(i, 0); ty[k] = t(i, 1); tz[k] = t(i, 2);
    }
    Real widest[W];
    for (int k = 0; k < W; ++k) {  // lanes: straight-line code
      const Real inertia[3] = {in0[k], in1[k], in2[k]}, inv_inertia[3] = {iv0[k], iv1[k], iv2[k]};
      Quat<Real> qi{qw[k], qx[k], qy[k], qz[k]};
      Vec3<Real> lb = kicked_body_momentum(inertia, qi, Vec3<Real>{wx[k], wy[k], wz[k]}, Vec3<Real>{tx[k], ty[k], tz[k]}, half);
      widest[k] = free_rotor_step_taylor(qi, lb, inv_inertia, dt);
      const Vec3<Real> wn = world_omega(inv_inertia, qi, lb);
      qw[k] = qi.w; qx[k] = qi.x; qy[k] = qi.y; qz[k] = qi.z;
      wx[k] = wn.x; wy[k] = wn.y; wz[k] = wn.z;
    }
    Real most = Real(0);
    for (int k = 0; k < W; ++k) most = tmax(most, widest[k]);
    if (!(most < Real(detail::kTaylorHalfAngle))) { for (int i = i0; i < i1; ++i) (*this)(i); return; }
    for (int k = 0; k < W; ++k) {
      const int i = i0 + k;
      kick_and_drift(i, sp(species(i)));
      q(i, 0) = qw[k]; q(i, 1) = qx[k]; q(i, 2) = qy[k]; q(i, 3) = qz[k];
      w(i, 0) = wx[k]; w(i, 1) = wy[k]; w(i, 2) = wz[k];
      store3(f, i, Vec3<Real>{});
      store3(t, i, Vec3<Real>{});
    }
  }
};

}  // namespace tumbler
