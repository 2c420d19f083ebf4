// Per-species and per-material-pair coefficients, packed for kernels.
#pragma once

#include "core/kokkos_compat.hpp"

namespace tumbler {

enum ShapeCode : int { kSphere = 0, kSuperquadric = 1 };

template <class Real>
struct SpeciesParams {
  int shape = kSphere;
  int material = 0;
  Real radius = 0;             // bounding radius (the radius of a sphere)
  Real a = 0, b = 0, c = 0;    // semi-axes (a = b = c = radius for a sphere)
  Real n1 = 2, n2 = 2;         // blockiness
  Real mass = 0, inv_mass = 0;
  Real inertia[3] = {0, 0, 0};      // principal moments, body frame
  Real inv_inertia[3] = {0, 0, 0};
  // Bound on how fast a surface point moves per unit |omega| over a free-rotor step: the bounding
  // radius times I_max / I_min (|L| is conserved); the superquadric separation cache uses it.
  Real turn_reach = 0;
};

// Hertz–Mindlin coefficients of one material pair (docs/physics.md): 1/Y* = (1−ν₁²)/Y₁ + (1−ν₂²)/Y₂,
// 1/G* = 2(2−ν₁)(1+ν₁)/Y₁ + 2(2−ν₂)(1+ν₂)/Y₂, β from the restitution.
template <class Real>
struct PairParams {
  Real youngs_star = 0;
  Real shear_star = 0;
  Real beta = 0;              // ln e / sqrt(ln² e + π²) (or calibrated), <= 0
  Real friction = 0;          // sliding
  Real rolling_friction = 0;  // constant directional torque; 0 = off
};

inline double effective_youngs(double y1, double nu1, double y2, double nu2) {
  return 1.0 / ((1 - nu1 * nu1) / y1 + (1 - nu2 * nu2) / y2);
}
inline double effective_shear(double y1, double nu1, double y2, double nu2) {
  return 1.0 / (2 * (2 - nu1) * (1 + nu1) / y1 + 2 * (2 - nu2) * (1 + nu2) / y2);
}

}  // namespace tumbler
