// Pair evaluators of mixed scenes: sphere–sphere keeps its analytic fast path; any pair with a
// superquadric goes through the Newton–Raphson narrow phase (kernels/superquadric_contact.hpp),
// warm-started from the history, then the same Hertz–Mindlin model with R* from the curvature
// radii at the contact point. History per entry: spring (3) + warm start (7) + separation (1).
//
// Separation: a superquadric pair found apart keeps a lower bound on its gap and skips the narrow
// phase while the bodies cannot have closed it. The midway solve gives the scale t > 1 at which
// the two bodies, scaled about their centres, touch; since each body contains the ball of its
// smallest semi-axis r (n1, n2 >= 2), t K contains K + (t - 1) B(r), so the gap is at least
// (t - 1)(r_A + r_B). Each step takes off how far the surfaces may have approached: the pair
// kernel reads the half-step velocities that moved the centres from the previous evaluation
// (x += dt v), so the relative drift is dt |v_i - v_j|, and a surface point turns by at most
// dt |omega| I_max / I_min (|L| is conserved in the free-rotor step) times the bounding radius.
#pragma once

#include "kernels/contact_kernel.hpp"
#include "kernels/superquadric_contact.hpp"

namespace tumbler {

inline constexpr int kSqHistoryWidth = 11;
inline constexpr int kSqGapSlot = 10;


template <class Real>
KOKKOS_INLINE_FUNCTION SuperquadricShape<Real> shape_of(const SpeciesParams<Real>& s) {
  return {s.a, s.b, s.c, s.n1, s.n2};
}

// Effective radius from two curvature radii (either may be kFlatRadius; a negative one is concave).
template <class Real>
KOKKOS_INLINE_FUNCTION Real combine_radii(Real ra, Real rb) {
  const Real inv = Real(1) / ra + Real(1) / rb;
  return inv > Real(0) ? Real(1) / inv : ra;
}

// I_max / I_min: bounds |omega| over a free-rotor step by the start's |omega| (|L| is conserved);
// SpeciesParams::turn_reach holds it times the bounding radius, computed once at set-up.
template <class Real>
KOKKOS_INLINE_FUNCTION Real inertia_spread(const SpeciesParams<Real>& s) {
  const Real hi = tmax(tmax(s.inertia[0], s.inertia[1]), s.inertia[2]);
  const Real lo = tmin(tmin(s.inertia[0], s.inertia[1]), s.inertia[2]);
  return lo > Real(0) ? hi / lo : Real(1);
}

template <class Real, class Exec>
struct MixedContact {
  using mem = typename Exec::memory_space;
  SphereContact<Real, Exec> sphere;
  Kokkos::View<const Real* [4], mem> q;
  Kokkos::View<Real* [kSqHistoryWidth], mem> hist;
  SqContactOptions<Real> opt;
  bool bounding_rule;  // curvature rule "bounding": R* from the bounding radii
  bool separation_cache;

  KOKKOS_INLINE_FUNCTION void reset(int k, int from) const {
    for (int c = from; c < kSqHistoryWidth; ++c) hist(k, c) = Real(0);
  }

