// Superquadric volume and inertia (shapes/superquadric_mass.hpp) against the ellipsoid and box
// limits, Jaklic et al.'s volume formula, and an independent quadrature.
#include <gtest/gtest.h>

#include <cmath>

#include "shapes/superquadric_mass.hpp"

namespace tumbler {
namespace {

TEST(SuperquadricMass, EllipsoidLimit) {
  // n1 = n2 = 2: V = 4/3 pi abc, I_xx = m (b^2 + c^2)/5. The closed form is exact, so the only
  // error is lgamma's rounding (~1e-15).
  const double a = 3, b = 1.5, c = 0.7;
  const SuperquadricMass m = superquadric_mass(SuperquadricShape<double>{a, b, c, 2, 2});
  const double v = 4.0 / 3.0 * M_PI * a * b * c;
  EXPECT_NEAR(m.volume, v, 1e-13 * v);
  EXPECT_NEAR(m.inertia[0], v * (b * b + c * c) / 5, 1e-13 * v * a * a);
  EXPECT_NEAR(m.inertia[1], v * (a * a + c * c) / 5, 1e-13 * v * a * a);
  EXPECT_NEAR(m.inertia[2], v * (a * a + b * b) / 5, 1e-13 * v * a * a);
}

TEST(SuperquadricMass, BoxLimit) {
  // n -> infinity: the box [-a,a]x[-b,b]x[-c,c], V = 8abc, I_xx = m (b^2 + c^2)/3. The missing
  // volume at the rounded edges is O(1/n) (for n = 2000: ~1e-3 relative), so the tolerance is 3/n.
  const double a = 2, b = 1, c = 0.5, n = 2000;
  const SuperquadricMass m = superquadric_mass(SuperquadricShape<double>{a, b, c, n, n});
  const double v = 8 * a * b * c;
  EXPECT_NEAR(m.volume, v, 3 / n * v);
  EXPECT_LT(m.volume, v);
  EXPECT_NEAR(m.inertia[0], v * (b * b + c * c) / 3, 3 / n * v * (b * b + c * c) / 3);
  EXPECT_NEAR(m.inertia[2], v * (a * a + b * b) / 3, 3 / n * v * (a * a + b * b) / 3);
  // Cylinder limit: n2 = 2 (round cross-section), n1 -> infinity (flat ends): V = 2 pi a^2 c,
  // I_zz = m a^2 / 2, I_xx = m (a^2/4 + c^2/3).
  const SuperquadricMass cy = superquadric_mass(SuperquadricShape<double>{a, a, c, n, 2});
  const double vc = 2 * M_PI * a * a * c;
  EXPECT_NEAR(cy.volume, vc, 3 / n * vc);
  EXPECT_NEAR(cy.inertia[2], vc * a * a / 2, 3 / n * vc * a * a);
  EXPECT_NEAR(cy.inertia[0], vc * (a * a / 4 + c * c / 3), 3 / n * vc * a * a);
}

TEST(SuperquadricMass, VolumeMatchesJaklic) {
  // Jaklic, Leonardis & Solina (2000), eq. 2.58: V = 2abc e1 e2 B(e1/2 + 1, e1) B(e2/2, e2/2),
  // e1 = 2/n1, e2 = 2/n2; an independent derivation, so agreement to rounding (1e-12).
  for (double n1 : {2.0, 2.7, 4.0, 8.0, 10.0})
    for (double n2 : {2.0, 3.3, 6.0, 10.0}) {
      const double a = 1.3, b = 0.9, c = 0.4, e1 = 2 / n1, e2 = 2 / n2;
      const double v = 2 * a * b * c * e1 * e2 * detail::beta_fn(e1 / 2 + 1, e1) * detail::beta_fn(e2 / 2, e2 / 2);
      EXPECT_NEAR(superquadric_volume(SuperquadricShape<double>{a, b, c, n1, n2}), v, 1e-12 * v) << n1 << " " << n2;
    }
}

// Independent quadrature: midpoint rule over (x, y) in the positive quadrant with the z extent
// z_max = c (1 - g)^(1/n1), g = (|x/a|^n2 + |y/b|^n2)^(n1/n2), integrated analytically in z:
// V = 8 int z_max, int x^2 = 8 int x^2 z_max, int z^2 = 8 int z_max^3 / 3.
SuperquadricMass quadrature(const SuperquadricShape<double>& s, int n) {
  double v = 0, mx = 0, my = 0, mz = 0;
  const double hx = s.a / n, hy = s.b / n;
  for (int i = 0; i < n; ++i) {
    const double x = (i + 0.5) * hx, px = std::pow(x / s.a, s.n2);
    for (int j = 0; j < n; ++j) {
      const double y = (j + 0.5) * hy, t = px + std::pow(y / s.b, s.n2);
      if (t >= 1) break;
      const double zm = s.c * std::pow(1 - std::pow(t, s.n1 / s.n2), 1 / s.n1);
      v += zm, mx += x * x * zm, my += y * y * zm, mz += zm * zm * zm / 3;
    }
  }
  const double w = 8 * hx * hy;
  SuperquadricMass m{};
  m.volume = w * v;
  m.second_moment[0] = w * mx, m.second_moment[1] = w * my, m.second_moment[2] = w * mz;
  m.inertia[0] = m.second_moment[1] + m.second_moment[2];
  m.inertia[1] = m.second_moment[0] + m.second_moment[2];
  m.inertia[2] = m.second_moment[0] + m.second_moment[1];
  return m;
}

TEST(SuperquadricMass, MatchesQuadrature) {
  // 1500^2 midpoints: the integrand has a (1 - g)^(1/n1) edge singularity, which limits the
  // midpoint rule to ~h^(1 + 1/n1) near the rim: measured errors < 1e-4; tolerance 3e-4.
  const double shapes[][5] = {{1, 0.6, 0.3, 3, 3}, {2, 1, 1, 8, 2.5}, {1, 1, 2, 2.5, 8}, {0.5, 1.5, 1, 10, 10}, {3, 6, 3, 2, 4}};
  for (const auto& p : shapes) {
    const SuperquadricShape<double> s{p[0], p[1], p[2], p[3], p[4]};
    const SuperquadricMass m = superquadric_mass(s), q = quadrature(s, 1500);
    EXPECT_NEAR(m.volume, q.volume, 3e-4 * m.volume);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(m.inertia[k], q.inertia[k], 3e-4 * m.inertia[k]) << k;
  }
}

}  // namespace
}  // namespace tumbler
