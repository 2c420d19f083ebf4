// What the engine reports to its callers: the model tables in double, the stability guard's
// finding, the statistics of the last step and the energies. Plain host types: the command line,
// the run driver and the I/O include this header, not the stepper.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/scene.hpp"
#include "kernels/physics/contact_params.hpp"

namespace tumbler {

// Host-side description of the species and materials a scene uses, in double.
struct ModelTables {
  std::vector<SpeciesParams<double>> species;
  std::vector<std::vector<PairParams<double>>> pairs;  // [material][material]
  std::vector<std::string> species_names;
  std::vector<std::string> material_names;
};
ModelTables build_model_tables(const Scene& scene);

// Reals a superquadric pair keeps in the contact pool (kernels/forces/superquadric_pair.hpp): 27
// with contact reuse, 4 when every superquadric is an ellipsoid (the multiplier is the whole warm
// start), otherwise 10.
int contact_pool_width(const Scene& scene);

// The speed no particle can reach in a sound run, before the guard's factor: the free fall
// across the vertical extent H of the drum, the insertion region and the finite planes, plus
// the drum's wall speed and the insertion speed, sqrt(2 g H) + omega R + |v_insert|. Without a
// drum (an open scene, where a particle may fall further) the free fall since the start, g t,
// replaces sqrt(2 g H) once it is larger. 0 when nothing sets a speed scale (no gravity, no
// drum, no insertion velocity): the speed check is then off.
double guard_reference_speed(const Scene& scene, double time);

// The stability guard's finding: the first step after which a particle's velocity was
// non-finite, an overlap exceeded numerics.guard_max_overlap, or a particle moved faster than
// numerics.guard_speed_factor reference speeds (guard_reference_speed). Latched: later steps
// leave it as it is until restore().
enum class GuardTrip { None, NonFinite, Speed, Overlap, WallOverlap };
struct GuardReport {
  GuardTrip trip = GuardTrip::None;
  std::int64_t step = -1;      // the step after which it was seen
  double time = 0;
  int nonfinite = 0;           // particles with a non-finite velocity
  double max_speed = 0;        // fastest particle (m/s)
  double speed_limit = 0;      // guard_speed_factor x the reference speed at that time (m/s)
  double overlap_ratio = 0;    // deepest particle-particle overlap / the smaller particle's smallest semi-axis
  double wall_overlap_ratio = 0;  // deepest wall overlap / the particle's smallest semi-axis
  std::vector<std::int64_t> particle_ids;  // the worst particle first, then up to 7 more offenders
};

struct StepReport {
  int contacts = 0;            // particle–particle contacts
  int wall_contacts = 0;
  // Overlaps as fractions of the particle's smallest semi-axis (its radius for a sphere; of the
  // smaller of the two particles for a pair): this step's deepest, and the deepest since the
  // start (or the resume) of the run.
  double max_overlap_ratio = 0;       // particle–particle
  double max_wall_overlap_ratio = 0;  // particle–wall
  double peak_overlap_ratio = 0, peak_wall_overlap_ratio = 0;
  double max_speed = 0;        // m/s
  int nonfinite = 0;           // particles with non-finite velocity after the step
  GuardReport guard;
  std::int64_t rebuilds = 0;   // neighbour-list builds so far
  std::int64_t neighbor_pairs = 0;  // all typed lists together
  std::int64_t pairs_by_type[3] = {0, 0, 0};  // sphere–sphere, sphere–superquadric, superquadric–superquadric
  // Contact history at rebuilds, summed over the run: touching pairs whose state was carried
  // into the new list, and touching pairs whose state was lost (0 unless a pair left the list
  // while touching, which the skin rules out).
  std::int64_t history_carried = 0, history_lost = 0;
  // Superquadric pairs that found the contact pool full (each ran that step cold and without a
  // stored spring; the next step rebuilds with a larger pool).
  std::int64_t pool_overflows = 0;
  // Insertion: particles inserted so far and in all; batches that placed fewer particles than
  // they drew (the rest came with later batches).
  std::int64_t inserted = 0, to_insert = 0, short_batches = 0;
  // Superquadric narrow phase, summed over the run (0 in sphere-only scenes).
  std::int64_t newton_solves = 0, newton_iterations = 0, newton_fallbacks = 0, newton_unconverged = 0;
  // Touching superquadric pairs that carried their last solve instead of solving ([numerics] contact_reuse).
  std::int64_t contact_reuses = 0;
};

// What a rank's exchanges cost so far (kernels/engine/detail/stepper_ranks.hpp).
struct RankTraffic {
  std::int64_t exchanges = 0, rebuilds = 0;
  std::int64_t particles_sent = 0, particles_received = 0;  // migrants, at rebuilds
  double bytes_sent = 0;        // ghosts each step, migrants, pair states and new ghosts at rebuilds
  double message_seconds = 0;   // in the messages (waiting included)
  double pack_seconds = 0;      // packing and unpacking the ghosts
  double reduce_seconds = 0;    // the step's reductions (statistics, the rebuild test)
  double rebuild_seconds = 0;   // whole rebuilds with migration (lists included)
};

// A run's ranks as one rank sees them.
struct RankReport {
  int ranks = 1, rank = 0;
  std::size_t owned = 0, ghosts = 0;  // this rank's
  std::size_t ghosts_total = 0;       // every rank's ghosts
  double imbalance = 0;               // at the last rebuild: the heaviest rank over the mean, minus one
  std::int64_t rebalances = 0;        // decompositions computed (the first included)
  std::string decomposition;          // the cuts
  RankTraffic traffic;                // this rank's
};

struct EnergyReport {
  double kinetic_translational = 0;
  double kinetic_rotational = 0;
  double potential_gravity = 0;  // relative to the origin
  double momentum[3] = {0, 0, 0};
  double angular_momentum[3] = {0, 0, 0};  // about the origin, spin included
};

}  // namespace tumbler
