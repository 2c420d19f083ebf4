// Cross-section snapshots (thesis figs 4.1, 4.8): every particle drawn as the ellipse that its
// ellipsoid (semi-axes a, b, c, orientation q) casts on the cross-section plane, looking along
// -axis (from the +axis end). The shadow of {x : x^T S^-1 x <= 1}, S = Q diag(a^2, b^2, c^2) Q^T,
// under the projection P onto (e_x, e_up) is the ellipse with matrix P S P^T (exact for an
// ellipsoid; a blocky superquadric is drawn as the ellipsoid with its semi-axes).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "analysis/drum_frame.hpp"

namespace tumbler::analysis {

struct ProjectedEllipse {
  double x = 0, y = 0;                    // centre in the cross-section (m)
  double axial = 0;                       // depth along the axis (m from the end plate at 0): draw in this order
  double semi_major = 0, semi_minor = 0;  // m
  double angle_deg = 0;                   // of the major axis, from +e_x towards +e_up
  std::int32_t species = 0;
};

// Shadow of one ellipsoid; q is (w, x, y, z), body -> world.
ProjectedEllipse project_ellipsoid(const Vec3d& position, const std::array<double, 4>& q, const Vec3d& semi_axes,
                                   const DrumFrame& frame);

// Every particle with |axial - slab_center| <= slab_width / 2 (slab_width <= 0: all), sorted by
// axial position so that drawing in order paints the nearest (largest axial) last.
std::vector<ProjectedEllipse> cross_section_snapshot(const std::vector<Vec3d>& positions,
                                                     const std::vector<std::array<double, 4>>& orientations,
                                                     const std::vector<Vec3d>& semi_axes,
                                                     const std::vector<std::int32_t>& species, const DrumGeometry& drum,
                                                     const Vec3d& gravity, double slab_width = 0,
                                                     double slab_center = 0);

}  // namespace tumbler::analysis
