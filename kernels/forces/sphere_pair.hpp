// Sphere–sphere contact: the evaluator of a sphere–sphere list (load the pair's data from Views,
// the analytic overlap, the Hertz–Mindlin model, return forces) and the shared contact_force that
// every shape pair ends in. Accumulation lives in kernels/forces/accumulation.hpp; these functors
// know nothing of how sums are formed.
#pragma once

#include "core/particles.hpp"
#include "core/quat.hpp"
#include "kernels/forces/pair_force.hpp"
#include "kernels/physics/contact_params.hpp"
#include "kernels/physics/hertz_mindlin.hpp"
#include "kernels/search/domain.hpp"

namespace tumbler {

// The data of a list row's owner, loaded once for all its partners. Its position stays in double
// (Position): pair geometry is computed relative to it.
template <class Real>
struct OwnerData {
  Vec3<Position> x;
  Vec3<Real> v, w;
  Real radius, mass;
  int material, shape;
};

// Smallest principal moment: the rolling-torque cap about any axis (the conservative one).
template <class Real>
KOKKOS_INLINE_FUNCTION Real min_inertia(const SpeciesParams<Real>& s) {
  return tmin(tmin(s.inertia[0], s.inertia[1]), s.inertia[2]);
}
template <class Real>
KOKKOS_INLINE_FUNCTION Real pair_inertia(const SpeciesParams<Real>& a, const SpeciesParams<Real>& b) {
  const Real ia = min_inertia(a), ib = min_inertia(b);
  return ia * ib / (ia + ib);
}

// Sphere–sphere contact with tangential history xi (3 reals).
template <class Real, class Exec>
struct SphereContact {
  using mem = typename Exec::memory_space;
  Kokkos::View<const Position* [3], mem> x;
  Kokkos::View<const Real* [3], mem> v, omega;
  Kokkos::View<const int*, mem> species;
  Kokkos::View<const SpeciesParams<Real>*, mem> sp;
  Kokkos::View<const PairParams<Real>**, mem> pp;
  Domain<Position> domain;
  Real dt;

  KOKKOS_INLINE_FUNCTION OwnerData<Real> owner(int i) const {
    const SpeciesParams<Real>& s = sp(species(i));
    return {load3<Position>(x, i), load3<Real>(v, i), load3<Real>(omega, i), s.radius, s.mass, s.material, s.shape};
  }
  // x_i - x_j (minimum image) in double, then in the kernel's precision: the pair's geometry
  // relative to its owner i, accurate anywhere in the domain at either precision.
  KOKKOS_INLINE_FUNCTION Vec3<Real> separation(const OwnerData<Real>& o, int j) const {
    return Vec3<Real>(domain.separation(o.x, load3<Position>(x, j)));
  }

  // A pair's species and offset, with the owner i at the origin: rel = x_j - x_i (minimum image),
  // reach = the sum of the bounding radii.
  struct Pair {
    const SpeciesParams<Real>& si;
    const SpeciesParams<Real>& sj;
    Vec3<Real> rel;
    Real reach;
  };
  KOKKOS_INLINE_FUNCTION Pair pair(const OwnerData<Real>& o, int i, int j) const {
    const SpeciesParams<Real>& si = sp(species(i));
    const SpeciesParams<Real>& sj = sp(species(j));
    return {si, sj, -separation(o, j), si.radius + sj.radius};
  }

  // Hertz–Mindlin force and torques of a contact with normal n (from j to i) and lever arms to
  // the contact point, for any pair of shapes; updates the spring xi.
  KOKKOS_INLINE_FUNCTION PairForce<Real> contact_force(const PairParams<Real>& p, Real overlap, Real r_eff, Real m_eff,
                                                       const Vec3<Real>& n, const Vec3<Real>& arm_i, const Vec3<Real>& arm_j,
                                                       const Vec3<Real>& vi, const Vec3<Real>& wi, int j, Vec3<Real>& xi,
                                                       Real rolling_inertia) const {
    PairForce<Real> out{{}, {}, {}, Real(0), false, 0, 0};
    const Vec3<Real> wj = load3<Real>(omega, j);
    const Vec3<Real> v_rel = vi + cross(wi, arm_i) - load3<Real>(v, j) - cross(wj, arm_j);
    const HertzForce<Real> h = hertz_mindlin(p, overlap, r_eff, m_eff, n, v_rel, xi, dt);
    out.force_i = h.force;
    out.torque_i = cross(arm_i, h.force);
    out.torque_j = cross(arm_j, -h.force);
    if (p.rolling_friction > Real(0)) {
      const Vec3<Real> tr = rolling_torque(p.rolling_friction, r_eff, h.normal_force, wi - wj, rolling_inertia, dt);
      out.torque_i += tr;
      out.torque_j -= tr;
    }
    out.touching = true;
    return out;
  }
  KOKKOS_INLINE_FUNCTION PairForce<Real> contact_force(const PairParams<Real>& p, Real overlap, Real r_eff, Real m_eff,
                                                       const Vec3<Real>& n, const Vec3<Real>& arm_i, const Vec3<Real>& arm_j,
                                                       int i, int j, Vec3<Real>& xi) const {
    return contact_force(p, overlap, r_eff, m_eff, n, arm_i, arm_j, load3<Real>(v, i), load3<Real>(omega, i), j, xi,
                         pair_inertia(sp(species(i)), sp(species(j))));
  }

