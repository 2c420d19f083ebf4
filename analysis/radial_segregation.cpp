#include "analysis/radial_segregation.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace tumbler::analysis {

RadialSegregation radial_segregation_index(const std::vector<Vec3d>& positions,
                                           const std::vector<std::int32_t>& species, int small_species,
                                           int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                                           const RadialSegregationOptions& opt) {
  if (positions.size() != species.size())
    throw Error("radial_segregation_index", "positions and species differ in length");
  if (opt.radial_bins < 1 || opt.angular_bins < 1) throw Error("radial segregation bins", "must be >= 1");
  const DrumFrame frame(drum, gravity);
  const double R = frame.drum().radius;
  const int nr = opt.radial_bins, nt = opt.angular_bins;
  std::vector<double> ns(nr * nt, 0.0), nl(nr * nt, 0.0);
  double total_s = 0, total_l = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const bool is_s = species[i] == small_species, is_l = species[i] == large_species;
    if (!is_s && !is_l) continue;
    const DrumCoordinates q = frame.coordinates(positions[i]);
    // Equal-area rings: ring index floor(nr r^2 / R^2).
    const double u = (q.x * q.x + q.y * q.y) / (R * R) * nr;
    const int ir = u >= nr ? nr - 1 : static_cast<int>(u);
    double th = std::atan2(q.y, q.x);
    if (th < 0) th += 2 * M_PI;
    int it = static_cast<int>(th / (2 * M_PI) * nt);
    if (it >= nt) it = nt - 1;
    (is_s ? ns : nl)[ir * nt + it] += 1;
    (is_s ? total_s : total_l) += 1;
  }
  RadialSegregation out;
  out.index = std::numeric_limits<double>::quiet_NaN();
  if (total_s == 0 || total_l == 0) return out;
  out.gamma = total_s / total_l;
  double sum = 0;
  for (int k = 0; k < nr * nt; ++k) {
    const double den = ns[k] + out.gamma * nl[k];
    if (den <= 0) continue;
    sum += std::abs(ns[k] - out.gamma * nl[k]) / den;
    ++out.filled_cells;
  }
  const double cell_area = M_PI * R * R / (nr * nt);
  out.filled_area = out.filled_cells * cell_area;
  out.index = sum / out.filled_cells;
  return out;
}

}  // namespace tumbler::analysis
