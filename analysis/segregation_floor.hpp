// The random-mixture floor of a segregation measure: its value for the same particles at the same
// places with the small and large labels shuffled over them (the counts kept), many times. Its
// mean is what a mixed bed of these particles reads at its own bin counts, which no finite bed
// goes below; lo and hi bound the central 95% of the draws. A measured value is segregation only
// by what it stands above this band.
#pragma once

#include <vector>

namespace tumbler::analysis {

struct SegregationFloor {
  double mean = 0, lo = 0, hi = 0;
  int draws = 0;
};

// The mean and central 95% (linear quantiles) of the finite values drawn; NaNs when none is.
SegregationFloor floor_of_draws(std::vector<double> values);

}  // namespace tumbler::analysis