  // Force of two overlapping spheres (the caller found dist2 = |d|^2 < (r_i + r_j)^2); o = owner(i).
  KOKKOS_INLINE_FUNCTION PairForce<Real> touching_spheres(const OwnerData<Real>& o, int i, int j, const SpeciesParams<Real>& sj,
                                                          const Vec3<Real>& d, Real dist2, Vec3<Real>& xi) const {
    const Real rsum = o.radius + sj.radius;
    const Real dist = kmath::sqrt(dist2);
    const Real overlap = rsum - dist;
    // Coincident centres: any direction, but opposite for (i, j) and (j, i), so that a full list
    // (which evaluates the pair from both sides) pushes the two apart instead of both along +z.
    const Vec3<Real> n = dist > Real(0) ? d / dist : Vec3<Real>{0, 0, i < j ? Real(1) : Real(-1)};
    const Real r_eff = o.radius * sj.radius / rsum;
    const Real m_eff = o.mass * sj.mass / (o.mass + sj.mass);
    // Lever arms to the contact point, which sits inside the overlap zone.
    const Vec3<Real> arm_i = -(o.radius - Real(0.5) * overlap) * n;
    const Vec3<Real> arm_j = (sj.radius - Real(0.5) * overlap) * n;
    // Spheres: I = 2/5 m r^2, so the pair's rolling inertia needs no table lookup.
    const Real ii = Real(0.4) * o.mass * o.radius * o.radius, ij = Real(0.4) * sj.mass * sj.radius * sj.radius;
    PairForce<Real> out = contact_force(pp(o.material, sj.material), overlap, r_eff, m_eff, n, arm_i, arm_j, o.v, o.w, j, xi,
                                        ii * ij / (ii + ij));
    out.overlap_ratio = overlap / tmin(o.radius, sj.radius);
    out.touching = true;
    return out;
  }

  KOKKOS_INLINE_FUNCTION PairForce<Real> operator()(int i, int j, Vec3<Real>& xi) const {
    const OwnerData<Real> o = owner(i);
    const SpeciesParams<Real>& sj = sp(species(j));
    const Vec3<Real> d = separation(o, j);
    const Real dist2 = norm2(d);
    const Real rsum = o.radius + sj.radius;
    if (dist2 >= rsum * rsum) { xi = Vec3<Real>{}; return PairForce<Real>{{}, {}, {}, Real(0), false, 0, 0}; }
    return touching_spheres(o, i, j, sj, d, dist2, xi);
  }
};

// Evaluator of a sphere–sphere list: the spring lives per list entry and only touching pairs
// read and write it (a pair that opens clears it once).
template <class Real, class Exec>
struct SpherePairEval {
  SphereContact<Real, Exec> c;
  Kokkos::View<Real* [3], typename Exec::memory_space> spring;
  KOKKOS_INLINE_FUNCTION OwnerData<Real> row(int i) const { return c.owner(i); }
  KOKKOS_INLINE_FUNCTION PairForce<Real> operator()(const OwnerData<Real>& o, int i, int j, int k, ContactStats<Real>&) const {
    const SpeciesParams<Real>& sj = c.sp(c.species(j));
    const Vec3<Real> d = c.separation(o, j);
    const Real dist2 = norm2(d);
    const Real rsum = o.radius + sj.radius;
    if (dist2 >= rsum * rsum) {
      if (spring(k, 0) != Real(0) || spring(k, 1) != Real(0) || spring(k, 2) != Real(0))
        spring(k, 0) = spring(k, 1) = spring(k, 2) = Real(0);  // contact open: reset the spring
      return PairForce<Real>{{}, {}, {}, Real(0), false, 0, 0};
    }
    Vec3<Real> xi{spring(k, 0), spring(k, 1), spring(k, 2)};
    const PairForce<Real> r = c.touching_spheres(o, i, j, sj, d, dist2, xi);
    spring(k, 0) = xi.x; spring(k, 1) = xi.y; spring(k, 2) = xi.z;
    return r;
  }
};

}  // namespace tumbler
