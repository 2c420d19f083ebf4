#include <cmath>

#include "shapes/mass_properties.hpp"
#include "shapes/superquadric.hpp"
#include "shapes/superquadric_mass.hpp"

namespace tumbler {

MassProperties superquadric_mass_properties(double a, double b, double c, double n1, double n2, double density) {
  const SuperquadricShape<double> sh{a, b, c, n1, n2};
  const SuperquadricMass sm = superquadric_mass(sh);
  MassProperties m;
  m.volume = sm.volume;
  m.mass = density * sm.volume;
  for (int k = 0; k < 3; ++k) m.inertia[k] = density * sm.inertia[k];
  m.bounding_radius = bounding_radius(sh);
  return m;
}

}  // namespace tumbler
