// Concentration of each species at chosen radii against time (thesis fig. 4.9: r = 0.64 R and
// r = R, measured from the drum axis, "r = 0" being the centre of the cylinder in fig. 4.15),
// and radial distributions (fig. 4.10). Every axial position is projected onto the
// cross-section; a concentration is a count per unit cross-section area (1/m^2).
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"

namespace tumbler::analysis {

enum class RadialOrigin {
  DrumAxis,   // r from the drum axis (the thesis's choice)
  BedCentre,  // r from the bed's centroid in the cross-section (number mean of every particle)
};

struct RadialConcentrationOptions {
  double annulus_width_fraction = 0.1;  // annulus [r - w/2, r + w/2] clipped to [0, R], w in R
  RadialOrigin origin = RadialOrigin::DrumAxis;
};

struct AnnulusConcentration {
  double radius = 0, r_inner = 0, r_outer = 0;  // m
  double area = 0;                              // pi (r_outer^2 - r_inner^2), m^2
  int small_count = 0, large_count = 0;
  double small_per_area = 0, large_per_area = 0;  // counts / area (1/m^2)
  double small_fraction = 0;                      // small_count / (small_count + large_count); NaN if both are 0
};

// radii_fractions: r / R of each annulus. Radii are clipped to R (a particle overlapping the
// wall counts at r = R).
std::vector<AnnulusConcentration> concentration_at_radii(const std::vector<Vec3d>& positions,
                                                         const std::vector<std::int32_t>& species, int small_species,
                                                         int large_species, const DrumGeometry& drum,
                                                         const Vec3d& gravity,
                                                         const std::vector<double>& radii_fractions,
                                                         const RadialConcentrationOptions& options = {});

struct RadialDistribution {
  std::vector<double> edges;  // bins + 1 ring edges, 0 to R (m), equal width
  std::vector<int> small_count, large_count;
  std::vector<double> small_per_area, large_per_area;  // counts / ring area (1/m^2)
};

RadialDistribution radial_distribution(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                       int small_species, int large_species, const DrumGeometry& drum,
                                       const Vec3d& gravity, int bins = 20,
                                       RadialOrigin origin = RadialOrigin::DrumAxis);

}  // namespace tumbler::analysis
