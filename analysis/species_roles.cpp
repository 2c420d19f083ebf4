#include "analysis/species_roles.hpp"

#include "core/error.hpp"

namespace tumbler::analysis {

SpeciesRoles species_roles(const std::vector<double>& volumes, int small, int large) {
  const int s = static_cast<int>(volumes.size());
  const std::string valid = "0 to " + std::to_string(s - 1) + ", or -1 to choose by volume";
  if (small >= s)
    throw Error("small species", "index " + std::to_string(small) + " is not in the species table", valid);
  if (large >= s)
    throw Error("large species", "index " + std::to_string(large) + " is not in the species table", valid);
  SpeciesRoles r;
  if (s < 2) return r;
  if (small < 0) {
    small = large == 0 ? 1 : 0;
    for (int i = 0; i < s; ++i)
      if (i != large && volumes[i] < volumes[small]) small = i;
  }
  if (large < 0) {
    large = small == 0 ? 1 : 0;
    for (int i = 0; i < s; ++i)
      if (i != small && volumes[i] >= volumes[large]) large = i;
  }
  if (small == large)
    throw Error("small and large species", "are the same species " + std::to_string(small), "two different species");
  r.small = small;
  r.large = large;
  return r;
}

}  // namespace tumbler::analysis
