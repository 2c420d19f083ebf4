#include "analysis/angle_of_repose.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include "core/error.hpp"

namespace tumbler::analysis {

namespace {
double quantile(std::vector<double> v, double q) {
  const std::size_t k = static_cast<std::size_t>(std::floor(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}
}  // namespace

FreeSurfaceFit free_surface_angle(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                  int species_filter, const DrumGeometry& drum, const Vec3d& gravity,
                                  const FreeSurfaceOptions& opt) {
  if (positions.size() != species.size()) throw Error("free_surface_angle", "positions and species differ in length");
  if (!(opt.bin_width_fraction > 0)) throw Error("free surface bin width", "must be > 0", "a fraction of R, e.g. 0.05");
  if (!(opt.fit_fraction > 0 && opt.fit_fraction <= 1)) throw Error("free surface fit fraction", "must be in (0, 1]");
  if (opt.top_count < 1) throw Error("free surface top count", "must be >= 1");
  const DrumFrame frame(drum, gravity);
  const double l = frame.drum().length;
  FreeSurfaceFit fit;
  fit.angle_deg = std::numeric_limits<double>::quiet_NaN();

  std::vector<DrumCoordinates> c;
  c.reserve(positions.size());
  std::vector<std::int32_t> sp;
  sp.reserve(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const DrumCoordinates q = frame.coordinates(positions[i]);
    if (q.axial < opt.axial_margin || q.axial > l - opt.axial_margin) continue;
    c.push_back(q);
    sp.push_back(species[i]);
  }
  if (c.size() < 2) return fit;
  std::vector<double> xs(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) xs[i] = c[i].x;
  const double x_lo = quantile(xs, 0.005), x_hi = quantile(xs, 0.995);
  const double mid = 0.5 * (x_lo + x_hi), half = 0.5 * opt.fit_fraction * (x_hi - x_lo);
  if (!(half > 0)) return fit;
  const double w_target = opt.bin_width_fraction * frame.drum().radius;
  const int nb = std::max(1, static_cast<int>(std::lround(2 * half / w_target)));
  const double w = 2 * half / nb;

  // The top_count highest (height, x) per bin: min-heaps on height of size top_count.
  using Top = std::pair<double, double>;
  std::vector<std::vector<Top>> top(nb);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (species_filter >= 0 && sp[i] != species_filter) continue;
    const double u = (c[i].x - (mid - half)) / w;
    if (!(u >= 0 && u < nb)) continue;
    auto& t = top[static_cast<int>(u)];
    const Top e{c[i].y, c[i].x};
    if (static_cast<int>(t.size()) < opt.top_count) {
      t.push_back(e);
      std::push_heap(t.begin(), t.end(), std::greater<>());
    } else if (e.first > t.front().first) {
      std::pop_heap(t.begin(), t.end(), std::greater<>());
      t.back() = e;
      std::push_heap(t.begin(), t.end(), std::greater<>());
    }
  }
  // Each bin's surface point is the mean (x, height) of its top particles: using their own x
  // rather than the bin centre removes the scatter of where in the bin they happen to lie.
  for (int k = 0; k < nb; ++k) {
    if (top[k].empty()) continue;
    double sh = 0, sx = 0;
    for (const Top& e : top[k]) {
      sh += e.first;
      sx += e.second;
    }
    fit.x.push_back(sx / top[k].size());
    fit.height.push_back(sh / top[k].size());
  }
  const std::size_t n = fit.x.size();
  if (static_cast<int>(n) < std::max(2, opt.min_bins)) return fit;
  double mx = 0, mh = 0;
  for (std::size_t k = 0; k < n; ++k) {
    mx += fit.x[k];
    mh += fit.height[k];
  }
  mx /= n;
  mh /= n;
  double sxx = 0, sxh = 0;
  for (std::size_t k = 0; k < n; ++k) {
    sxx += (fit.x[k] - mx) * (fit.x[k] - mx);
    sxh += (fit.x[k] - mx) * (fit.height[k] - mh);
  }
  if (!(sxx > 0)) return fit;
  fit.slope = sxh / sxx;
  fit.intercept = mh - fit.slope * mx;
  fit.angle_deg = std::atan(fit.slope) * 180.0 / M_PI;
  return fit;
}

}  // namespace tumbler::analysis
