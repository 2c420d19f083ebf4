#include "analysis/segregation_floor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tumbler::analysis {

SegregationFloor floor_of_draws(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }), values.end());
  SegregationFloor f;
  if (values.empty()) {
    f.mean = f.lo = f.hi = std::numeric_limits<double>::quiet_NaN();
    return f;
  }
  std::sort(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += v;
  f.draws = int(values.size());
  f.mean = sum / double(values.size());
  auto quantile = [&](double q) {
    const double at = q * double(values.size() - 1);
    const std::size_t k = std::size_t(at);
    const double w = at - double(k);
    return k + 1 < values.size() ? (1 - w) * values[k] + w * values[k + 1] : values[k];
  };
  f.lo = quantile(0.025);
  f.hi = quantile(0.975);
  return f;
}

}  // namespace tumbler::analysis
