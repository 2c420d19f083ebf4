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

// The ratio's random-mixture floor (analysis/segregation_floor.hpp): the small and large labels
// shuffled over the small and large particles' axial positions, `draws` times. In a packed bed the
// bins hold nearly equal numbers of particles, so the floor lies below the Poisson expression
// sqrt(2 M / (pi N_s)) by up to sqrt(1 - p), p the small particles' number fraction; in a bed of
// uniformly random positions it equals it.
SegregationFloor axial_segregation_floor(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                         int small_species, int large_species, const DrumGeometry& drum, int bins = 100,
                                         int draws = 200, std::uint64_t seed = 1);

// Centres of the `bins` axial bins, measured from the end plate at axial = 0 (m).
std::vector<double> axial_bin_centers(const DrumGeometry& drum, int bins);

}  // namespace tumbler::analysis
