// Which species is "small" and which "large" for the segregation measures.
#pragma once

#include <string>
#include <vector>

namespace tumbler::analysis {

struct SpeciesRoles {
  int small = -1;  // index into the species table
  int large = -1;
  bool binary() const { return small >= 0 && large >= 0 && small != large; }
};

// small/large < 0: chosen by particle volume (smallest and largest; a tie goes to the lower
// index for small and the higher for large). With fewer than two species there is no pair and
// binary() is false. Throws tumbler::Error for an index outside the table or small == large.
SpeciesRoles species_roles(const std::vector<double>& species_volumes, int small = -1, int large = -1);

}  // namespace tumbler::analysis
