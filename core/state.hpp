// The complete, host-side state of a run: what a checkpoint holds and what resume restores.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace tumbler {

// Contact history, flattened: one entry per open contact (owner id < partner id for
// particle pairs; partner = -1 - wall_index for particle-wall contacts), `width` reals each.
struct HostContactHistory {
  int width = 0;                        // reals per contact (model-dependent)
  std::vector<std::int64_t> owner_id;   // persistent particle id
  std::vector<std::int64_t> partner_id; // persistent particle id, or -1 - wall index
  std::vector<double> values;           // owner_id.size() * width
};

struct RunState {
  std::int64_t step = 0;
  double time = 0;
  double drum_angle = 0;            // accumulated rotation of the drum (rad)
  std::int64_t next_id = 0;         // next persistent id to hand out
  std::int64_t inserted = 0;        // particles inserted so far
  std::vector<std::int64_t> inserted_per_species;
  std::uint64_t rng_state = 0;      // insertion RNG state (host)
  std::int64_t frames_written = 0;  // trajectory frames already written
  double next_frame_time = 0;
  double next_checkpoint_time = 0;
  std::int64_t newton_fallbacks = 0;  // superquadric contacts that fell back to the robust path
  HostParticles particles;
  // Positions at the last neighbour-list build (N x 3, row-major, particle order as in
  // `particles`): resume rebuilds the very same list, so a resumed run on Serial is bitwise
  // identical to an uninterrupted one.
  std::vector<double> build_positions;
  std::vector<double> forces;   // N x 3 force at the end of the last step (velocity Verlet needs it)
  std::vector<double> torques;  // N x 3
  HostContactHistory history;
  std::string scene_text;           // the scene the run was started with (checked on resume)
  std::string precision;            // "double" or "float"
};

}  // namespace tumbler
