// Numbers a user needs before a long run: time scales of the contact model, fill fraction.
#pragma once

#include <string>
#include <vector>

#include "core/scene.hpp"
#include "kernels/simulation.hpp"

namespace tumbler::app {

struct TimeScales {
  double rayleigh = 0;        // smallest Rayleigh time over species (s)
  std::string rayleigh_species;
  double hertz = 0;           // shortest Hertz contact time over species pairs and walls (s)
  std::string hertz_pair;
  double impact_velocity = 0; // the characteristic velocity used for the Hertz time (m/s)
};

// T_R = π R sqrt(ρ/G) / (0.1631 ν + 0.8766), R the smallest semi-axis, G = E / (2(1+ν));
// t_c = 2.868 (m*² / (R* Y*² v))^{1/5} for the characteristic impact velocity v.
TimeScales time_scales(const Scene& s, const ModelTables& t);

// Volume of particles to insert over the drum's volume (0 without a drum).
double drum_fill_fraction(const Scene& s, const ModelTables& t, const std::vector<std::int64_t>& counts);

}  // namespace tumbler::app
