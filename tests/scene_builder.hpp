// Scenes built in code for tests: one material, sphere species, optional floor.
#pragma once

#include "core/scene.hpp"

namespace tumbler::test {

inline Scene basic_scene(double youngs = 1e7, double restitution = 0.5, double friction = 0.5, double dt = 1e-6) {
  Scene s;
  s.source_path = "<test>";
  s.simulation.dt = dt;
  s.simulation.end_time = 1;
  s.simulation.gravity = {0, 0, -9.81};
  MaterialSpec m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = youngs;
  m.poisson_ratio = 0.25;
  s.materials.push_back(m);
  s.interaction_default.restitution = restitution;
  s.interaction_default.friction = friction;
  s.insertion.total_count = 0;
  return s;
}

inline SpeciesSpec sphere_species(const std::string& name, double radius, std::int64_t count = 0) {
  SpeciesSpec sp;
  sp.name = name;
  sp.shape = ShapeKind::Sphere;
  sp.radius = radius;
  sp.material = "glass";
  sp.count = count;
  return sp;
}

// A superquadric species of semi-axes a, b, c and blockiness n1 = n2 = n (2: an ellipsoid).
inline SpeciesSpec superquadric_species(const std::string& name, double a, double b, double c, double n = 2) {
  SpeciesSpec s;
  s.name = name;
  s.shape = ShapeKind::Superquadric;
  s.semi_axes = {a, b, c};
  s.n1 = s.n2 = n;
  s.material = "glass";
  s.count = 0;
  return s;
}

inline PlaneSpec floor_plane(double z = 0) {
  PlaneSpec p;
  p.name = "floor";
  p.point = {0, 0, z};
  p.normal = {0, 0, 1};
  p.material = "glass";
  return p;
}

}  // namespace tumbler::test
