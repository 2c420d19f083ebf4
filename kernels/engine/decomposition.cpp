#include "kernels/engine/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.hpp"

namespace tumbler {

double RankBox::distance(const double* x) const {
  double d2 = 0;
  for (int d = 0; d < 3; ++d) {
    const double e = x[d] < lo[std::size_t(d)] ? lo[std::size_t(d)] - x[d] : x[d] >= hi[std::size_t(d)] ? x[d] - hi[std::size_t(d)] : 0.0;
    d2 += e * e;
  }
  return std::sqrt(d2);
}

int Decomposition::owner_of(const double* x) const {
  for (std::size_t r = 0; r < boxes.size(); ++r)
    if (boxes[r].contains(x)) return int(r);
  // Not finite: the first rank keeps it (the stability guard reports it).
  return 0;
}

std::string Decomposition::describe() const {
  std::string s;
  for (const auto& c : cuts) s += (s.empty() ? "" : ", ") + c;
  return s.empty() ? "one box" : s;
}

namespace {

void split(const std::vector<double>& xyz, const std::vector<double>& w, std::vector<int>& idx, std::size_t b, std::size_t e, int parts, int first,
           RankBox box, Decomposition& out) {
  if (parts == 1) {
    out.boxes[std::size_t(first)] = box;
    return;
  }
  const int left = parts / 2;
  // The longest extent of these points (of the box where they are too few to say).
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) { lo[d] = std::numeric_limits<double>::infinity(); hi[d] = -lo[d]; }
  for (std::size_t k = b; k < e; ++k)
    for (int d = 0; d < 3; ++d) {
      const double v = xyz[3 * std::size_t(idx[k]) + std::size_t(d)];
      if (std::isfinite(v)) { lo[d] = std::min(lo[d], v); hi[d] = std::max(hi[d], v); }
    }
  int axis = 0;
  double best = -1;
  for (int d = 0; d < 3; ++d) {
    const double ext = hi[d] >= lo[d] ? hi[d] - lo[d] : 0.0;
    if (ext > best) { best = ext; axis = d; }
  }
  std::sort(idx.begin() + std::ptrdiff_t(b), idx.begin() + std::ptrdiff_t(e), [&](int p, int q) {
    const double a = xyz[3 * std::size_t(p) + std::size_t(axis)], c = xyz[3 * std::size_t(q) + std::size_t(axis)];
    return a < c || (a == c && p < q);
  });
  double total = 0;
  for (std::size_t k = b; k < e; ++k) total += w[std::size_t(idx[k])];
  const double target = total * double(left) / double(parts);
  std::size_t m = b;
  double acc = 0;
  while (m < e && acc + 0.5 * w[std::size_t(idx[m])] < target) acc += w[std::size_t(idx[m++])];
  double cut;
  auto coord = [&](std::size_t k) { return xyz[3 * std::size_t(idx[k]) + std::size_t(axis)]; };
  if (e == b) cut = std::isfinite(box.lo[std::size_t(axis)]) && std::isfinite(box.hi[std::size_t(axis)]) ? 0.5 * (box.lo[std::size_t(axis)] + box.hi[std::size_t(axis)]) : 0.0;
  else if (m == b) cut = coord(b);
  else if (m == e) cut = std::nextafter(coord(e - 1), std::numeric_limits<double>::infinity());
  else cut = 0.5 * (coord(m - 1) + coord(m));
  if (!(cut > coord(m > b ? m - 1 : b)) && m > b && m < e) cut = coord(m);  // equal coordinates: the cut at the next one
  static const char* names = "xyz";
  out.cuts.push_back(std::string(1, names[axis]) + " = " + std::to_string(cut));
  RankBox lb = box, rb = box;
  lb.hi[std::size_t(axis)] = cut;
  rb.lo[std::size_t(axis)] = cut;
  split(xyz, w, idx, b, m, left, first, lb, out);
  split(xyz, w, idx, m, e, parts - left, first + left, rb, out);
}

}  // namespace

Decomposition bisect(const std::vector<double>& xyz, const std::vector<double>& w, int parts) {
  if (parts < 1) throw Error("decomposition", "needs at least one rank");
  if (xyz.size() != 3 * w.size()) throw Error("decomposition", "positions and weights differ in length");
  Decomposition d;
  d.boxes.resize(std::size_t(parts));
  std::vector<int> idx(w.size());
  std::iota(idx.begin(), idx.end(), 0);
  RankBox all;
  for (int a = 0; a < 3; ++a) {
    all.lo[std::size_t(a)] = -std::numeric_limits<double>::infinity();
    all.hi[std::size_t(a)] = std::numeric_limits<double>::infinity();
  }
  split(xyz, w, idx, 0, idx.size(), parts, 0, all, d);
  return d;
}

double imbalance(const std::vector<double>& rank_weights) {
  if (rank_weights.empty()) return 0;
  double sum = 0, mx = 0;
  for (double v : rank_weights) { sum += v; mx = std::max(mx, v); }
  const double mean = sum / double(rank_weights.size());
  return mean > 0 ? mx / mean - 1.0 : 0.0;
}

}  // namespace tumbler
