// Oblique impact of a sphere on a flat wall with friction, at constant speed and varying angle
// (Chung & Ooi 2011, Granular Matter 13:643, test 4; the tangential-velocity sweeps of tests
// 5–6 probe the same two regimes). No gravity, no initial spin.
//
// Theory. Floor z = 0 with normal +z; the sphere (radius R, mass m, I = 2/5 m R²) arrives with
// v = (v_t, 0, −v_n), v_t = V sin θ, v_n = V cos θ, θ from the normal. The wall's tangential
// impulse P_t acts at the contact point r = (0, 0, −R) against the slip, so
//   Δv_t = −P_t/m,  Δω_y = R P_t / I = (5/2) P_t/(m R),
// the slip velocity v_t − R ω_y falls by (7/2) P_t/m, and the normal impulse is m (1 + e) v_n.
//  * Gross sliding throughout, when the slip cannot be stopped by the largest impulse μ P_n:
//    tan θ > (7/2) μ (1 + e). Then P_t = μ m (1 + e) v_n and
//      v_t' = v_t − μ (1 + e) v_n,   ω_y' = +(5/2) μ (1 + e) v_n / R   (positive: topspin).
//  * Below it the contact sticks. A rigid sphere would leave rolling (v_t' = R ω_y' = 5/7 v_t);
//    with Mindlin's tangential compliance the tangential spring recoils before separation and the
//    contact-point velocity can reverse (Maw, Barber & Fawcett 1976), so the rigid values are
//    not the answer. What holds regardless: the impulse is bounded by Coulomb,
//    0 < v_t − v_t' ≤ μ (1 + e) v_n (so |v_t'| < |v_t|), and angular momentum about the contact
//    point ties spin to the tangential impulse, R Δω_y = (5/2)(v_t − v_t'); the slip ratio
//    β_t = −(v_t' − R ω_y')/v_t (Chung & Ooi's tangential coefficient) lies in (−1, 1]
//    (no tangential energy gain), and above the rigid-sliding line β_t ≥ (7/2) μ (1+e)/tan θ − 1
//    (equivalently v_t − v_t' ≤ μ J v_n below).
//  * Friction acts with |F_n|: where the damped normal force turns tensile (the end of a damped
//    contact, the dashpot pulling) friction still acts, so the sliding impulse is μ m v_n J with
//    J = ∫|F_n| dt/(m v_n) > 1 + e, a function of β alone (scaled ODE below): J = 1.6006 for
//    e = 0.5 (6.7% above 1 + e), 1.9041 for e = 0.9 (0.2% above). The rigid-body formula with
//    (1 + e) is therefore checked at e = 0.9, the J form at both.
//  * No-slip limit (μ → ∞), the Mindlin regime proper: the tangential spring obeys, in the
//    scaled variables of kernels/physics/restitution.hpp (ξ = L χ, χ'(0) = tan θ),
//      χ'' = −(21/4) κ sqrt(u) χ − 7 sqrt(5κ/4) |β| u^{1/4} χ',  κ = 4 G*/Y* (6/7 for ν = 0.25),
//    (k_t/m_t = (7/2)·8G* sqrt(R δ)/m, γ_t/m_t likewise), linear in χ, so
//    β_t = −χ'(end)/χ'(0) is a number for given ν and e: −1.0000 (e = 1: zero net tangential
//    impulse, the spring returns all it took), −0.7146 (e = 0.9), −0.1087 (e = 0.5).
#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>
#include <cstdio>
#include <string>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

template <class C>
class ObliqueImpact : public ::testing::Test {};
TYPED_TEST_SUITE(ObliqueImpact, test::AllConfigs);

