// A batch: ensemble members run as one particle store through one set of kernels (one launch per
// stage for all of them), each member as it would run alone.
//
// How members stay apart and stay themselves (docs/architecture.md, "Batches"):
//  - A member's species and materials are its own rows of the batch's tables (member m's species
//    s is row m S + s, its material k is m K + k, so a particle's member is its material / K), and
//    a pair or a wall reads the member's coefficients with no test.
//  - Each member bins into the grid it would have alone, stacked along z with one empty layer
//    between members (kernels/search/binning.hpp, MemberGrid): no list ever pairs two members,
//    and a member's particles keep the order and the lists they have alone.
//  - Rebuilds are per member: the closing pass flags the members whose particles moved half the
//    skin. A rebuild that one member needs rebuilds the others from their last build positions,
//    which gives back the lists and order they already had, so each member's rebuild steps are
//    its own.
//  - Insertion, the drum's turn and the stability guard are per member; a member the guard stops
//    leaves the store at the next rebuild while the others go on.
// So on Serial a member's trajectory is bit for bit the one it has alone
// (tests/kernels/test_batch.cpp). Members must agree on what the kernels share: the time step,
// gravity, precision, the neighbour skin and cell size (from the largest and smallest particle),
// the drum's, planes' and meshes' geometry and motion, and the numerics (mesh walls are shared, each
// member touching them with its own materials); periodic boxes are not batched.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/scene.hpp"
#include "kernels/engine/insertion_plan.hpp"
#include "kernels/engine/reports.hpp"

namespace tumbler {

struct BatchMembers {
  int count = 0;  // 0: not a batch
  int species_per_member = 0, materials_per_member = 0;
  std::vector<Scene> scenes;
  std::vector<ModelTables> tables;
  std::vector<InsertionPlan> plans;
  std::vector<std::int64_t> id_base, next_id;  // member m's ids are id_base[m] + its ids alone
  std::vector<std::int64_t> size;              // particles in the store
  std::vector<char> due;                       // host-side rebuild requests (insertion)
  std::vector<char> stopped;                   // stopped by the guard
  std::vector<double> omega, angle;            // the drum's angular velocity now, its angle
  std::vector<GuardReport> trips;              // why a stopped member stopped
  double lowest_limit = -1;                    // the guard's lowest speed limit when last computed
  bool enabled() const { return count > 0; }
  int member_of_species(int s) const { return s / species_per_member; }
};

// The members' tables as one: member m's species rows m S.., its materials m K.. (pairs between
// two members' materials are never read and stay zero). Names are the members' own.
ModelTables merge_member_tables(const std::vector<ModelTables>& members);

// Throws tumbler::Error naming the first thing the members do not share that a batch needs
// shared (above), with the member and why. skin and cell size: each member's, as the engine
// computes them alone.
void check_batch_members(const std::vector<Scene>& members, const std::vector<double>& skins, const std::vector<double>& cells);

}  // namespace tumbler
