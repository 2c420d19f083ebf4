// Insertion like LIGGGHTS's insert/pack: particles of several species placed at random, without
// overlap, in a box or cylinder, in batches. Host-side (rare, O(batch) with a hash grid).
#pragma once

#include <cstdint>
#include <vector>

#include "core/scene.hpp"

namespace tumbler {

// 64-bit state generator (splitmix64): its whole state is one integer, so checkpoints keep it.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
};

// Particle counts per species: counts as given, or mass fractions converted with the species'
// masses (largest-remainder rounding so the total is exact).
std::vector<std::int64_t> species_counts(const Scene& scene, const std::vector<double>& species_mass);

struct PlacedParticle {
  double x[3];
  int species;
};

// Places `todo` (species indices) in the region avoiding `existing` spheres (x, y, z, r) and one
// another; radii per species in bounding_radius; the larger particles first. A particle that finds
// no free spot in max_attempts tries is left out when `partial` (the caller inserts it later) and
// the others still get their tries; otherwise, or when not one particle fits, it throws
// tumbler::Error with the numbers.
std::vector<PlacedParticle> place_particles(const InsertionSpec& ins, const std::vector<int>& todo,
                                            const std::vector<double>& bounding_radius,
                                            const std::vector<std::array<double, 4>>& existing, SplitMix64& rng,
                                            const std::string& where, bool partial = false);

// Volume of the insertion region (m^3).
double region_volume(const RegionSpec& r);

}  // namespace tumbler
