// Test-only builders of synthetic particle configurations in drum coordinates.
#pragma once

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "analysis/drum_frame.hpp"

namespace tumbler::synth {

// World position of drum coordinates (axial from the end plate at 0, x along e_x, y along e_up).
inline Vec3d world_point(const analysis::DrumFrame& f, double axial, double x, double y) {
  const auto& c = f.drum().center;
  const auto& a = f.axis();
  const double s = axial - 0.5 * f.drum().length;
  Vec3d p{};
  for (int k = 0; k < 3; ++k) p[k] = c[k] + s * a[k] + x * f.e_x()[k] + y * f.e_up()[k];
  return p;
}

// A point uniform in the disc of radius R (cross-section coordinates).
inline std::array<double, 2> uniform_in_disc(std::mt19937_64& rng, double R) {
  std::uniform_real_distribution<double> u(-R, R);
  for (;;) {
    const double x = u(rng), y = u(rng);
    if (x * x + y * y < R * R) return {x, y};
  }
}

}  // namespace tumbler::synth
