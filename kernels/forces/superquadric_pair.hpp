// Pair evaluators of mixed scenes: sphere–sphere keeps its analytic fast path; any pair with a
// superquadric goes through the Newton–Raphson narrow phase (kernels/geometry/superquadric_contact.hpp),
// warm-started from the history, then the same Hertz–Mindlin model with R* from the curvature
// radii at the contact point. State: a spring per entry for pairs with a sphere; for two
// superquadrics a gap bound per entry and the spring and warm start in a compact pool.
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

#include "kernels/search/contact_history.hpp"
#include "kernels/forces/pair_force.hpp"
#include "kernels/forces/sphere_pair.hpp"
#include "kernels/geometry/superquadric_contact.hpp"

namespace tumbler {

// Checkpointed history of a superquadric pair: spring (3), warm start (7: the midway point in both
// body frames, then the multiplier), gap bound (1), then, with contact reuse, the last solve of a
// touching pair (17); the pool's columns in that order around the gap. kSqHistoryWidth is the
// widest; a run without reuse writes 11. A scene whose superquadrics are all ellipsoids keeps the
// compact pool: the spring and the multiplier (4 columns; the ellipsoid solve starts from the
// multiplier alone), written to the same 11 history columns with the two points zero.
inline constexpr int kSqHistoryWidth = 28;
inline constexpr int kSqGapSlot = 10;
inline constexpr int kSqMultiplierColumn = 9;  // history column of the warm start's multiplier
inline constexpr int kSqCompactWidth = 4;
// History column of pool column c (compact: the ellipsoid layout).
KOKKOS_INLINE_FUNCTION constexpr int sq_history_column(int c, bool compact) {
  return compact ? (c < 3 ? c : kSqMultiplierColumn) : (c < kSqGapSlot ? c : c + 1);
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

// Hertz–Mindlin force of a superquadric pair the narrow phase found touching (c, solved with the
// owner o = i at the origin and partner j at rel = x_j - x_i); updates the spring; carries the solve's Newton counts (flags, iters)
// into the result and the step's statistics. Shared by both superquadric list evaluators.
template <class Real, class Exec>
KOKKOS_INLINE_FUNCTION PairForce<Real> superquadric_pair_force(const SphereContact<Real, Exec>& sphere, const SpeciesParams<Real>& si,
                                                               const SpeciesParams<Real>& sj, const SqContactResult<Real>& c,
                                                               const OwnerData<Real>& o, const Vec3<Real>& rel, int j, Vec3<Real>& spring,
                                                               bool bounding_rule, int flags, int iters, ContactStats<Real>& st) {
  const Real r_eff = bounding_rule ? si.radius * sj.radius / (si.radius + sj.radius) : combine_radii(c.radius_a, c.radius_b);
  const Real m_eff = si.mass * sj.mass / (si.mass + sj.mass);
  PairForce<Real> out = sphere.contact_force(sphere.pp(si.material, sj.material), c.overlap, r_eff, m_eff, c.normal, c.point,
                                             c.point - rel, o.v, o.w, j, spring, pair_inertia(si, sj));
  const Real smaller = tmin(tmin(tmin(si.a, si.b), si.c), tmin(tmin(sj.a, sj.b), sj.c));
  out.overlap_ratio = c.overlap / smaller;
  out.touching = true;
  out.newton_flags = flags;
  out.newton_iterations = iters;
  st.count(out);
  return out;
}

// Sphere–superquadric list (either order): no warm start (the solver starts from the sphere's
// centre), so the state is the spring alone, per list entry, as for two spheres.
template <class Real, class Exec>
struct SphereSqPairEval {
  using mem = typename Exec::memory_space;
  SphereContact<Real, Exec> sphere;
  Kokkos::View<const Real* [4], mem> q;
  Kokkos::View<Real* [3], mem> spring;
  SqContactOptions<Real> opt;
  bool bounding_rule;

  KOKKOS_INLINE_FUNCTION OwnerData<Real> row(int i) const { return sphere.owner(i); }
  KOKKOS_INLINE_FUNCTION PairForce<Real> operator()(const OwnerData<Real>& o, int i, int j, int k, ContactStats<Real>& st) const {
    PairForce<Real> out{{}, {}, {}, Real(0), false, 0, 0};
    const auto p = sphere.pair(o, i, j);  // i sits at the origin
    const SpeciesParams<Real>&si = p.si, &sj = p.sj;
    const Vec3<Real> rel = p.rel, xi{};
    const Real reach = p.reach;
    auto clear = [&]() {
      if (spring(k, 0) != Real(0) || spring(k, 1) != Real(0) || spring(k, 2) != Real(0)) spring(k, 0) = spring(k, 1) = spring(k, 2) = Real(0);
    };
    if (norm2(rel) >= reach * reach) { clear(); return out; }
    SqContactResult<Real> c;
    if (si.shape == kSphere) {
      c = sphere_superquadric_contact(xi, si.radius, shape_of(sj), rel, load4<Real>(q, j), opt);
    } else {
      c = sphere_superquadric_contact(rel, sj.radius, shape_of(si), xi, load4<Real>(q, i), opt);
      c.normal = -c.normal;  // the solver's normal points from i to j here
      const Real t = c.radius_a; c.radius_a = c.radius_b; c.radius_b = t;
    }
    // Counted through the force kernel's reduction (no shared atomics in the hot loop).
    out.newton_iterations = c.iterations;
    out.newton_flags = (c.iterations > 0 || c.converged ? 1 : 0) | (c.fallback ? 2 : 0);
    if (c.contact && !c.converged) {
      // The answer may be far off (a sphere centre inside the body): no force this step, counted.
      out.newton_flags |= 4;
      st.count(out);
      return out;
    }
    if (!c.contact || !(c.overlap > Real(0))) { clear(); st.count(out); return out; }
    const int flags = out.newton_flags, iters = out.newton_iterations;
    Vec3<Real> h{spring(k, 0), spring(k, 1), spring(k, 2)};
    out = superquadric_pair_force(sphere, si, sj, c, o, rel, j, h, bounding_rule, flags, iters, st);
    spring(k, 0) = h.x; spring(k, 1) = h.y; spring(k, 2) = h.z;
    return out;
  }
};

// Superquadric–superquadric list. Per entry: the separation-cache gap bound (kernels comment at
// the top). In the compact pool (a slot per active pair): the spring (3), the warm start (7) and
// the last solve of a touching pair as its owner's body frame saw it (17, contact reuse below);
// with only ellipsoids and no reuse, the spring and the multiplier (kSqCompactWidth).
// A pair takes a slot when its narrow phase runs and keeps it while it is touching or close
// (gap below kNearGap of the two smallest semi-axes); a pair that moves apart returns to the
// gap alone. A pair that finds the pool full runs cold and without a stored spring for this step,
// is counted, and the run rebuilds with a larger pool.
inline constexpr int kSqPoolWidth = 27;  // spring 3 + warm start 7 + last solve 17 (contact reuse only)
inline constexpr int kSqReuse = 10;      // first pool column of the last solve; the width without reuse

// Contact reuse (temporal coherence). After a solve that finds the pair touching, the pool keeps
// it in A's (the owner's) body frame: B's centre r0 and orientation q0 relative to A, the normal
// n0 (B to A), the overlap d0, the contact midpoint m0 and the two curvature radii. While B has
// moved little relative to A since then, the solve is carried to first order: B's displacement
// dr = r - r0 and rotation phi (dq = q q0^-1 ~ (1, phi/2)) change the overlap by
//     d = d0 + n0 . dr + n0 . (phi x b0),   b0 = m0 + d0/2 n0 - r0  (B's contact point from its centre),
// the envelope theorem for the support functions of two convex bodies (the contact points and
// normal are stationary to first order), with n0, the radii and m0 + dr/2 kept. The error is
// second order: |motion|^2 / (2 R*) in the overlap and |motion| / R* radians in the normal, for
// motion = |dr| + |phi| R_B. A pair solves again once motion exceeds reuse_bound times the smaller
// semi-axis, after reuse_max_steps carried steps, or when the carried overlap opens; a pair that
// moves rigidly with its neighbour (a bed turning with the drum) is carried exactly.
struct SqReuseSlots {
  static constexpr int r0 = kSqReuse, q0 = kSqReuse + 3, n0 = kSqReuse + 7, d0 = kSqReuse + 10, m0 = kSqReuse + 11,
                       radius_a = kSqReuse + 14, radius_b = kSqReuse + 15, steps = kSqReuse + 16;
};
inline constexpr double kNearGap = 0.05;

// The gap bound is kept in float at either precision (4 B an entry instead of 8): a lower bound
// only needs to stay below the true gap, so it is rounded down, never to nearest. In the pair
// kernel, without a branch (whether rounding went up is a coin toss the predictor loses): the
// nearest float times (1 - 2^-23) is at least one float step below it, so below x. A double run
// stores a bound 1.2e-7 of itself smaller than it could; a float run stores its bound unchanged.
inline constexpr float kOneFloatStepDown = 1.0f - 1.1920929e-7f;  // 1 - 2^-23
template <class Real>
KOKKOS_INLINE_FUNCTION float gap_bound_store(Real x) {
  if constexpr (sizeof(Real) <= sizeof(float)) {
    return x > Real(0) ? float(x) : 0.0f;
  } else {
    const float f = float(x) * kOneFloatStepDown;
    return x > Real(0) ? f : 0.0f;
  }
}
// The same from a checkpoint: a value that a float holds exactly (every bound a run stored) is
// read back unchanged, so a resumed run takes the steps the uninterrupted one did.
inline float gap_bound_below(double x) {
  if (!(x > 0)) return 0.0f;
  const float f = float(x);
  return double(f) > x ? f * kOneFloatStepDown : f;
}

template <class Real, class Exec>
struct SqSqPairEval {
  using mem = typename Exec::memory_space;
  SphereContact<Real, Exec> sphere;
  Kokkos::View<const Real* [4], mem> q;
  Kokkos::View<float* [1], mem> gap;      // per entry (gap_bound_store)
  Kokkos::View<int*, mem> slot;           // per entry
  Kokkos::View<Real**, mem> pool;         // per slot: kSqReuse reals, kSqPoolWidth with contact reuse
  SlotSource<mem> slots;                  // where a pair takes a new slot
  SqContactOptions<Real> opt;
  bool bounding_rule;
  bool separation_cache;
  bool compact;  // kSqCompactWidth columns: the warm start is the multiplier alone (all ellipsoids)

  KOKKOS_INLINE_FUNCTION void release(int k, int s) const {
    for (int c = 0; c < int(pool.extent(1)); ++c) pool(s, c) = Real(0);
    slot(k) = -1;
  }

  KOKKOS_INLINE_FUNCTION OwnerData<Real> row(int i) const { return sphere.owner(i); }

  // An entry between its separation tests and its force: what the narrow phase and back() need.
  struct Pending {
    int i, j, k, s;
    Vec3<Real> rel;  // x_j - x_i
    Quat<Real> qa, qb;
  };

  KOKKOS_INLINE_FUNCTION PairForce<Real> operator()(const OwnerData<Real>& o, int i, int j, int k, ContactStats<Real>& st) const {
    PairForce<Real> out;
    Pending pd;
    if (front(o, i, j, k, st, out, pd)) return out;
    const SpeciesParams<Real>& si = sphere.sp(sphere.species(i));
    const SpeciesParams<Real>& sj = sphere.sp(sphere.species(j));
    return back(o, pd, superquadric_contact(shape_of(si), Vec3<Real>{}, pd.qa, shape_of(sj), pd.rel, pd.qb, opt, warm_start(pd.s)), st);
  }

  // The entry up to its narrow phase: true when it ends here (out is its force: apart by the
  // bounding spheres or the separation cache, or carried by contact reuse), else pd for the solve.
  KOKKOS_FORCEINLINE_FUNCTION bool front(const OwnerData<Real>& o, int i, int j, int k, ContactStats<Real>& st, PairForce<Real>& out,
                                    Pending& pd) const {
    out = PairForce<Real>{{}, {}, {}, Real(0), false, 0, 0};
    const auto p = sphere.pair(o, i, j);  // i sits at the origin
    const SpeciesParams<Real>&si = p.si, &sj = p.sj;
    const Vec3<Real> rel = p.rel;
    const Real reach = p.reach;
    const int s = slot(k);
    if (norm2(rel) >= reach * reach) {
      if (s >= 0) release(k, s);
      gap(k, 0) = 0.0f;
      return true;
    }
    if (still_apart(o, j, k, si, sj)) return true;  // no solve
    const Quat<Real> qa = load4<Real>(q, i), qb = load4<Real>(q, j);
    if (s >= 0 && opt.reuse_bound > Real(0)) {
      const Real smaller = tmin(tmin(tmin(si.a, si.b), si.c), tmin(tmin(sj.a, sj.b), sj.c));
      SqContactResult<Real> carried;
      if (carry(s, qa, qb, rel, sj.radius, smaller, carried)) {
        Vec3<Real> spring{pool(s, 0), pool(s, 1), pool(s, 2)};
        out = superquadric_pair_force(sphere, si, sj, carried, o, rel, j, spring, bounding_rule, 8, 0, st);
        pool(s, 0) = spring.x; pool(s, 1) = spring.y; pool(s, 2) = spring.z;
        return true;
      }
    }
    pd = Pending{i, j, k, s, rel, qa, qb};
    return false;
  }

  // The entry from its narrow phase's answer c: the gap bound, the slot, the warm start, the force.
  KOKKOS_FORCEINLINE_FUNCTION PairForce<Real> back(const OwnerData<Real>& o, const Pending& pd, const SqContactResult<Real>& c,
                                              ContactStats<Real>& st) const {
    PairForce<Real> out{{}, {}, {}, Real(0), false, 0, 0};
    const SpeciesParams<Real>& si = sphere.sp(sphere.species(pd.i));
    const SpeciesParams<Real>& sj = sphere.sp(sphere.species(pd.j));
    const int k = pd.k, j = pd.j;
    int s = pd.s;
    out.newton_iterations = c.iterations;
    out.newton_flags = (c.iterations > 0 || c.converged ? 1 : 0) | (c.fallback ? 2 : 0);
    const Real rin = tmin(tmin(si.a, si.b), si.c) + tmin(tmin(sj.a, sj.b), sj.c);
    Real t_low = Real(0);
    if (separation_cache && c.converged && !c.contact && c.scale > Real(1)) {
      t_low = c.scale - Real(1) - Real(10) * opt.tolerance;
      gap(k, 0) = gap_bound_store(Real(0.999) * t_low * rin);
    }
    const bool touching = c.contact && c.converged && c.overlap > Real(0);
    const bool keep = touching || !(t_low > Real(kNearGap));
    if (!keep) {
      if (s >= 0) release(k, s);
      st.count(out);
      return out;
    }
    if (s < 0 && (c.iterations > 0 || c.converged || touching)) {
      s = slots.acquire();
      if (s >= 0) { slot(k) = s; for (int m = 0; m < int(pool.extent(1)); ++m) pool(s, m) = Real(0); }
      else st.pool_overflow += 1;
    }
    if (s >= 0 && (c.iterations > 0 || c.converged)) store_warm_start(s, c.warm);
    if (c.contact && !c.converged) {
      // The answer may be far off: apply no force this step, but count it (never silent).
      out.newton_flags |= 4;
      st.count(out);
      return out;
    }
    if (!touching) {
      if (s >= 0) {
        pool(s, 0) = pool(s, 1) = pool(s, 2) = Real(0);
        if (opt.reuse_bound > Real(0)) pool(s, SqReuseSlots::steps) = Real(0);
      }
      st.count(out);
      return out;
    }
    const int flags = out.newton_flags, iters = out.newton_iterations;
    Vec3<Real> spring = s >= 0 ? Vec3<Real>{pool(s, 0), pool(s, 1), pool(s, 2)} : Vec3<Real>{};
    out = superquadric_pair_force(sphere, si, sj, c, o, pd.rel, j, spring, bounding_rule, flags, iters, st);
    if (s >= 0) {
      pool(s, 0) = spring.x; pool(s, 1) = spring.y; pool(s, 2) = spring.z;
      if (opt.reuse_bound > Real(0)) keep_solve(s, pd.qa, pd.qb, pd.rel, c);
    }
    return out;
  }

  // Batched narrow phase (kernels/forces/accumulation.hpp, BatchedEntryPass): entries that need
  // an ellipsoid solve wait in a batch of W lanes and are solved side by side
  // (detail::ellipsoid_lanes, the same bits as one at a time); every other entry ends in stage().
  template <int W>
  struct Batch {
    detail::EllipsoidLanes<Real, W> z;
    Pending pd[W];
    int n = 0;
  };
  // true: the entry has ended (out is its force); false: it waits in lane b.n - 1.
  template <int W>
  KOKKOS_INLINE_FUNCTION bool stage(const OwnerData<Real>& o, int i, int j, int k, ContactStats<Real>& st, PairForce<Real>& out,
                                    Batch<W>& b) const {
    Pending pd;
    if (front(o, i, j, k, st, out, pd)) return true;
    const SuperquadricShape<Real> sa = shape_of(sphere.sp(sphere.species(i))), sb = shape_of(sphere.sp(sphere.species(j)));
    const bool ellipsoids = sa.n1 == Real(2) && sa.n2 == Real(2) && sb.n1 == Real(2) && sb.n2 == Real(2);
    // As superquadric_contact: the bounding spheres (an ellipsoid's bounding radius is exactly its
    // largest semi-axis); other shapes solve here, and so do coincident centres (a deep contact
    // with no midway point), which finish() finds from the frame.
    if (!ellipsoids) {
      out = back(o, pd, superquadric_contact(sa, Vec3<Real>{}, pd.qa, sb, pd.rel, pd.qb, opt, warm_start(pd.s)), st);
      return true;
    }
    const Vec3<Real> d = pd.rel - Vec3<Real>{};
    const Real ra = tmax(tmax(sa.a, sa.b), sa.c), rb = tmax(tmax(sb.a, sb.b), sb.c);
    if (norm2(d) >= (ra + rb) * (ra + rb)) { out = back(o, pd, SqContactResult<Real>{}, st); return true; }
    const int lane = b.n++;
    b.z.set_world(lane, sa, sb, pd.qa, pd.qb, d, warm_start(pd.s).lambda);
    b.pd[lane] = pd;
    return false;
  }
  template <int W>
  KOKKOS_INLINE_FUNCTION void solve(Batch<W>& b) const {
    b.z.pad(b.n);
#if defined(__CUDA_ARCH__) || defined(__HIP_DEVICE_COMPILE__)
    detail::ellipsoid_lanes(b.z, opt);
#else
    detail::ellipsoid_lanes_host(b.z, opt);
#endif
  }
  template <int W>
  KOKKOS_INLINE_FUNCTION PairForce<Real> finish(const Batch<W>& b, int lane, ContactStats<Real>& st) const {
    const Pending& pd = b.pd[lane];
    if (!(norm2(b.z.centre_b(lane)) > Real(0))) {  // coincident centres: superquadric_contact's deep contact
      const SuperquadricShape<Real> sa = b.z.shape_a(lane), sb = b.z.shape_b(lane);
      return back(row(pd.i), pd, superquadric_contact(sa, Vec3<Real>{}, pd.qa, sb, pd.rel, pd.qb, opt, warm_start(pd.s)), st);
    }
    SqContactResult<Real> c;
    detail::finish_ellipsoid_lane(b.z, lane, opt, c);
    return back(row(pd.i), pd, c, st);
  }

  // The separation cache: a pair found apart keeps a lower bound on its gap, reduced each step by
  // how far the surfaces may have approached (the header); true while it is still positive.
  KOKKOS_FORCEINLINE_FUNCTION bool still_apart(const OwnerData<Real>& o, int j, int k, const SpeciesParams<Real>& si,
                                               const SpeciesParams<Real>& sj) const {
    const Real g = gap(k, 0);
    if (!(g > Real(0))) return false;
    const Vec3<Real> dv = o.v - load3<Real>(sphere.v, j);
    const Real turn_i = si.turn_reach * norm(o.w);
    const Real turn_j = sj.turn_reach * norm(load3<Real>(sphere.omega, j));
    const Real left = g - Real(1.01) * sphere.dt * (norm(dv) + turn_i + turn_j);
    gap(k, 0) = gap_bound_store(left);
    return left > Real(0);
  }

  // The warm start in slot s (none without a slot), and the solve's for the next step.
  KOKKOS_INLINE_FUNCTION SqWarmStart<Real> warm_start(int s) const {
    SqWarmStart<Real> w;
    if (s < 0) return w;
    if (compact) {
      w.lambda = pool(s, 3);
      return w;
    }
    w.point_a = Vec3<Real>{pool(s, 3), pool(s, 4), pool(s, 5)};
    w.point_b = Vec3<Real>{pool(s, 6), pool(s, 7), pool(s, 8)};
    w.lambda = pool(s, 9);
    return w;
  }
  KOKKOS_INLINE_FUNCTION void store_warm_start(int s, const SqWarmStart<Real>& w) const {
    if (compact) {
      pool(s, 3) = w.lambda;
      return;
    }
    pool(s, 3) = w.point_a.x; pool(s, 4) = w.point_a.y; pool(s, 5) = w.point_a.z;
    pool(s, 6) = w.point_b.x; pool(s, 7) = w.point_b.y; pool(s, 8) = w.point_b.z;
    pool(s, 9) = w.lambda;
  }

  // The solve of a touching pair, in A's body frame, for carry().
  KOKKOS_INLINE_FUNCTION void keep_solve(int s, const Quat<Real>& qa, const Quat<Real>& qb, const Vec3<Real>& rel,
                                         const SqContactResult<Real>& c) const {
    using S = SqReuseSlots;
    const Vec3<Real> r0 = rotate_inv(qa, rel), n0 = rotate_inv(qa, c.normal), m0 = rotate_inv(qa, c.point);
    const Quat<Real> q0 = conj(qa) * qb;
    for (int d = 0; d < 3; ++d) { pool(s, S::r0 + d) = r0[d]; pool(s, S::n0 + d) = n0[d]; pool(s, S::m0 + d) = m0[d]; }
    pool(s, S::q0) = q0.w; pool(s, S::q0 + 1) = q0.x; pool(s, S::q0 + 2) = q0.y; pool(s, S::q0 + 3) = q0.z;
    pool(s, S::d0) = c.overlap;
    pool(s, S::radius_a) = c.radius_a;
    pool(s, S::radius_b) = c.radius_b;
    pool(s, S::steps) = Real(1);
  }

  // The last solve carried to this step (the header's first-order update), or false when the
  // pair must solve: no kept solve, moved too far, carried too long, or the overlap opens.
  KOKKOS_INLINE_FUNCTION bool carry(int s, const Quat<Real>& qa, const Quat<Real>& qb, const Vec3<Real>& rel, Real reach_b, Real smaller,
                                    SqContactResult<Real>& c) const {
    using S = SqReuseSlots;
    const Real steps = pool(s, S::steps);
    if (!(steps > Real(0)) || steps > Real(opt.reuse_max_steps)) return false;
    const Vec3<Real> r0{pool(s, S::r0), pool(s, S::r0 + 1), pool(s, S::r0 + 2)};
    const Vec3<Real> dr = rotate_inv(qa, rel) - r0;
    const Quat<Real> q0{pool(s, S::q0), pool(s, S::q0 + 1), pool(s, S::q0 + 2), pool(s, S::q0 + 3)};
    const Quat<Real> dq = (conj(qa) * qb) * conj(q0);
    const Vec3<Real> phi = (dq.w < Real(0) ? Real(-2) : Real(2)) * dq.vec();
    if (norm(dr) + norm(phi) * reach_b > opt.reuse_bound * smaller) return false;
    const Vec3<Real> n0{pool(s, S::n0), pool(s, S::n0 + 1), pool(s, S::n0 + 2)};
    const Vec3<Real> m0{pool(s, S::m0), pool(s, S::m0 + 1), pool(s, S::m0 + 2)};
    const Real d0 = pool(s, S::d0);
    const Vec3<Real> b0 = m0 + (Real(0.5) * d0) * n0 - r0;
    const Real d = d0 + dot(n0, dr) + dot(n0, cross(phi, b0));
    if (!(d > Real(0))) return false;
    c.contact = true;
    c.converged = true;
    c.overlap = d;
    c.normal = rotate(qa, n0);
    c.point = rotate(qa, m0 + Real(0.5) * dr);
    c.radius_a = pool(s, S::radius_a);
    c.radius_b = pool(s, S::radius_b);
    pool(s, S::steps) = steps + Real(1);
    return true;
  }
};

}  // namespace tumbler
