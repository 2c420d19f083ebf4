// Dynamic angle of repose of the free surface (thesis fig. 4.6), per species and for all.
//
// Method: particle centres in the cross-section (x along e_x = e_up x axis, y up, both from
// the drum axis; every axial position projected together). The bed's horizontal extent is
// the 0.5 % to 99.5 % range of x over all particles; the central `fit_fraction` of that
// extent, away from the walls, is cut into bins about `bin_width_fraction` R wide. In each bin
// the surface point is the mean (x, height) of the `top_count` highest centres of the selected
// particles. A least-squares line h = slope x + b through those points gives the angle
// atan(slope), in degrees. Sign: positive when the surface rises towards +x, which is
// the side the wall lifts when the drum turns at positive angular velocity about +axis.
// For one species the "surface" is the upper boundary of that species' particles.
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"

namespace tumbler::analysis {

struct FreeSurfaceOptions {
  double bin_width_fraction = 0.05;  // bin width / R
  double fit_fraction = 0.6;         // central fraction of the bed's horizontal extent fitted
  int top_count = 3;                 // surface height in a bin: mean of this many highest centres
  int min_bins = 3;                  // fewer occupied bins: no angle (NaN)
  double axial_margin = 0;           // m; particles nearer an end plate than this are left out
};

struct FreeSurfaceFit {
  double angle_deg;            // NaN when fewer than min_bins bins hold selected particles
  double slope = 0;            // dh/dx
  double intercept = 0;        // m, height at x = 0 (the axis)
  std::vector<double> x;       // surface points used, one per occupied bin (m)
  std::vector<double> height;  // their heights (m)
};

// species_filter < 0: every particle; otherwise only that species (the window still comes
// from the whole bed, so every species is fitted over the same part of the drum).
FreeSurfaceFit free_surface_angle(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                  int species_filter, const DrumGeometry& drum, const Vec3d& gravity,
                                  const FreeSurfaceOptions& options = {});

}  // namespace tumbler::analysis
