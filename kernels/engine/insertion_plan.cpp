#include "kernels/engine/insertion_plan.hpp"

#include <algorithm>
#include <cmath>

namespace tumbler {

InsertionPlan::InsertionPlan(const Scene& scene, const ModelTables& tables) {
  std::vector<double> masses;
  for (const auto& s : tables.species) masses.push_back(s.mass);
  to_insert = species_counts(scene, masses);
  inserted_per_species.assign(tables.species.size(), 0);
  total = 0;
  for (auto c : to_insert) total += c;
  rng.state = scene.simulation.seed;
}

NewParticles InsertionPlan::next_batch(const Scene& scene, const ModelTables& tables, const std::vector<std::array<double, 4>>& existing) {
  NewParticles out;
  if (done()) return out;
  const std::int64_t remaining = total - inserted;
  const std::int64_t batch = scene.insertion.batch_size > 0 ? std::min(scene.insertion.batch_size, remaining) : remaining;
  // Draw the batch's species from what is left, without replacement, so every batch is a mix.
  std::vector<std::int64_t> left(to_insert.size());
  for (std::size_t k = 0; k < left.size(); ++k) left[k] = to_insert[k] - inserted_per_species[k];
  std::vector<int> todo;
  todo.reserve(std::size_t(batch));
  std::int64_t pool = remaining;
  for (std::int64_t m = 0; m < batch; ++m) {
    std::int64_t pick = std::int64_t(rng.uniform() * double(pool));
    std::size_t k = 0;
    while (pick >= left[k]) { pick -= left[k]; ++k; }
    todo.push_back(int(k));
    left[k] -= 1;
    pool -= 1;
  }
  // Particles that grow in place are placed at their start size and mass.
  const double s0 = scene.insertion.growth_scale(0.0);
  std::vector<double> radii;
  for (const auto& s : tables.species) radii.push_back(s.radius * s0);
  // Batched insertion places what fits; the rest stays in the count still to insert and comes
  // with the next batches (every_steps later). A single batch (batch_size = 0) must fit at once.
  const bool partial = scene.insertion.batch_size > 0;
  const auto placed = place_particles(scene.insertion, todo, radii, existing, rng, scene.source_path + " [insertion]", partial);
  if (placed.size() < todo.size()) short_batches += 1;
  const auto& g = scene.simulation.gravity;
  for (const PlacedParticle& pp : placed) {
    const double mass = tables.species[std::size_t(pp.species)].mass * s0 * s0 * s0;
    const double f[3] = {mass * g[0], mass * g[1], mass * g[2]};
    out.add(pp.species, pp.x, scene.insertion.velocity.data(), f);
  }
  // Superquadrics start with uniformly random orientations (Shoemake's method), drawn after the
  // positions, in placement order.
  for (std::size_t k = 0; k < placed.size(); ++k) {
    if (tables.species[std::size_t(placed[k].species)].shape != kSuperquadric) continue;
    const double u1 = rng.uniform(), u2 = 2 * M_PI * rng.uniform(), u3 = 2 * M_PI * rng.uniform();
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    double* q = &out.q[4 * k];
    q[0] = a * std::sin(u2); q[1] = a * std::cos(u2); q[2] = b * std::sin(u3); q[3] = b * std::cos(u3);
  }
  for (const auto& pp : placed) inserted_per_species[std::size_t(pp.species)] += 1;
  inserted += std::int64_t(placed.size());
  return out;
}

}  // namespace tumbler
