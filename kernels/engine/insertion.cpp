#include "kernels/engine/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"

namespace tumbler {

std::vector<std::int64_t> species_counts(const Scene& scene, const std::vector<double>& mass) {
  const std::size_t ns = scene.species.size();
  std::vector<std::int64_t> counts(ns, 0);
  bool fractions = false;
  for (const auto& s : scene.species) fractions = fractions || s.mass_fraction >= 0;
  if (!fractions) {
    for (std::size_t k = 0; k < ns; ++k) counts[k] = std::max<std::int64_t>(0, scene.species[k].count);
    return counts;
  }
  // Mass fractions w_k: N_k ∝ w_k / m_k, scaled to the total count or the total mass.
  std::vector<double> want(ns, 0);
  double per = 0;
  for (std::size_t k = 0; k < ns; ++k) per += scene.species[k].mass_fraction / mass[k];
  for (std::size_t k = 0; k < ns; ++k) {
    const double share = scene.species[k].mass_fraction / mass[k] / per;
    if (scene.insertion.total_count > 0) want[k] = share * double(scene.insertion.total_count);
    else want[k] = scene.insertion.total_mass * scene.species[k].mass_fraction / mass[k];
  }
  std::int64_t total = 0;
  std::vector<std::pair<double, std::size_t>> rem;
  for (std::size_t k = 0; k < ns; ++k) {
    counts[k] = std::int64_t(std::floor(want[k]));
    total += counts[k];
    rem.push_back({want[k] - std::floor(want[k]), k});
  }
  std::int64_t target = scene.insertion.total_count > 0 ? scene.insertion.total_count : std::int64_t(std::llround(
                                                                                            [&] { double s = 0; for (double w : want) s += w; return s; }()));
  std::sort(rem.begin(), rem.end(), [](auto& a, auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  for (std::size_t m = 0; total < target && m < rem.size(); ++m, ++total) counts[rem[m].second] += 1;
  return counts;
}

double region_volume(const RegionSpec& r) {
  if (r.kind == RegionSpec::Kind::Box)
    return std::max(0.0, r.hi[0] - r.lo[0]) * std::max(0.0, r.hi[1] - r.lo[1]) * std::max(0.0, r.hi[2] - r.lo[2]);
  return M_PI * r.radius * r.radius * r.length;
}

namespace {

struct HashGrid {
  double cell;
  std::unordered_map<std::int64_t, std::vector<int>> cells;
  std::vector<std::array<double, 4>> spheres;
  static std::int64_t key(std::int64_t i, std::int64_t j, std::int64_t k) {
    return ((i & 0x1FFFFF) << 42) | ((j & 0x1FFFFF) << 21) | (k & 0x1FFFFF);
  }
  std::int64_t c(double v) const { return std::int64_t(std::floor(v / cell)); }
  void add(const std::array<double, 4>& s) {
    spheres.push_back(s);
    cells[key(c(s[0]), c(s[1]), c(s[2]))].push_back(int(spheres.size() - 1));
  }
  bool overlaps(const std::array<double, 4>& s) const {
    const std::int64_t ci = c(s[0]), cj = c(s[1]), ck = c(s[2]);
    for (std::int64_t a = ci - 1; a <= ci + 1; ++a)
      for (std::int64_t b = cj - 1; b <= cj + 1; ++b)
        for (std::int64_t d = ck - 1; d <= ck + 1; ++d) {
          auto it = cells.find(key(a, b, d));
          if (it == cells.end()) continue;
          for (int m : it->second) {
            const auto& o = spheres[m];
            const double dx = o[0] - s[0], dy = o[1] - s[1], dz = o[2] - s[2], rr = o[3] + s[3];
            if (dx * dx + dy * dy + dz * dz < rr * rr) return true;
          }
        }
    return false;
  }
};

}  // namespace

std::vector<PlacedParticle> place_particles(const InsertionSpec& ins, const std::vector<int>& todo,
                                            const std::vector<double>& radius,
                                            const std::vector<std::array<double, 4>>& existing, SplitMix64& rng,
                                            const std::string& where, bool partial) {
  double rmax = 0;
  for (double r : radius) rmax = std::max(rmax, r);
  HashGrid grid{2 * rmax, {}, {}};
  for (const auto& e : existing) grid.add(e);
  // Larger particles first: they are the hard ones to fit.
  std::vector<int> order(todo);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return radius[a] > radius[b]; });
  const RegionSpec& r = ins.region;
  // Orthonormal frame of a cylinder region.
  double ax[3] = {r.axis[0], r.axis[1], r.axis[2]};
  const double an = std::sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
  for (double& v : ax) v /= (an > 0 ? an : 1);
  double e1[3] = {1, 0, 0};
  if (std::fabs(ax[0]) > 0.9) { e1[0] = 0; e1[1] = 1; }
  const double d1 = e1[0] * ax[0] + e1[1] * ax[1] + e1[2] * ax[2];
  for (int k = 0; k < 3; ++k) e1[k] -= d1 * ax[k];
  const double n1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  for (double& v : e1) v /= n1;
  const double e2[3] = {ax[1] * e1[2] - ax[2] * e1[1], ax[2] * e1[0] - ax[0] * e1[2], ax[0] * e1[1] - ax[1] * e1[0]};

  std::vector<PlacedParticle> out;
  out.reserve(order.size());
  double placed_volume = 0;
  std::size_t left_out = 0;
  double first_failed_radius = 0;
  for (int s : order) {
    const double rs = radius[s];
    bool ok = false;
    for (int attempt = 0; attempt < ins.max_attempts && !ok; ++attempt) {
      std::array<double, 4> c{0, 0, 0, rs};
      if (r.kind == RegionSpec::Kind::Box) {
        for (int k = 0; k < 3; ++k) {
          const double lo = r.lo[k] + rs, hi = r.hi[k] - rs;
          c[k] = hi > lo ? lo + (hi - lo) * rng.uniform() : 0.5 * (r.lo[k] + r.hi[k]);
        }
      } else {
        const double rr = std::max(0.0, r.radius - rs) * std::sqrt(rng.uniform());
        const double th = 2 * M_PI * rng.uniform();
        const double h = std::max(0.0, r.length - 2 * rs) * (rng.uniform() - 0.5);
        for (int k = 0; k < 3; ++k)
          c[k] = r.center[k] + rr * (std::cos(th) * e1[k] + std::sin(th) * e2[k]) + h * ax[k];
      }
      if (!grid.overlaps(c)) {
        grid.add(c);
        out.push_back({{c[0], c[1], c[2]}, s});
        placed_volume += 4.0 / 3.0 * M_PI * rs * rs * rs;
        ok = true;
      }
    }
    if (!ok && partial) {
      if (left_out++ == 0) first_failed_radius = rs;
      continue;
    }
    if (!ok) {
      double batch_volume = 0;
      for (int t : todo) batch_volume += 4.0 / 3.0 * M_PI * radius[t] * radius[t] * radius[t];
      const double v = region_volume(r);
      std::ostringstream m;
      // Where the centres of particles of this size can go: the region shrunk by their radius.
      double centres = 0;
      if (r.kind == RegionSpec::Kind::Box) {
        centres = 1;
        for (int k = 0; k < 3; ++k) centres *= std::max(0.0, r.hi[k] - r.lo[k] - 2 * rs);
      } else {
        centres = M_PI * std::pow(std::max(0.0, r.radius - rs), 2) * std::max(0.0, r.length - 2 * rs);
      }
      m << "the insertion region cannot hold this batch: placed " << out.size() << " of " << todo.size()
        << " particles (" << existing.size() << " already present) before a particle of bounding radius " << rs
        << " m found no free spot in " << ins.max_attempts << " random tries; region volume " << v
        << " m^3 (" << centres << " m^3 for the centres of particles of that radius), batch volume of bounding spheres "
        << batch_volume << " m^3 (fill fraction " << batch_volume / v << ")";
      throw Error(where, m.str(),
                  "random insertion reaches fill fractions of about 0.3; use a larger region, smaller batches "
                  "(insertion.batch_size with insertion.every_steps so earlier batches fall away), or more max_attempts");
    }
  }
  if (partial && out.empty() && !order.empty()) {
    std::ostringstream m;
    m << "the insertion region is full: not one of " << order.size() << " particles (" << existing.size()
      << " already present) found a free spot in " << ins.max_attempts << " random tries (the first of bounding radius "
      << first_failed_radius << " m)";
    throw Error(where, m.str(),
                "an insertion region the earlier particles have left (above the bed), a longer insertion.every_steps so "
                "that they fall away first, or fewer particles");
  }
  return out;
}

}  // namespace tumbler