// Stiff material (Y = 1 GPa) so the overlap stays below 0.8% of R: the lever arm of the wall
// force is R − δ/2 (contact point in the middle of the overlap), and the spin equations above
// use R; the difference is ≲ 0.5% here (measured R Δω/(5/2 Δv_t) = 0.995–0.999).
// dt = 0.2 µs resolves the contact (≈ 45–70 µs) with 220–350 steps.
constexpr double kYoungs = 1e9, kNu = 0.25, kRadius = 1e-3, kSpeed = 0.5, kDt = 2e-7;

// After the impact (vn > 0: leaving), and the normal impulse per unit mass the engine applied in
// magnitude, Σ|Δv_z| over the contact's steps (no gravity: every change of v_z is the wall's
// normal force), i.e. ∫|F_n| dt / m.
struct Rebound { double vt, vn, wy, normal_impulse_abs; };

template <class Real, class Exec>
Rebound oblique(double theta_deg, double e, double mu) {
  Scene s = test::basic_scene(kYoungs, e, mu, kDt);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("s", kRadius));
  s.planes.push_back(test::floor_plane());
  Simulation<Real, Exec> sim(s);
  const double th = theta_deg * M_PI / 180, vt = kSpeed * std::sin(th), vn = kSpeed * std::cos(th);
  sim.add_particle(0, {0, 0, kRadius + 2 * vn * kDt}, {vt, 0, -vn});
  sim.setup();
  auto get = [&](const auto& view, int d) {
    typename std::decay_t<decltype(view)>::non_const_value_type val;  // positions are double at either precision
    Kokkos::deep_copy(val, Kokkos::subview(view, 0, d));
    return double(val);
  };
  bool touched = false;
  double vz = -vn, impulse = 0;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    const double vz_new = get(sim.particles().v, 2);
    impulse += std::fabs(vz_new - vz);
    vz = vz_new;
    const bool in_contact = get(sim.particles().x, 2) < kRadius;
    if (in_contact) touched = true;
    if (touched && !in_contact) break;
  }
  sim.step();  // the kick after the last contact force
  impulse += std::fabs(get(sim.particles().v, 2) - vz);
  EXPECT_TRUE(touched);
  return {get(sim.particles().v, 0), get(sim.particles().v, 2), get(sim.particles().omega, 1), impulse};
}

double beta_of(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + M_PI * M_PI);
}

