#include <cmath>

#include "core/error.hpp"
#include "shapes/mass_properties.hpp"

namespace tumbler {

MassProperties superquadric_mass_properties(double a, double b, double c, double n1, double n2, double density) {
  if (n1 != 2 || n2 != 2) throw Error("superquadric", "mass properties for blockiness other than 2 are not built yet");
  MassProperties m;
  m.volume = 4.0 / 3.0 * M_PI * a * b * c;
  m.mass = density * m.volume;
  m.inertia[0] = m.mass * (b * b + c * c) / 5;
  m.inertia[1] = m.mass * (a * a + c * c) / 5;
  m.inertia[2] = m.mass * (a * a + b * b) / 5;
  m.bounding_radius = std::fmax(a, std::fmax(b, c));
  return m;
}

}  // namespace tumbler
