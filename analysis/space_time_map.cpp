#include "analysis/space_time_map.hpp"

#include <limits>

#include "core/error.hpp"

namespace tumbler::analysis {

AxialMassProfile axial_mass_profile(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                    const std::vector<double>& masses, int large_species, const DrumGeometry& drum,
                                    int bins) {
  if (bins < 1) throw Error("axial bins", "is " + std::to_string(bins), ">= 1");
  if (positions.size() != species.size() || positions.size() != masses.size())
    throw Error("axial_mass_profile", "positions, species and masses differ in length");
  const DrumGeometry d = validated(drum);
  AxialMassProfile out;
  out.total_mass.assign(bins, 0.0);
  out.large_mass.assign(bins, 0.0);
  out.large_mass_fraction.assign(bins, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const int k = axial_bin(axial_coordinate(positions[i], d), d.length, bins);
    out.total_mass[k] += masses[i];
    if (species[i] == large_species) out.large_mass[k] += masses[i];
  }
  for (int k = 0; k < bins; ++k)
    if (out.total_mass[k] > 0) out.large_mass_fraction[k] = out.large_mass[k] / out.total_mass[k];
  return out;
}

}  // namespace tumbler::analysis
