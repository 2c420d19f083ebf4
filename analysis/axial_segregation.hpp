// Axial segregation ratio, thesis eq. 4.1: Delta(t) = (1/l) int_0^l |c_s(z) - C_s| / C_s dz,
// c_s the number of small particles per unit length in `bins` equal axial bins, C_s = N_s / l.
// Discretised: Delta = (1/M) sum_k |n_k M / N_s - 1|. 0 for a uniform mixture; 1 for pure bands
// of equal width (half the bins empty, the others at or above the mean); at most 2 (1 - 1/M).
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"
#include "analysis/segregation_floor.hpp"

namespace tumbler::analysis {

struct AxialSegregation {
  double ratio = 0;                      // Delta; NaN without small particles
  std::vector<double> small_per_length;  // c_s per bin (1/m)
  double mean_small_per_length = 0;      // C_s (1/m)
};

// Particles beyond an end plate count in the end bin.
AxialSegregation axial_segregation(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                   int small_species, const DrumGeometry& drum, int bins = 100);

// The ratio's random-mixture floor (analysis/segregation_floor.hpp): `draws` random mixtures of
// the frame's own small and large particles poured into its own bed. Each draw takes the labels in
// a random order and lays the particles along the axis by their volume (`species_volume` per
// species), each bin receiving the stretch of particles that fills the solid volume it holds in
// the frame. A mixture keeps the counts and the bed's real unevenness along the axis (its ends, its
// heaps), while a segregated composition does not raise it. Shuffling the labels over the
// particles' places instead would: a small-rich bin holds more particles than a large-rich bin of
// the same volume, so that floor follows the segregation it should measure (~0.8 for pure bands of
// spheres 1:2). For an even bed of one size the floor is the hypergeometric one; with sizes 1:2 at
// equal mass, above the Poisson sqrt(2 M / (pi N_s)) (each large displaces 8 small).
SegregationFloor axial_segregation_floor(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                         int small_species, int large_species, const std::vector<double>& species_volume,
                                         const DrumGeometry& drum, int bins = 100, int draws = 200, std::uint64_t seed = 1);

// Centres of the `bins` axial bins, measured from the end plate at axial = 0 (m).
std::vector<double> axial_bin_centers(const DrumGeometry& drum, int bins);

}  // namespace tumbler::analysis
