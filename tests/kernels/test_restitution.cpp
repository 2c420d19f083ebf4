// Restitution of the damped Hertz contact (kernels/physics/restitution.hpp).
//
// With γ_n = −2 sqrt(5/6) β sqrt(S_n m*) ∝ δ^{1/4}, the impact m* δ'' = −4/3 Y* sqrt(R*) δ^{3/2}
// − γ_n δ' scales (δ = L u, t = T s, K = 4/3 Y* sqrt(R*)/m*, T = K^{-2/5} v^{-1/5}, L = v T) to
//   u'' = −u^{3/2} − sqrt(5) |β| u^{1/4} u',  u(0) = 0, u'(0) = 1,
// so e is a function of β alone. Finding checked here: the LIGGGHTS mapping
// β = ln e / sqrt(ln² e + π²), derived for the linear spring–dashpot, gives exactly e for this
// Hertz form as well (to the 1e-6 accuracy of the ODE solutions) — the sqrt(5/6) factor is what
// makes it so. The undamped scaled contact duration is 2 (5/4)^{2/5} sqrt(π) Γ(7/5)/Γ(9/10)
// = 3.21807 = 2.868 (4/3)^{2/5} (2.868 is the usual 4-digit rounding).
//
// These are host functions in double (no kernel), so the tests are plain, not per backend.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "kernels/physics/restitution.hpp"

namespace tumbler {
namespace {

// Independent check: integrate the dimensional impact m* δ'' = −k_n δ − γ_n δ' with the docs/physics.md
// coefficients (not the scaled equation) by RK4 with 20000 steps per contact, for given
// material, size and speed; returns (−δ'(end)/v, duration).
struct Dimensional { double e, duration; };
Dimensional dimensional_impact(double restitution, double ystar, double rstar, double mstar, double v) {
  const double l = std::log(restitution);
  const double beta = l / std::sqrt(l * l + M_PI * M_PI);
  auto acc = [&](double d, double w) {
    if (d <= 0) return 0.0;
    const double s = std::sqrt(rstar * d);
    const double kn = 4.0 / 3.0 * ystar * s;
    const double gn = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * ystar * s * mstar);
    return (-kn * d - gn * w) / mstar;
  };
  const double tc_guess = 3.2181 * std::pow(mstar / (4.0 / 3.0 * ystar * std::sqrt(rstar)), 0.4) * std::pow(v, -0.2);
  const double h = tc_guess / 20000;
  double d = 0, w = v, t = 0;
  for (int k = 0; k < 1000000; ++k) {
    const double k1d = w, k1w = acc(d, w);
    const double k2d = w + 0.5 * h * k1w, k2w = acc(d + 0.5 * h * k1d, w + 0.5 * h * k1w);
    const double k3d = w + 0.5 * h * k2w, k3w = acc(d + 0.5 * h * k2d, w + 0.5 * h * k2w);
    const double k4d = w + h * k3w, k4w = acc(d + h * k3d, w + h * k3w);
    const double dn = d + h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double wn = w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
    if (dn <= 0 && k > 0) {
      const double f = d / (d - dn);
      return {-(w + f * (wn - w)) / v, t + f * h};
    }
    d = dn; w = wn; t += h;
  }
  return {0, t};
}

// hertz_restitution(beta_liggghts(e)) = e to 1e-5 for e in 0.1 .. 0.97. Tolerance: the RK4
// solution of the scaled equation is accurate to ~1e-6 (the u^{1/4} term is not smooth at
// u = 0, which limits RK4's order near the ends of the contact); the observed deviations are
// ≤ 1e-6, so 1e-5 distinguishes "exact" from the few-percent errors a wrong damping form gives.
TEST(Restitution, LiggghtsMappingIsExactForHertz) {
  for (double e : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.97}) {
    const double got = hertz_restitution(beta_liggghts(e));
    std::printf("[measured] e=%.2f beta_liggghts=%.9f hertz_restitution=%.9f (diff %.2e)\n", e, beta_liggghts(e), got, got - e);
    EXPECT_NEAR(got, e, 1e-5) << "e = " << e;
  }
}

