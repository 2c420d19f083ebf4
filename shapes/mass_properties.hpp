// Mass, principal moments of inertia and bounding radius of one particle shape (host side).
#pragma once

namespace tumbler {

struct MassProperties {
  double volume = 0, mass = 0;
  double inertia[3] = {0, 0, 0};  // principal moments about the body axes
  double bounding_radius = 0;
};

inline MassProperties sphere_mass_properties(double radius, double density) {
  MassProperties m;
  m.volume = 4.0 / 3.0 * 3.141592653589793 * radius * radius * radius;
  m.mass = density * m.volume;
  m.inertia[0] = m.inertia[1] = m.inertia[2] = 0.4 * m.mass * radius * radius;
  m.bounding_radius = radius;
  return m;
}

// Superquadric with semi-axes a, b, c and blockiness n1, n2 (shapes/superquadric_mass.hpp).
MassProperties superquadric_mass_properties(double a, double b, double c, double n1, double n2, double density);

}  // namespace tumbler
