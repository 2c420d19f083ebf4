// The per-frame measures of one trajectory frame as `tumbler analyze` defines them, for callers
// that need them frame by frame (tumbler compare): translational kinetic energy, angle of
// repose, axial segregation ratio, radial segregation index and Lacey index.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "analysis/angle_of_repose.hpp"
#include "analysis/drum_frame.hpp"
#include "analysis/lacey_index.hpp"
#include "analysis/radial_segregation.hpp"

namespace tumbler::analysis {

// [simulation] gravity of a scene text (as stored in a trajectory's /metadata scene), if it
// parses and is nonzero.
std::optional<Vec3d> gravity_from_scene(const std::string& scene_text);

// The Lacey cells `tumbler analyze` uses when none are given: lacey_auto_cells for the bed of
// this frame (species_volumes indexed by species), coarsened (halving both counts, up to four
// times) until the occupied cells hold at least 2 min_particles on average.
LaceyOptions lacey_cells_for_bed(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                 const std::vector<double>& species_volumes, int small_species, int large_species,
                                 const DrumGeometry& drum, const Vec3d& gravity);

struct FrameMeasureOptions {
  int axial_bins = 100;
  FreeSurfaceOptions free_surface;
  RadialSegregationOptions radial_segregation;
  LaceyOptions lacey;  // the same cells for every frame compared
};

struct FrameMeasures {
  double kinetic_energy = 0;  // J, sum of m |v|^2 / 2 (translational)
  double angle_deg;           // angle of repose of the whole bed; NaN: too few surface bins
  double axial_ratio;         // NaN without a small/large pair
  double radial_index;        // NaN without a small/large pair
  double lacey;               // NaN without a pair or without usable cells
};

// small/large: the species roles (-1 each when there is no pair). velocities may be empty
// (kinetic energy 0).
FrameMeasures measure_frame(const std::vector<Vec3d>& positions, const std::vector<Vec3d>& velocities,
                            const std::vector<std::int32_t>& species, const std::vector<double>& species_masses,
                            int small_species, int large_species, const DrumGeometry& drum, const Vec3d& gravity,
                            const FrameMeasureOptions& options);

}  // namespace tumbler::analysis
