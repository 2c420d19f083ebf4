// How a run's particles are divided among its ranks: recursive coordinate bisection (RCB) of
// the particles weighted by their cost. Each rank owns an axis-aligned box (the outer faces at
// infinity, so every point has one owner); the boxes tile space. A cut goes across the longest
// extent of the particles it divides, at the weighted median that gives each side its share of
// the ranks: a long drum is cut along its axis, a short one across it too. Host code: every rank
// computes the same boxes from the same gathered points, so no rank has to be told them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tumbler {

struct RankBox {
  std::array<double, 3> lo{}, hi{};  // [lo, hi) per axis; +-infinity at the outside
  bool contains(const double* x) const {
    for (int d = 0; d < 3; ++d)
      if (!(x[d] >= lo[std::size_t(d)] && x[d] < hi[std::size_t(d)])) return false;
    return true;
  }
  // Euclidean distance from x to the box (0 inside).
  double distance(const double* x) const;
};

struct Decomposition {
  std::vector<RankBox> boxes;  // one per rank; empty: not yet decomposed
  bool empty() const { return boxes.empty(); }
  int ranks() const { return int(boxes.size()); }
  int owner_of(const double* x) const;
  // "x | y" cuts in order, for logs: each cut's axis and position.
  std::string describe() const;
  std::vector<std::string> cuts;
};

// RCB of n points (xyz: 3 per point, w: one weight each) into `parts` boxes.
Decomposition bisect(const std::vector<double>& xyz, const std::vector<double>& w, int parts);

// The imbalance of per-rank weights: the heaviest over the mean, minus one (0: even).
double imbalance(const std::vector<double>& rank_weights);

// Where a decomposition is recomputed: at a rebuild whose imbalance exceeds this bound (10%:
// a rank 10% heavier than the mean makes the others wait 10% of a step; RCB of 50k points
// costs less than one step).
constexpr double kRebalanceBound = 0.10;

// A superquadric's cost in sphere pairs (the T13 measurements: one costs 5.6 to 7.9 spheres on
// the drum scenes; docs/performance.md), the weight RCB gives it.
constexpr double kSuperquadricWeight = 6.0;

}  // namespace tumbler
