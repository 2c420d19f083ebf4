#include "analysis/axial_segregation.hpp"

#include <cmath>
#include <algorithm>
#include <limits>
#include <random>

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

SegregationFloor axial_segregation_floor(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                         int small_species, int large_species, const std::vector<double>& species_volume,
                                         const DrumGeometry& drum, int bins, int draws, std::uint64_t seed) {
  if (bins < 1) throw Error("axial bins", "is " + std::to_string(bins), ">= 1");
  if (draws < 1) throw Error("axial segregation floor draws", "is " + std::to_string(draws), ">= 1");
  if (positions.size() != species.size()) throw Error("axial_segregation_floor", "positions and species differ in length");
  for (int s : {small_species, large_species})
    if (s < 0 || std::size_t(s) >= species_volume.size() || !(species_volume[std::size_t(s)] > 0))
      throw Error("axial_segregation_floor", "species " + std::to_string(s) + " has no volume", "a volume > 0 for the small and large species");
  const DrumGeometry d = validated(drum);
  // The bed's volume along the axis (cumulative, bin by bin) and the particles' labels.
  std::vector<double> upto(bins, 0.0);
  std::vector<char> small;
  long ns = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (species[i] != small_species && species[i] != large_species) continue;
    upto[axial_bin(axial_coordinate(positions[i], d), d.length, bins)] += species_volume[std::size_t(species[i])];
    small.push_back(species[i] == small_species ? 1 : 0);
    ns += small.back();
  }
  for (int b = 1; b < bins; ++b) upto[b] += upto[b - 1];
  std::vector<double> values, count(bins);
  if (ns == 0) return floor_of_draws(values);
  const double v_small = species_volume[std::size_t(small_species)], v_large = species_volume[std::size_t(large_species)];
  std::mt19937_64 rng(seed);
  for (int k = 0; k < draws; ++k) {
    // The labels in a random order, laid along the bed's volume: each particle goes to the bin
    // whose stretch of volume holds its middle.
    std::shuffle(small.begin(), small.end(), rng);
    std::fill(count.begin(), count.end(), 0.0);
    double at = 0;
    int b = 0;
    for (char is_small : small) {
      const double v = is_small ? v_small : v_large;
      while (b + 1 < bins && at + 0.5 * v > upto[b]) ++b;
      if (is_small) count[b] += 1;
      at += v;
    }
    double sum = 0;
    for (int j = 0; j < bins; ++j) sum += std::abs(count[j] * bins / double(ns) - 1.0);
    values.push_back(sum / bins);
  }
  return floor_of_draws(std::move(values));
}

}  // namespace tumbler::analysis
