// Where insertion stands: how many particles of each species are still to come, the generator
// that places them, and the next batch as new rows (kernels/engine/particle_entry.hpp). Host-side;
// the stepper appends what it returns. Checkpoints keep counts and the generator's state.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/scene.hpp"
#include "kernels/engine/insertion.hpp"
#include "kernels/engine/particle_entry.hpp"
#include "kernels/engine/reports.hpp"

namespace tumbler {

struct InsertionPlan {
  std::vector<std::int64_t> to_insert, inserted_per_species;  // per species
  std::int64_t total = 0, inserted = 0, short_batches = 0;
  SplitMix64 rng{0};

  InsertionPlan() = default;
  InsertionPlan(const Scene& scene, const ModelTables& tables);
  bool done() const { return inserted >= total; }
  // Whether a batch is due before step `step` (the first batch comes with set-up).
  bool due(const Scene& scene, std::int64_t step) const {
    return scene.insertion.every_steps > 0 && step > 0 && step % scene.insertion.every_steps == 0 && !done();
  }
  // The next batch, placed clear of `existing` spheres (x, y, z, bounding radius): species drawn
  // without replacement from what is left, positions from the region, uniformly random
  // orientations for superquadrics (Shoemake's method), gravity as the first half-kick's force.
  // Counts the batch as inserted.
  NewParticles next_batch(const Scene& scene, const ModelTables& tables, const std::vector<std::array<double, 4>>& existing);
};

}  // namespace tumbler
