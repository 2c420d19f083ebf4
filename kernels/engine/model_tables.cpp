#include <cmath>

#include "kernels/physics/restitution.hpp"
#include "core/error.hpp"
#include "kernels/engine/reports.hpp"
#include "kernels/forces/superquadric_pair.hpp"
#include "shapes/mass_properties.hpp"

namespace tumbler {

ModelTables build_model_tables(const Scene& scene) {
  ModelTables t;
  for (const auto& m : scene.materials) t.material_names.push_back(m.name);
  for (const auto& s : scene.species) {
    SpeciesParams<double> p;
    const int mat = scene.material_index(s.material);
    if (mat < 0) throw Error(scene.source_path, "species '" + s.name + "' uses unknown material '" + s.material + "'");
    p.material = mat;
    const double rho = scene.materials[mat].density;
    const MassProperties mp = s.shape == ShapeKind::Sphere
                                  ? sphere_mass_properties(s.radius, rho)
                                  : superquadric_mass_properties(s.semi_axes[0], s.semi_axes[1], s.semi_axes[2], s.n1, s.n2, rho);
    p.shape = s.shape == ShapeKind::Sphere ? kSphere : kSuperquadric;
    if (s.shape == ShapeKind::Sphere) {
      p.a = p.b = p.c = s.radius;
      p.radius = s.radius;
    } else {
      p.a = s.semi_axes[0]; p.b = s.semi_axes[1]; p.c = s.semi_axes[2];
      p.n1 = s.n1; p.n2 = s.n2;
      p.radius = mp.bounding_radius;
    }
    p.mass = mp.mass;
    p.inv_mass = 1.0 / mp.mass;
    for (int k = 0; k < 3; ++k) { p.inertia[k] = mp.inertia[k]; p.inv_inertia[k] = 1.0 / mp.inertia[k]; }
    t.species.push_back(p);
    t.species_names.push_back(s.name);
  }
  const std::size_t nm = scene.materials.size();
  t.pairs.assign(nm, std::vector<PairParams<double>>(nm));
  for (std::size_t a = 0; a < nm; ++a) {
    for (std::size_t b = 0; b < nm; ++b) {
      const InteractionSpec* is = &scene.interaction_default;
      for (const auto& i : scene.interactions) {
        if ((i.material_a == scene.materials[a].name && i.material_b == scene.materials[b].name) ||
            (i.material_b == scene.materials[a].name && i.material_a == scene.materials[b].name))
          is = &i;
      }
      const auto& ma = scene.materials[a];
      const auto& mb = scene.materials[b];
      PairParams<double> p;
      p.youngs_star = effective_youngs(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
      p.shear_star = effective_shear(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
      p.beta = scene.numerics.damping == DampingForm::Exact ? beta_exact(is->restitution) : beta_liggghts(is->restitution);
      p.friction = is->friction;
      p.rolling_friction = is->rolling_friction;
      t.pairs[a][b] = p;
    }
  }
  return t;
}

int contact_pool_width(const Scene& scene) {
  if (scene.numerics.contact_reuse > 0) return kSqPoolWidth;
  for (const SpeciesSpec& sp : scene.species)
    if (sp.shape == ShapeKind::Superquadric && (sp.n1 != 2 || sp.n2 != 2)) return kSqReuse;
  return kSqCompactWidth;
}

}  // namespace tumbler
