// One row of the space-time maps (thesis figs 4.4, 4.5): per axial bin, the mass fraction of
// large particles and the total mass. Stacking rows over frames gives the maps.
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"

namespace tumbler::analysis {

struct AxialMassProfile {
  std::vector<double> total_mass;           // kg per bin, every species
  std::vector<double> large_mass;           // kg per bin, the large species
  std::vector<double> large_mass_fraction;  // large_mass / total_mass; NaN in an empty bin
};

// masses: one per particle (kg). Particles beyond an end plate count in the end bin, so the
// bins' total_mass sums to the total mass of the frame.
AxialMassProfile axial_mass_profile(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                    const std::vector<double>& masses, int large_species, const DrumGeometry& drum,
                                    int bins = 100);

}  // namespace tumbler::analysis
