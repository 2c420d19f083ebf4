// Volume and principal moments of inertia of a superquadric (per unit density), closed form.
// Host only (set-up time): uses std::lgamma.
//
// Derivation (body frame, X = x/a, Y = y/b, Z = z/c; the body is
// (|X|^n2 + |Y|^n2)^(1/n2) <= rho(Z) = (1 - |Z|^n1)^(1/n1)):
//   J(p, q, r) = integral over the unit body of |X|^p |Y|^q |Z|^r
//             = K2(p, q) * (2/n1) B((r+1)/n1, (p+q+2)/n1 + 1),
//   K2(p, q)  = integral over the unit n2-disc of |X|^p |Y|^q
//             = (4/n2^2) G((p+1)/n2) G((q+1)/n2) / G((p+q+2)/n2 + 1)      (Dirichlet's integral),
// since the n2-disc of radius rho contributes rho^(p+q+2) K2(p, q) and u = |Z|^n1 turns the z
// integral into a Beta function. Then V = abc J(0,0,0), int x^2 = a^3 bc J(2,0,0), etc., and
// I_xx = int (y^2 + z^2). J(0,0,0) equals Jaklic et al.'s 2 e1 e2 B(e1/2 + 1, e1) B(e2/2, e2/2)
// with e1 = 2/n1, e2 = 2/n2 (checked in tests/shapes/test_superquadric_mass.cpp).
#pragma once

#include <cmath>

#include "shapes/superquadric.hpp"

namespace tumbler {

struct SuperquadricMass {
  double volume;         // [m^3]
  double second_moment[3];  // int x^2, int y^2, int z^2 over the body [m^5]
  double inertia[3];     // principal moments I_xx, I_yy, I_zz per unit density [m^5]; times rho for kg m^2
};

namespace detail {
inline double log_gamma(double x) { return std::lgamma(x); }
inline double beta_fn(double x, double y) { return std::exp(log_gamma(x) + log_gamma(y) - log_gamma(x + y)); }
// Integral over the unit superquadric (exponents n1, n2) of |X|^p |Y|^q |Z|^r.
inline double unit_superquadric_moment(double n1, double n2, double p, double q, double r) {
  const double k2 = 4.0 / (n2 * n2) *
                    std::exp(log_gamma((p + 1) / n2) + log_gamma((q + 1) / n2) - log_gamma((p + q + 2) / n2 + 1));
  return k2 * (2.0 / n1) * beta_fn((r + 1) / n1, (p + q + 2) / n1 + 1);
}
}  // namespace detail

template <class Real>
inline SuperquadricMass superquadric_mass(const SuperquadricShape<Real>& sh) {
  const double a = sh.a, b = sh.b, c = sh.c, n1 = sh.n1, n2 = sh.n2;
  SuperquadricMass m{};
  m.volume = a * b * c * detail::unit_superquadric_moment(n1, n2, 0, 0, 0);
  m.second_moment[0] = a * a * a * b * c * detail::unit_superquadric_moment(n1, n2, 2, 0, 0);
  m.second_moment[1] = a * b * b * b * c * detail::unit_superquadric_moment(n1, n2, 0, 2, 0);
  m.second_moment[2] = a * b * c * c * c * detail::unit_superquadric_moment(n1, n2, 0, 0, 2);
  m.inertia[0] = m.second_moment[1] + m.second_moment[2];
  m.inertia[1] = m.second_moment[0] + m.second_moment[2];
  m.inertia[2] = m.second_moment[0] + m.second_moment[1];
  return m;
}

template <class Real>
inline double superquadric_volume(const SuperquadricShape<Real>& sh) {
  return superquadric_mass(sh).volume;
}

}  // namespace tumbler