// RK4 on the scaled normal equation u'' = −f, f = u^{3/2} + sqrt(5)|β| u^{1/4} u' (∫ f ds = 1 + e),
// accumulating J = ∫|f| ds, and on the no-slip tangential equation above (χ'(0) = 1), returning
// −χ'(end). h = 1e-4 in scaled time (~32,000 steps; relative accuracy ~1e-6).
struct ScaledImpact { double J, beta_t_noslip; };
ScaledImpact scaled_impact(double beta, double kappa) {
  const double c = std::sqrt(5.0) * std::fabs(beta);
  const double a = 21.0 / 4.0 * kappa, b = 7.0 * std::sqrt(1.25 * kappa) * std::fabs(beta);
  auto rhs = [&](const double* y, double* d) {
    const double up = y[0] > 0 ? y[0] : 0, q = std::sqrt(std::sqrt(up));
    d[0] = y[1];
    d[1] = -(up * std::sqrt(up) + c * q * y[1]);
    d[2] = y[3];
    d[3] = -a * std::sqrt(up) * y[2] - b * q * y[3];
  };
  double y[4] = {0, 1, 0, 1}, J = 0;
  const double h = 1e-4;
  for (int k = 0; k < 10000000; ++k) {
    double k1[4], k2[4], k3[4], k4[4], t[4];
    rhs(y, k1);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + 0.5 * h * k1[i];
    rhs(t, k2);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + 0.5 * h * k2[i];
    rhs(t, k3);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + h * k3[i];
    rhs(t, k4);
    double yn[4];
    for (int i = 0; i < 4; ++i) yn[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if (yn[0] <= 0 && k > 0) {
      const double f = y[0] / (y[0] - yn[0]);
      J += f * h / 6 * (std::fabs(k1[1]) + 2 * std::fabs(k2[1]) + 2 * std::fabs(k3[1]) + std::fabs(k4[1]));
      return {J, -(y[3] + f * (yn[3] - y[3]))};
    }
    J += h / 6 * (std::fabs(k1[1]) + 2 * std::fabs(k2[1]) + 2 * std::fabs(k3[1]) + std::fabs(k4[1]));
    for (int i = 0; i < 4; ++i) y[i] = yn[i];
  }
  return {J, 0};
}

double kappa() { return 4 * effective_shear(kYoungs, kNu, kYoungs, kNu) / effective_youngs(kYoungs, kNu, kYoungs, kNu); }

template <class Real, class Exec>
std::string cfg() { return std::string(test::backend_name<Exec>()) + "_" + test::real_name<Real>(); }

// The scaled-ODE constants quoted above (host, independent of the engine).
TEST(ObliqueImpactTheory, ScaledConstants) {
  EXPECT_NEAR(kappa(), 6.0 / 7.0, 1e-12);
  const ScaledImpact a = scaled_impact(beta_of(0.5), kappa()), b = scaled_impact(beta_of(0.9), kappa());
  const ScaledImpact c = scaled_impact(0.0, kappa());
  std::printf("[measured] theory: J(e=0.5) %.6f, J(e=0.9) %.6f, J(e=1) %.6f; no-slip beta_t: %.5f (e=1), %.5f (e=0.9), %.5f (e=0.5)\n",
              a.J, b.J, c.J, c.beta_t_noslip, b.beta_t_noslip, a.beta_t_noslip);
  EXPECT_NEAR(c.J, 2.0, 1e-6);  // undamped: all of the normal impulse is compressive
  EXPECT_GT(a.J, 1.5);
  EXPECT_NEAR(a.J, 1.6006, 1e-3);
  EXPECT_NEAR(b.J, 1.9041, 1e-3);
  EXPECT_NEAR(c.beta_t_noslip, -1.0, 1e-4);
}

// Gross sliding (tan θ ≥ 1.2 × the sliding threshold (7/2) μ J), checked against references
// that do not come from this file's ODE solver:
//  * e = 1, the closed form of the sliding regime (Maw, Barber & Fawcett 1976; Thornton et al.
//    2013): an undamped Hertz force is never tensile, so the normal impulse is exactly 2 m v_n and
//    v_t' = v_t − 2 μ v_n, R ω_y' = 5 μ v_n, v_n' = v_n.
//  * every e, Coulomb's law on the engine's own normal force: while the contact slides every
//    step's tangential impulse is μ times that step's |normal impulse|, so
//    v_t − v_t' = μ Σ|Δv_n| (measured from the trajectory, no theory involved).
//  * every e, the measured J = Σ|Δv_n| / v_n against the scaled ODE (1.6006 at e = 0.5, 1.9041 at
//    e = 0.9, 2 at e = 1), and at e = 0.9 the rigid-body (1 + e) form, which J exceeds by 0.22%.
// Tolerances, from the errors measured on Serial and OpenMP, float and double:
//  * v_t − v_t' within 2e-4 of μ Σ|Δv_n|: measured ≤ 2.3e-5 (float; 1.2e-5 in double), the
//    rounding of ~300 per-step velocity updates; 9x.
//  * v_t − v_t' within 5e-4 of the e = 1 closed form, and v_n'/v_n within 5e-4 of 1 there:
//    measured ≤ 1.0e-4 and 1.3e-4 (float; 1e-7 in double), 4–5x.
//  * J within 1e-3 of the ODE: measured ≤ 3.4e-4 (float, θ = 85°; 1.2e-4 in double), 3x.
//  * spin R ω_y' within 1% of (5/2)(v_t − v_t'): the engine's lever arm is R − δ/2 (contact point
//    in the middle of the overlap), so the spin falls short by about 1.15 δ_max/R, measured
//    0.10–0.34% at these angles (δ_max/R = 0.1–0.3%); 3x the largest.
//  * rebound ratio v_n'/v_n within 0.5% of e: measured ≤ 0.14% (float, e = 0.5; the damping's
//    first-order time discretisation at 220–350 steps per contact, see test_sphere_impact.cpp).
//  * the rigid-body (1 + e) form at e = 0.9: within 0.5%, the 0.22% model difference above
//    (measured 0.217–0.235%) plus twice the float spread.
TYPED_TEST(ObliqueImpact, GrossSlidingFollowsCoulombImpulse) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double mu = 0.3;
  for (double e : {0.5, 0.9, 1.0}) {
    const double J = scaled_impact(e < 1 ? beta_of(e) : 0.0, kappa()).J;
    const double tan_slide = 3.5 * mu * J;  // 1.68 (θ = 59.2°) at e = 0.5, 2.00 (63.4°) at e = 0.9, 2.1 at e = 1
    for (double theta : {72.5, 77.5, 85.0}) {
      const double th = theta * M_PI / 180, vt = kSpeed * std::sin(th), vn = kSpeed * std::cos(th);
      ASSERT_GT(std::tan(th), 1.2 * tan_slide);
      const Rebound r = oblique<R, E>(theta, e, mu);
      const double dvt = vt - r.vt, coulomb = mu * r.normal_impulse_abs, J_measured = r.normal_impulse_abs / vn;
      std::printf("[measured] %s sliding e=%.1f theta=%.1f: e_n %.5f, J %.5f (ODE %.5f, %+.3f%%), v_t - v_t' %.6f "
                  "(mu sum|dv_n|: %.6f, %+.4f%%; closed form mu (1+e) v_n: %.6f, %+.4f%%), R w' / (2.5 (v_t - v_t')) %.5f\n",
                  cfg<R, E>().c_str(), e, theta, r.vn / vn, J_measured, J, 100 * (J_measured / J - 1), dvt, coulomb,
                  100 * (dvt / coulomb - 1), mu * (1 + e) * vn, 100 * (dvt / (mu * (1 + e) * vn) - 1),
                  kRadius * r.wy / (2.5 * dvt));
      EXPECT_NEAR(r.vn / vn, e, (e == 1.0 ? 5e-4 : 5e-3) * e) << "theta " << theta;
      EXPECT_NEAR(dvt, coulomb, 2e-4 * coulomb) << "Coulomb impulse, theta " << theta << " e " << e;
      EXPECT_NEAR(J_measured, J, 1e-3 * J) << "normal impulse, theta " << theta << " e " << e;
      EXPECT_NEAR(kRadius * r.wy, 2.5 * dvt, 0.01 * 2.5 * dvt) << "spin, theta " << theta << " e " << e;
      if (e == 1.0) {
        EXPECT_NEAR(dvt, 2 * mu * vn, 5e-4 * 2 * mu * vn) << "closed form, theta " << theta;
        EXPECT_NEAR(kRadius * r.wy, 5 * mu * vn, 0.01 * 5 * mu * vn) << "closed form, theta " << theta;
      }
      if (e == 0.9) {
        EXPECT_NEAR(dvt, mu * (1 + e) * vn, 5e-3 * mu * (1 + e) * vn) << "rigid-body form, theta " << theta;
      }
    }
  }
}

