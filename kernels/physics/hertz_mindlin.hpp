// Hertz–Mindlin contact with tangential history, the LIGGGHTS form (docs/physics.md):
//   k_n = 4/3 Y* sqrt(R* δ), γ_n = −2 sqrt(5/6) β sqrt(S_n m*), S_n = 2 Y* sqrt(R* δ)
//   k_t = 8 G* sqrt(R* δ),   γ_t = −2 sqrt(5/6) β sqrt(S_t m*), S_t = k_t
//   F_n = (k_n δ − γ_n v_n) n,  F_t = −k_t ξ − γ_t v_t, |F_t| ≤ μ|F_n| by truncating ξ.
// Stateless: plain values in, force and updated spring out. Sign conventions: n is the unit
// normal pointing from the partner to this body, v_rel = v_this − v_partner at the contact
// point, the returned force acts on this body.
#pragma once

#include "core/vec3.hpp"
#include "kernels/physics/contact_params.hpp"

namespace tumbler {

template <class Real>
struct HertzForce {
  Vec3<Real> force;      // on this body (normal + tangential)
  Real normal_force;     // signed magnitude of the normal part (>0 repulsive)
};

// xi: tangential spring (history), updated in place: first projected onto the current tangent
// plane keeping its length (contact frames rotate), then incremented by v_t dt, truncated at
// Coulomb's limit.
template <class Real>
KOKKOS_INLINE_FUNCTION HertzForce<Real> hertz_mindlin(const PairParams<Real>& p, Real overlap, Real r_eff,
                                                      Real m_eff, const Vec3<Real>& n, const Vec3<Real>& v_rel,
                                                      Vec3<Real>& xi, Real dt) {
  const Real sqrt_rd = kmath::sqrt(r_eff * overlap);
  const Real sn = Real(2) * p.youngs_star * sqrt_rd;
  const Real kn = Real(2) / Real(3) * sn;  // 4/3 Y* sqrt(R* δ)
  const Real kt = Real(8) * p.shear_star * sqrt_rd;
  const Real c56 = Real(-1.8257418583505538);  // −2 sqrt(5/6)
  const Real gn = c56 * p.beta * kmath::sqrt(sn * m_eff);
  const Real gt = c56 * p.beta * kmath::sqrt(kt * m_eff);

  const Real vn = dot(v_rel, n);
  const Vec3<Real> vt = v_rel - vn * n;
  const Real fn = kn * overlap - gn * vn;

  // Rotate the spring into the tangent plane, preserving its magnitude.
  const Real xi_len2 = norm2(xi);
  Vec3<Real> s = xi - dot(xi, n) * n;
  const Real s_len2 = norm2(s);
  if (s_len2 > Real(0) && xi_len2 > Real(0)) s *= kmath::sqrt(xi_len2 / s_len2);
  s += dt * vt;

  Vec3<Real> ft = Real(-1) * (kt * s + gt * vt);
  const Real ft_len = norm(ft);
  const Real limit = p.friction * tabs(fn);
  if (ft_len > limit) {
    // Sliding: cap the force, and set the spring so that its elastic force alone is the capped
    // force (−k_t ξ = F_t, as LIGGGHTS). Folding the damping in (ξ = −(F_t + γ_t v_t)/k_t) stores
    // a spring pointing against the slip whenever γ_t|v_t| > μ|F_n|; once k_t grows with δ the
    // next step's friction then pushes along the slip (tests/physics/test_oblique_impact.cpp).
    const Real scale = ft_len > Real(0) ? limit / ft_len : Real(0);
    ft *= scale;
    s = kt > Real(0) ? Real(-1) / kt * ft : Vec3<Real>{};
  }
  xi = s;
  return {fn * n + ft, fn};
}

// Rolling resistance, constant directional torque: T = −μ_r R* |F_n| ω_rel/|ω_rel| on this body.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> rolling_torque(Real mu_r, Real r_eff, Real normal_force, const Vec3<Real>& omega_rel) {
  const Real w = norm(omega_rel);
  if (w <= Real(1e-12) || mu_r <= Real(0)) return {};
  return (-mu_r * r_eff * tabs(normal_force) / w) * omega_rel;
}

// The same torque, no larger than the one that stops the relative rotation within one step,
// inertia |omega_rel| / dt (inertia: the effective moment of the pair about the rolling axis,
// 1/(1/I_i + 1/I_j), or the particle's against a wall). Near rest the constant torque would
// otherwise overshoot and reverse omega_rel every step: a body resting on a face chatters at
// mu_r R* |F_n| dt / I instead of stopping (a common remedy for the constant-torque model; the
// torque still does no work that could spin the body up).
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> rolling_torque(Real mu_r, Real r_eff, Real normal_force, const Vec3<Real>& omega_rel, Real inertia,
                                                 Real dt) {
  const Real w = norm(omega_rel);
  if (w <= Real(1e-12) || mu_r <= Real(0)) return {};
  Real m = mu_r * r_eff * tabs(normal_force);
  const Real stop = inertia * w / dt;
  if (m > stop) m = stop;
  return (-m / w) * omega_rel;
}

}  // namespace tumbler