// The same with the dimensional equation, for two very different materials, sizes and speeds:
// e does not depend on them (the scaling argument above), and equals the input e.
// Tolerance 1e-5 as above (20000 RK4 steps per contact).
TEST(Restitution, DimensionalImpactIndependentOfSpeedAndStiffness) {
  for (double e : {0.1, 0.5, 0.9}) {
    const Dimensional a = dimensional_impact(e, 5.333e6, 5e-4, 5.236e-6, 0.5);    // soft mm glass pair
    const Dimensional b = dimensional_impact(e, 1.2e11, 2.4e-3, 3.0e-4, 7.0);     // steel-like, fast
    std::printf("[measured] dimensional e=%.1f: %.8f (soft, 0.5 m/s), %.8f (stiff, 7 m/s)\n", e, a.e, b.e);
    EXPECT_NEAR(a.e, e, 1e-5);
    EXPECT_NEAR(b.e, e, 1e-5);
  }
}

// beta_exact inverts hertz_restitution (bisection to 1e-12 on a deterministic function:
// 1e-9 covers de/dβ · 1e-12 with room), is 0 for e = 1, and — because the LIGGGHTS form is exact —
// agrees with beta_liggghts to 1e-4 (the e-tolerance above divided by |de/dβ| ≳ 0.3).
TEST(Restitution, BetaExactInvertsHertzRestitution) {
  EXPECT_EQ(beta_exact(1.0), 0.0);
  double prev = 0;
  for (double e : {0.97, 0.9, 0.5, 0.1}) {
    const double b = beta_exact(e);
    std::printf("[measured] e=%.2f beta_exact=%.9f beta_liggghts=%.9f\n", e, b, beta_liggghts(e));
    EXPECT_NEAR(hertz_restitution(b), e, 1e-9) << "e = " << e;
    EXPECT_NEAR(b, beta_liggghts(e), 1e-4) << "e = " << e;
    EXPECT_LT(b, prev) << "β must decrease as e decreases";
    prev = b;
  }
}

// Undamped scaled contact duration: 2 (5/4)^{2/5} ∫0^1 dx / sqrt(1 − x^{5/2})
// = 2 (5/4)^{2/5} sqrt(π) Γ(7/5) / Γ(9/10) = 3.218065... (closed form, to 1e-6: RK4 with
// interpolated exit), and the quoted constant 3.2181 = 2.868 (4/3)^{2/5} to its 4–5 digits.
TEST(Restitution, UndampedContactDurationScaled) {
  const double closed = 2 * std::pow(1.25, 0.4) * std::sqrt(M_PI) * std::tgamma(1.4) / std::tgamma(0.9);
  const double got = hertz_contact_duration_scaled(0.0);
  std::printf("[measured] scaled undamped contact duration %.7f, closed form %.7f, 2.868*(4/3)^0.4 = %.5f\n", got, closed,
              2.868 * std::pow(4.0 / 3.0, 0.4));
  EXPECT_NEAR(got, closed, 1e-6);
  EXPECT_NEAR(got, 3.2181, 1e-4);
  EXPECT_NEAR(2.868 * std::pow(4.0 / 3.0, 0.4), 3.2181, 5e-4);
  EXPECT_NEAR(hertz_restitution(0.0), 1.0, 1e-6);
  // Damping lengthens the contact (e = 0.5 → 3.5185 in scaled time).
  EXPECT_GT(hertz_contact_duration_scaled(beta_liggghts(0.5)), got);
  // The dimensional solver reproduces t_c = 3.2181 (m*/(4/3 Y* sqrt R*))^{2/5} v^{-1/5}.
  const Dimensional d = dimensional_impact(1.0, 5.333e6, 5e-4, 5.236e-6, 0.5);
  const double tc = closed * std::pow(5.236e-6 / (4.0 / 3.0 * 5.333e6 * std::sqrt(5e-4)), 0.4) * std::pow(0.5, -0.2);
  EXPECT_NEAR(d.duration, tc, 1e-5 * tc);
  EXPECT_NEAR(d.e, 1.0, 1e-8);
}

}  // namespace
}  // namespace tumbler