  KOKKOS_INLINE_FUNCTION PairForce<Real> operator()(int i, int j, int k) const {
    const SpeciesParams<Real>& si = sphere.sp(sphere.species(i));
    const SpeciesParams<Real>& sj = sphere.sp(sphere.species(j));
    Vec3<Real> spring{hist(k, 0), hist(k, 1), hist(k, 2)};
    if (si.shape == kSphere && sj.shape == kSphere) {
      const PairForce<Real> r = sphere(i, j, spring);
      hist(k, 0) = spring.x; hist(k, 1) = spring.y; hist(k, 2) = spring.z;
      return r;
    }
    PairForce<Real> out{{}, {}, {}, Real(0), false, 0, 0};
    const Vec3<Real> xi = load3<Real>(sphere.x, i);
    const Vec3<Real> xj = xi - sphere.domain.separation(xi, load3<Real>(sphere.x, j));
    const Real reach = si.radius + sj.radius;
    if (norm2(xi - xj) >= reach * reach) { reset(k, 0); return out; }
    SqContactResult<Real> c;
    if (si.shape == kSphere) {
      c = sphere_superquadric_contact(xi, si.radius, shape_of(sj), xj, load4<Real>(q, j), opt);
    } else if (sj.shape == kSphere) {
      c = sphere_superquadric_contact(xj, sj.radius, shape_of(si), xi, load4<Real>(q, i), opt);
      c.normal = -c.normal;  // the solver's normal points from i to j here
      const Real t = c.radius_a; c.radius_a = c.radius_b; c.radius_b = t;
    } else {
      const Real gap = hist(k, kSqGapSlot);
      if (gap > Real(0)) {
        const Vec3<Real> dv = load3<Real>(sphere.v, i) - load3<Real>(sphere.v, j);
        const Real turn_i = si.turn_reach * norm(load3<Real>(sphere.omega, i));
        const Real turn_j = sj.turn_reach * norm(load3<Real>(sphere.omega, j));
        const Real left = gap - Real(1.01) * sphere.dt * (norm(dv) + turn_i + turn_j);
        hist(k, kSqGapSlot) = left > Real(0) ? left : Real(0);
        if (left > Real(0)) return out;  // still apart: no solve
      }
      SqWarmStart<Real> w;
      w.point_a = Vec3<Real>{hist(k, 3), hist(k, 4), hist(k, 5)};
      w.point_b = Vec3<Real>{hist(k, 6), hist(k, 7), hist(k, 8)};
      w.lambda = hist(k, 9);
      c = superquadric_contact(shape_of(si), xi, load4<Real>(q, i), shape_of(sj), xj, load4<Real>(q, j), opt, w);
      if (c.iterations > 0 || c.converged) {
        hist(k, 3) = c.warm.point_a.x; hist(k, 4) = c.warm.point_a.y; hist(k, 5) = c.warm.point_a.z;
        hist(k, 6) = c.warm.point_b.x; hist(k, 7) = c.warm.point_b.y; hist(k, 8) = c.warm.point_b.z;
        hist(k, 9) = c.warm.lambda;
      }
      if (separation_cache && c.converged && !c.contact && c.scale > Real(1)) {
        const Real rin = tmin(tmin(si.a, si.b), si.c) + tmin(tmin(sj.a, sj.b), sj.c);
        const Real t_low = c.scale - Real(1) - Real(10) * opt.tolerance;
        hist(k, kSqGapSlot) = t_low > Real(0) ? Real(0.999) * t_low * rin : Real(0);
      }
    }
    // Counted through the force kernel's reduction (no shared atomics in the hot loop).
    out.newton_iterations = c.iterations;
    out.newton_flags = (c.iterations > 0 ? 1 : 0) | (c.fallback ? 2 : 0);
    if (c.contact && !c.converged) {
      // The answer may be far off: apply no force this step, but count it (never silent).
      out.newton_flags |= 4;
      return out;
    }
    if (!c.contact || !(c.overlap > Real(0))) {
      hist(k, 0) = hist(k, 1) = hist(k, 2) = Real(0);
      return out;
    }
    const int flags = out.newton_flags, iters = out.newton_iterations;
    const Real r_eff = bounding_rule ? si.radius * sj.radius / (si.radius + sj.radius) : combine_radii(c.radius_a, c.radius_b);
    const Real m_eff = si.mass * sj.mass / (si.mass + sj.mass);
    out = sphere.contact_force(sphere.pp(si.material, sj.material), c.overlap, r_eff, m_eff, c.normal, c.point - xi,
                               c.point - xj, i, j, spring);
    hist(k, 0) = spring.x; hist(k, 1) = spring.y; hist(k, 2) = spring.z;
    const Real smaller = tmin(tmin(tmin(si.a, si.b), si.c), tmin(tmin(sj.a, sj.b), sj.c));
    out.overlap_ratio = c.overlap / smaller;
    out.touching = true;
    out.newton_flags = flags;
    out.newton_iterations = iters;
    return out;
  }
};

// Wall contact of a superquadric as a WallTouch (point on the wall surface) and its R*.
template <class Real>
KOKKOS_INLINE_FUNCTION WallTouch<Real> superquadric_plane_touch(const SpeciesParams<Real>& s, const Vec3<Real>& x,
                                                                const Quat<Real>& q, const PlaneWall<Real>& w, Real& r_eff) {
  WallTouch<Real> t;
  const SqContactResult<Real> c = superquadric_plane_contact(shape_of(s), x, q, w.point, w.normal);
  if (!c.contact) return t;
  const Vec3<Real> on_wall = c.point - (Real(0.5) * c.overlap) * c.normal;
  if (w.finite) {
    const Vec3<Real> d = on_wall - w.point;
    if (tabs(dot(d, w.u)) > w.half_u || tabs(dot(d, w.v)) > w.half_v) return t;
  }
  t.overlap = c.overlap;
  t.normal = c.normal;
  t.point = on_wall;
  r_eff = c.radius_a;
  return t;
}

template <class Real>
KOKKOS_INLINE_FUNCTION WallTouch<Real> superquadric_mantle_touch(const SpeciesParams<Real>& s, const Vec3<Real>& x,
                                                                 const Quat<Real>& q, const DrumWall<Real>& d, Real& r_eff) {
  WallTouch<Real> t;
  const SqContactResult<Real> c = superquadric_drum_contact(shape_of(s), x, q, d.center, d.axis, d.radius);
  if (!c.contact) return t;
  t.overlap = c.overlap;
  t.normal = c.normal;
  t.point = c.point - (Real(0.5) * c.overlap) * c.normal;
  r_eff = c.radius_a;
  return t;
}

}  // namespace tumbler