// Sticking (tan θ ≤ 0.8 × the threshold): the bounds that hold with tangential compliance.
// Coulomb: 0 < v_t − v_t' < μ J v_n (so |v_t'| < |v_t|); angular momentum about the contact
// point: R Δω_y = (5/2)(v_t − v_t') within 1% (lever arm R − δ/2: measured 0.995–0.997);
// no tangential energy gain: −1 ≤ β_t ≤ 1, i.e. rolling ratio ρ = R ω_y'/v_t' in [0, 10/3]
// (ρ = 1 is the rigid sphere's rolling exit; the compliant recoil moves it either side).
TYPED_TEST(ObliqueImpact, StickingRegimeBounds) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double mu = 0.3, e = 0.5;
  const double J = scaled_impact(beta_of(e), kappa()).J;
  for (double theta : {5.0, 15.0, 30.0, 45.0}) {
    const double th = theta * M_PI / 180, vt = kSpeed * std::sin(th), vn = kSpeed * std::cos(th);
    ASSERT_LT(std::tan(th), 0.8 * 3.5 * mu * J);
    const Rebound r = oblique<R, E>(theta, e, mu);
    const double dvt = vt - r.vt;
    const double beta_t = -(r.vt - kRadius * r.wy) / vt, rho = kRadius * r.wy / r.vt;
    std::printf("[measured] %s sticking theta=%.1f: v_t'/v_t %.5f (rigid roll 5/7 = 0.71429), impulse/(mu J v_n) %.4f, "
                "R dw/(2.5 dv_t) %.5f, beta_t %+.4f, rolling ratio R w'/v_t' %.4f\n",
                cfg<R, E>().c_str(), theta, r.vt / vt, dvt / (mu * J * vn), kRadius * r.wy / (2.5 * dvt), beta_t, rho);
    EXPECT_GT(dvt, 0) << "theta " << theta;
    EXPECT_LT(dvt, mu * J * vn) << "theta " << theta;
    EXPECT_LT(std::fabs(r.vt), std::fabs(vt)) << "theta " << theta;
    EXPECT_NEAR(kRadius * r.wy, 2.5 * dvt, 0.01 * 2.5 * dvt) << "theta " << theta;
    EXPECT_GE(beta_t, -1.0) << "theta " << theta;
    EXPECT_LE(beta_t, 1.0) << "theta " << theta;
    EXPECT_GE(rho, 0.0) << "theta " << theta;
    EXPECT_LE(rho, 10.0 / 3.0) << "theta " << theta;
  }
}

