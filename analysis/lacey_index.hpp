// Lacey mixing index of the small/large pair over sampling cells:
//   M = (sigma0^2 - sigma^2) / (sigma0^2 - sigmar^2),
// p the number fraction of small particles among small + large in the cells used,
// sigma^2 = sum_i n_i (p_i - p)^2 / sum_i n_i (cells weighted by their particle count n_i),
// sigma0^2 = p (1 - p) (fully segregated), sigmar^2 = p (1 - p) / n_mean (random).
// M = 0 when every cell is pure, about 1 for a random mixture.
// Cells: `axial_cells` equal slices along the axis times a square grid of `cross_cells` x
// `cross_cells` over [-R, R]^2 in the cross-section; only cells with >= min_particles count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"

namespace tumbler::analysis {

struct LaceyOptions {
  int axial_cells = 10;
  int cross_cells = 10;
  int min_particles = 10;
};

struct LaceyIndex {
  double index;  // M; NaN with no cell used or p = 0 or 1
  double sigma2 = 0, sigma0_2 = 0, sigmar_2 = 0;
  double p = 0;              // small fraction over the cells used
  double mean_per_cell = 0;  // n_mean
  int cells = 0;             // cells used
};

LaceyIndex lacey_index(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species, int small_species,
                       int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                       const LaceyOptions& options = {});

// Cell counts giving cubic-ish cells holding about `target` particles when n particles of
// total solid volume `solid_volume` fill the drum at packing fraction 0.6.
LaceyOptions lacey_auto_cells(const DrumGeometry& drum, std::size_t n, double solid_volume, int target = 30);

}  // namespace tumbler::analysis
