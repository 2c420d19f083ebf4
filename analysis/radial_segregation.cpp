#include "analysis/radial_segregation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/error.hpp"

namespace tumbler::analysis {

namespace {

// Each small or large particle's cell (ring * nt + sector) and whether it is small; others are
// left out, as are particles beyond a disc_radius.
struct Cells {
  std::vector<int> cell;
  std::vector<char> small;
  double R = 0;
};

Cells cells_of(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species, int small_species, int large_species,
               const DrumGeometry& drum, const Vec3d& gravity, const RadialSegregationOptions& opt) {
  if (positions.size() != species.size()) throw Error("radial_segregation_index", "positions and species differ in length");
  if (opt.radial_bins < 1 || opt.angular_bins < 1) throw Error("radial segregation bins", "must be >= 1");
  if (opt.disc_radius < 0) throw Error("radial segregation disc radius", "is negative", "0 (the drum's) or a radius > 0");
  const DrumFrame frame(drum, gravity);
  Cells c;
  const bool disc = opt.disc_radius > 0;
  c.R = disc ? opt.disc_radius : frame.drum().radius;
  const int nr = opt.radial_bins, nt = opt.angular_bins;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const bool is_s = species[i] == small_species, is_l = species[i] == large_species;
    if (!is_s && !is_l) continue;
    const DrumCoordinates q = frame.coordinates(positions[i]);
    // Equal-area rings: ring index floor(nr r^2 / R^2).
    const double u = (q.x * q.x + q.y * q.y) / (c.R * c.R) * nr;
    if (disc && u >= nr) continue;
    const int ir = u >= nr ? nr - 1 : static_cast<int>(u);
    double th = std::atan2(q.y, q.x);
    if (th < 0) th += 2 * M_PI;
    int it = static_cast<int>(th / (2 * M_PI) * nt);
    if (it >= nt) it = nt - 1;
    c.cell.push_back(ir * nt + it);
    c.small.push_back(is_s ? 1 : 0);
  }
  return c;
}

// Delta of the labelled particles in their cells (scratch: per-cell counts, 2 x cells).
RadialSegregation index_of(const std::vector<int>& cell, const std::vector<char>& small, int ncells, double R, std::vector<double>& counts) {
  counts.assign(2 * std::size_t(ncells), 0.0);
  double total_s = 0, total_l = 0;
  for (std::size_t k = 0; k < cell.size(); ++k) {
    counts[2 * std::size_t(cell[k]) + (small[k] ? 0 : 1)] += 1;
    (small[k] ? total_s : total_l) += 1;
  }
  RadialSegregation out;
  out.index = std::numeric_limits<double>::quiet_NaN();
  if (total_s == 0 || total_l == 0) return out;
  out.gamma = total_s / total_l;
  double sum = 0;
  for (int k = 0; k < ncells; ++k) {
    const double ns = counts[2 * std::size_t(k)], nl = counts[2 * std::size_t(k) + 1];
    const double den = ns + out.gamma * nl;
    if (den <= 0) continue;
    sum += std::abs(ns - out.gamma * nl) / den;
    ++out.filled_cells;
  }
  out.filled_area = out.filled_cells * M_PI * R * R / ncells;
  out.index = sum / out.filled_cells;
  return out;
}

}  // namespace

RadialSegregation radial_segregation_index(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species, int small_species,
                                           int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                                           const RadialSegregationOptions& opt) {
  const Cells c = cells_of(positions, species, small_species, large_species, drum, gravity, opt);
  std::vector<double> counts;
  return index_of(c.cell, c.small, opt.radial_bins * opt.angular_bins, c.R, counts);
}

SegregationFloor radial_segregation_floor(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species, int small_species,
                                          int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                                          const RadialSegregationOptions& opt, int draws, std::uint64_t seed,
                                          const std::vector<double>& species_volume) {
  if (draws < 1) throw Error("radial segregation floor draws", "is " + std::to_string(draws), ">= 1");
  Cells c = cells_of(positions, species, small_species, large_species, drum, gravity, opt);
  std::vector<double> values, counts;
  std::mt19937_64 rng(seed);
  const int ncells = opt.radial_bins * opt.angular_bins;
  if (species_volume.empty()) {
    for (int d = 0; d < draws; ++d) {
      std::shuffle(c.small.begin(), c.small.end(), rng);
      values.push_back(index_of(c.cell, c.small, ncells, c.R, counts).index);
    }
    return floor_of_draws(std::move(values));
  }
  for (int s : {small_species, large_species})
    if (s < 0 || std::size_t(s) >= species_volume.size() || !(species_volume[std::size_t(s)] > 0))
      throw Error("radial_segregation_floor", "species " + std::to_string(s) + " has no volume", "a volume > 0 for the small and large species");
  const double v_small = species_volume[std::size_t(small_species)], v_large = species_volume[std::size_t(large_species)];
  // The cells' solid volume in this frame, cumulative over the cells in index order.
  std::vector<double> upto(std::size_t(ncells), 0.0);
  for (std::size_t k = 0; k < c.cell.size(); ++k) upto[std::size_t(c.cell[k])] += c.small[k] ? v_small : v_large;
  for (int k = 1; k < ncells; ++k) upto[std::size_t(k)] += upto[std::size_t(k - 1)];
  std::vector<int> laid(c.cell.size());
  for (int d = 0; d < draws; ++d) {
    std::shuffle(c.small.begin(), c.small.end(), rng);
    double at = 0;
    int cell = 0;
    for (std::size_t k = 0; k < c.small.size(); ++k) {
      const double v = c.small[k] ? v_small : v_large;
      while (cell + 1 < ncells && at + 0.5 * v > upto[std::size_t(cell)]) ++cell;
      laid[k] = cell;
      at += v;
    }
    values.push_back(index_of(laid, c.small, ncells, c.R, counts).index);
  }
  return floor_of_draws(std::move(values));
}

double shared_reach_radius(double drum_radius, double small_closest_approach, double large_closest_approach) {
  return drum_radius - std::max(small_closest_approach, large_closest_approach);
}

}  // namespace tumbler::analysis
