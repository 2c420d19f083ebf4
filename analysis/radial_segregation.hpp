// Radial segregation index over the cross-section, thesis eq. 4.2 (its denominator corrected):
//   Delta = (1/A) int int |c - gamma C| / (c + gamma C) r dr dtheta,
// c, C the number densities of small and large particles, gamma = N_small / N_large.
// Discretised on polar cells of equal area (ring edges r_i = R sqrt(i / radial_bins), equal
// angular sectors), every axial position projected together; A is the area of the cells that
// hold at least one small or large particle, so Delta is the mean of |n_s - gamma n_l| /
// (n_s + gamma n_l) over those cells. 1 when every cell is pure; about
// sqrt(2/pi) sqrt(1 + gamma) / (2 sqrt(n_s)) for a random mixture with n_s small particles per
// cell (the Poisson floor: use cells holding many particles).
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"
#include "analysis/segregation_floor.hpp"

namespace tumbler::analysis {

struct RadialSegregationOptions {
  int radial_bins = 8;    // equal-area rings
  int angular_bins = 16;  // sectors, the first starting at +e_x
  // The disc the cells tile: the drum's (0), or a smaller one of this radius (m), whose equal-area
  // rings then end at it and whose particles beyond it are left out. The region both species can
  // reach (shared_reach_radius) keeps a ring that one species cannot enter for its size from
  // reading as segregation.
  double disc_radius = 0;
};

struct RadialSegregation {
  double index;            // Delta; NaN without small or without large particles
  double filled_area = 0;  // A (m^2)
  int filled_cells = 0;
  double gamma = 0;  // N_small / N_large
};

// Particles beyond the wall (r > R) count in the outer ring (with a disc_radius: are left out).
RadialSegregation radial_segregation_index(const std::vector<Vec3d>& positions,
                                           const std::vector<std::int32_t>& species, int small_species,
                                           int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                                           const RadialSegregationOptions& options = {});

// The index's random-mixture floor (analysis/segregation_floor.hpp), `draws` random mixtures of the
// frame's small and large particles:
// - with `species_volume` (per species, as tumbler analyze passes it): the labels in a random order
//   laid into the cells by volume, each cell receiving the stretch of particles that fills the
//   solid volume it holds in the frame. A packed mixture of unequal sizes is drawn as it packs: a
//   large particle takes the room of several small ones, so a cell's composition varies more than
//   its particle count alone would say;
// - without: the labels shuffled over the particles' places (each cell keeps its count), which
//   is the mixture of particles of one size, or of points.
SegregationFloor radial_segregation_floor(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                          int small_species, int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                                          const RadialSegregationOptions& options = {}, int draws = 200, std::uint64_t seed = 1,
                                          const std::vector<double>& species_volume = {});

// The radius within which both species' centres can lie: R minus the larger of the two species'
// closest approach to the mantle (for a convex body, its smallest semi-axis; a sphere's radius).
double shared_reach_radius(double drum_radius, double small_closest_approach, double large_closest_approach);

}  // namespace tumbler::analysis
