// Checkpoints: the complete RunState in one HDF5 file, written atomically and read back
// bit-exactly (doubles as IEEE binary64, integers as 64-bit, strings as their bytes).
//
// Layout (format "tumbler-checkpoint", version 1):
//   /                 attributes format (string), version (int32), checksum (uint64: FNV-1a
//                     over every field, checked on read)
//   /state            attributes step, time, drum_angle, next_id, inserted, rng_state,
//                     frames_written, next_frame_time, next_checkpoint_time, newton_fallbacks,
//                     precision; datasets inserted_per_species (int64), scene_text (uint8 bytes)
//   /particles        attribute n; datasets x, v, omega (n x 3), q (n x 4), species (int32),
//                     id (int64), build_positions, forces, torques (flat double)
//   /history          attribute width; datasets owner_id, partner_id (int64), values (double)
#pragma once

#include <string>

#include "core/state.hpp"

namespace tumbler::io {

inline constexpr int kCheckpointVersion = 1;

// Writes `path + ".tmp"`, flushes, closes and fsyncs it, then renames it over `path`: a crash
// at any moment leaves either the old checkpoint or the new one, never a partial file. A stale
// `.tmp` from an earlier crash is overwritten.
void write_checkpoint(const std::string& path, const RunState& state);

// Reads a checkpoint. Throws tumbler::Error for a missing file, a file that is not HDF5 or not
// a Tumbler checkpoint, a format version other than kCheckpointVersion, a missing or
// ill-shaped object, or a checksum mismatch (corruption).
RunState read_checkpoint(const std::string& path);

}  // namespace tumbler::io
