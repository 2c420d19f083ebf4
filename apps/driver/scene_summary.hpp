// Numbers a user needs before a long run: time scales of the contact model, fill fraction.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/scene.hpp"
#include "kernels/engine/reports.hpp"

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

// Largest stable dt / T_R measured by perf/dt_sweep.py (perf/results/dt_sweep.json, docs/stability.md):
// 120 particles poured into a box onto a floor, E = 1e7 Pa, e = 0.5, T_R of the smallest semi-axis.
// Beyond it the run trips the 20% overlap guard. Superquadrics: the smaller of the 2:1 prolate (0.97)
// and the thesis-shaped 4:1 oblate (1.18) ellipsoid.
inline constexpr double kStableStepSphere = 1.04;
inline constexpr double kStableStepSuperquadric = 0.97;
// tumbler check warns above measured limit / kStepSafetyFactor: the sweep's scene is benign (one
// pour, ~1 m/s impacts); denser or faster scenes, strong damping and restitution accuracy (the
// rebound error is first order in dt / t_c) all want a margin, and limit / 5 keeps spheres at the
// usual 0.2 T_R.
inline constexpr double kStepSafetyFactor = 5;

struct StepLimit {
  double measured;  // measured stable dt / T_R for the scene's most demanding shape
  double warn;      // the fraction tumbler check accepts without a warning
  bool superquadric;
};
StepLimit step_limit(const ModelTables& t);

// Volume of particles to insert over the drum's volume (0 without a drum).
double drum_fill_fraction(const Scene& s, const ModelTables& t, const std::vector<std::int64_t>& counts);

// The engine's memory per particle, from its arrays and the list sizes measured on settled drum
// beds (perf/memory_by_label.cpp; docs/performance.md): 4 half-list entries a sphere, 10 a
// superquadric (bounding spheres plus skin; about a quarter touch), each list kept in two
// generations with 25% room, and the contact pool of the superquadric pairs (4, 10 or 27 values
// a pair by model). threads: the per-thread force copies of the OpenMP backend.
struct MemoryEstimate {
  double per_particle = 0;  // bytes
  double total = 0;         // bytes
};
MemoryEstimate memory_estimate(const Scene& s, std::int64_t particles, int threads);

}  // namespace tumbler::app
