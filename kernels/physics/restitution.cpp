#include "kernels/physics/restitution.hpp"

#include <cmath>

namespace tumbler {
namespace {

struct Impact { double e; double duration; };

Impact integrate_impact(double beta) {
  const double c = std::sqrt(5.0) * std::fabs(beta);
  auto acc = [c](double u, double w) {
    const double up = u > 0 ? u : 0;
    return -up * std::sqrt(up) - c * std::sqrt(std::sqrt(up)) * w;
  };
  double u = 0, w = 1, t = 0;
  const double h = 2e-5;
  for (int k = 0; k < 10000000; ++k) {
    const double k1u = w, k1w = acc(u, w);
    const double k2u = w + 0.5 * h * k1w, k2w = acc(u + 0.5 * h * k1u, w + 0.5 * h * k1w);
    const double k3u = w + 0.5 * h * k2w, k3w = acc(u + 0.5 * h * k2u, w + 0.5 * h * k2w);
    const double k4u = w + h * k3w, k4w = acc(u + h * k3u, w + h * k3w);
    const double un = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    const double wn = w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
    if (un <= 0 && k > 0) {
      // Crossing inside the step: interpolate linearly in u.
      const double f = u / (u - un);
      return {-(w + f * (wn - w)), t + f * h};
    }
    u = un; w = wn; t += h;
  }
  return {0, t};
}

}  // namespace

double beta_liggghts(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + M_PI * M_PI);
}

double hertz_restitution(double beta) { return integrate_impact(beta).e; }
double hertz_contact_duration_scaled(double beta) { return integrate_impact(beta).duration; }

double beta_exact(double e) {
  if (e >= 1) return 0;
  double lo = -1, hi = 0;  // e(β) decreases as β goes from 0 to −1
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (hertz_restitution(mid) > e) hi = mid; else lo = mid;
    if (hi - lo < 1e-12) break;
  }
  return 0.5 * (lo + hi);
}

}  // namespace tumbler
