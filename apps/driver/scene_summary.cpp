#include "apps/driver/scene_summary.hpp"

#include <algorithm>
#include <cmath>

#include "shapes/mass_properties.hpp"

namespace tumbler::app {

TimeScales time_scales(const Scene& s, const ModelTables& t) {
  TimeScales ts;
  ts.rayleigh = 1e300;
  for (std::size_t k = 0; k < t.species.size(); ++k) {
    const auto& sp = t.species[k];
    const auto& m = s.materials[sp.material];
    const double g = m.youngs_modulus / (2 * (1 + m.poisson_ratio));
    const double r = std::min(sp.a, std::min(sp.b, sp.c));
    const double tr = M_PI * r * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
    if (tr < ts.rayleigh) { ts.rayleigh = tr; ts.rayleigh_species = t.species_names[k]; }
  }
  // Characteristic impact velocity: the drum's wall speed, the insertion velocity, or the
  // free fall across the drum (or insertion region) — whichever is largest.
  double v = 0;
  const double g = std::sqrt(s.simulation.gravity[0] * s.simulation.gravity[0] + s.simulation.gravity[1] * s.simulation.gravity[1] +
                             s.simulation.gravity[2] * s.simulation.gravity[2]);
  if (s.drum.enabled) {
    v = std::max(v, std::fabs(s.drum.angular_velocity) * s.drum.radius);
    v = std::max(v, std::sqrt(2 * g * 2 * s.drum.radius));
  } else {
    const auto& r = s.insertion.region;
    const double h = r.kind == RegionSpec::Kind::Box ? std::fabs(r.hi[2] - r.lo[2]) + std::fabs(r.hi[2]) : 2 * r.radius;
    v = std::max(v, std::sqrt(2 * g * std::max(h, 1e-3)));
  }
  v = std::max(v, std::sqrt(s.insertion.velocity[0] * s.insertion.velocity[0] + s.insertion.velocity[1] * s.insertion.velocity[1] +
                            s.insertion.velocity[2] * s.insertion.velocity[2]));
  for (const auto& p : s.particles)  // given particles: a head-on pair meets at twice the speed
    v = std::max(v, 2 * std::sqrt(p.velocity[0] * p.velocity[0] + p.velocity[1] * p.velocity[1] + p.velocity[2] * p.velocity[2]));
  if (v <= 0) v = 1;
  ts.impact_velocity = v;
  ts.hertz = 1e300;
  auto consider = [&](double mstar, double rstar, double ystar, const std::string& name) {
    const double tc = 2.868 * std::pow(mstar * mstar / (rstar * ystar * ystar * v), 0.2);
    if (tc < ts.hertz) { ts.hertz = tc; ts.hertz_pair = name; }
  };
  for (std::size_t a = 0; a < t.species.size(); ++a) {
    const auto& A = t.species[a];
    const double ra = std::min(A.a, std::min(A.b, A.c));
    for (std::size_t b = a; b < t.species.size(); ++b) {
      const auto& B = t.species[b];
      const double rb = std::min(B.a, std::min(B.b, B.c));
      consider(A.mass * B.mass / (A.mass + B.mass), ra * rb / (ra + rb), t.pairs[A.material][B.material].youngs_star,
               t.species_names[a] + "–" + t.species_names[b]);
    }
    for (std::size_t m = 0; m < t.pairs.size(); ++m)
      consider(A.mass, ra, t.pairs[A.material][m].youngs_star, t.species_names[a] + "–wall(" + t.material_names[m] + ")");
  }
  return ts;
}

StepLimit step_limit(const ModelTables& t) {
  bool sq = false;
  for (const auto& sp : t.species) sq = sq || sp.shape == kSuperquadric;
  const double measured = sq ? kStableStepSuperquadric : kStableStepSphere;
  return {measured, measured / kStepSafetyFactor, sq};
}

double drum_fill_fraction(const Scene& s, const ModelTables& t, const std::vector<std::int64_t>& counts) {
  if (!s.drum.enabled) return 0;
  double v = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) v += double(counts[k]) * t.species[k].mass / s.materials[t.species[k].material].density;
  return v / (M_PI * s.drum.radius * s.drum.radius * s.drum.length);
}

MemoryEstimate memory_estimate(const Scene& s, std::int64_t particles, int threads) {
  const double real = s.simulation.precision == Precision::Double ? 8 : 4;
  bool superquadrics = false;
  double sq_fraction = 0;
  for (const SpeciesSpec& sp : s.species) superquadrics = superquadrics || sp.shape == ShapeKind::Superquadric;
  if (superquadrics) {
    std::int64_t n_sq = 0, n_all = 0;
    for (const SpeciesSpec& sp : s.species) {
      n_all += sp.count;
      if (sp.shape == ShapeKind::Superquadric) n_sq += sp.count;
    }
    sq_fraction = n_all > 0 ? double(n_sq) / double(n_all) : 1.0;
  }
  // Per particle: x, v, omega, f, torque, the build positions and q (22 reals), id and species;
  // the wall springs (9 reals); the reorder's scratch (three doubles and an id); the guard's host
  // copy of the state (13 reals, an id, a species); force copies per thread (6 reals).
  double bytes = 22 * real + 12 + 9 * real + 3 * 8 + 8 + 13 * real + 12 + 6 * real * double(threads);
  // Lists with 25% room. A sphere entry: its partner and its spring, both in two generations (the
  // previous list is kept for the history carry).
  const double room = 1.25;
  bytes += (1 - sq_fraction) * 4 * room * 2 * (4 + 3 * real);
  if (superquadrics) {
    // A superquadric entry: its partner, gap bound (a float) and pool slot in two generations, its
    // owner in one; the pool's values once (a carried pair keeps its slot).
    const int width = contact_pool_width(s);
    bytes += sq_fraction * 10 * room * (2 * (4 + 4 + 4) + 4);
    bytes += sq_fraction * 4.25 * room * width * real;  // ~3 pairs a particle touching or near, and the room
  }
  return {bytes, bytes * double(particles)};
}

}  // namespace tumbler::app

