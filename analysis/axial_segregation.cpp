#include "analysis/axial_segregation.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace tumbler::analysis {

std::vector<double> axial_bin_centers(const DrumGeometry& drum, int bins) {
  std::vector<double> c(bins);
  for (int k = 0; k < bins; ++k) c[k] = (k + 0.5) * drum.length / bins;
  return c;
}

AxialSegregation axial_segregation(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                   int small_species, const DrumGeometry& drum, int bins) {
  if (bins < 1) throw Error("axial bins", "is " + std::to_string(bins), ">= 1");
  if (positions.size() != species.size()) throw Error("axial_segregation", "positions and species differ in length");
  const DrumGeometry d = validated(drum);
  std::vector<double> count(bins, 0.0);
  double ns = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (species[i] != small_species) continue;
    count[axial_bin(axial_coordinate(positions[i], d), d.length, bins)] += 1;
    ns += 1;
  }
  AxialSegregation out;
  const double dz = d.length / bins;
  out.small_per_length.resize(bins);
  for (int k = 0; k < bins; ++k) out.small_per_length[k] = count[k] / dz;
  out.mean_small_per_length = ns / d.length;
  if (ns == 0) {
    out.ratio = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  double sum = 0;
  for (int k = 0; k < bins; ++k) sum += std::abs(count[k] * bins / ns - 1.0);
  out.ratio = sum / bins;
  return out;
}

}  // namespace tumbler::analysis