// The Mindlin no-slip regime proper: with μ = 1e6 the contact never slides, and the contact
// point's tangential restitution β_t must match the no-slip compliance ODE above, for e = 1, 0.9
// and 0.5 (absolute, in units of the incident slip velocity). Measured deviations in double
// 0.0134, 0.0048, 0.0009, independent of dt (same at dt/4) and shrinking as δ_max/R (0.0134,
// 0.0052, 0.0018 at Y = 1e9, 1e10, 1e11 Pa): it is the lever arm R − δ/2 of the engine's contact
// point, which the ODE (arm R) leaves out; in float 0.0008, 0.0046, 0.0008. e = 1 is the most
// sensitive case (its zero net impulse is a cancellation of two large half-contact impulses, and
// float and double differ there by 0.014). Tolerances 0.025 at e = 1 (1.9x the double value),
// 0.01 at e = 0.9 and 0.003 at e = 0.5 (about 2x and 3x).
TYPED_TEST(ObliqueImpact, NoSlipLimitMatchesMindlinCompliance) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double theta = 10, th = theta * M_PI / 180, vt = kSpeed * std::sin(th);
  for (double e : {1.0, 0.9, 0.5}) {
    const double predicted = scaled_impact(e < 1 ? beta_of(e) : 0.0, kappa()).beta_t_noslip;
    const Rebound r = oblique<R, E>(theta, e, 1e6);
    const double beta_t = -(r.vt - kRadius * r.wy) / vt;
    std::printf("[measured] %s no-slip e=%.1f theta=%.0f: beta_t %+.5f (Mindlin ODE %+.5f, diff %+.4f)\n", cfg<R, E>().c_str(), e,
                theta, beta_t, predicted, beta_t - predicted);
    EXPECT_NEAR(beta_t, predicted, e == 1.0 ? 0.025 : e > 0.7 ? 0.01 : 3e-3) << "e = " << e;
  }
}

}  // namespace
}  // namespace tumbler
