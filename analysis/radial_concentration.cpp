#include "analysis/radial_concentration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace tumbler::analysis {

namespace {
// r of every small or large particle, clipped to R; role 0 small, 1 large.
void radii_of(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species, int small, int large,
              const DrumFrame& frame, RadialOrigin origin, std::vector<double>& r, std::vector<int>& role) {
  if (positions.size() != species.size()) throw Error("radial concentration", "positions and species differ in length");
  const auto c = frame.coordinates(positions);
  double x0 = 0, y0 = 0;
  if (origin == RadialOrigin::BedCentre && !c.empty()) {
    for (const auto& q : c) {
      x0 += q.x;
      y0 += q.y;
    }
    x0 /= c.size();
    y0 /= c.size();
  }
  const double R = frame.drum().radius;
  r.clear();
  role.clear();
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (species[i] != small && species[i] != large) continue;
    r.push_back(std::min(R, std::hypot(c[i].x - x0, c[i].y - y0)));
    role.push_back(species[i] == small ? 0 : 1);
  }
}
}  // namespace

std::vector<AnnulusConcentration> concentration_at_radii(const std::vector<Vec3d>& positions,
                                                         const std::vector<std::int32_t>& species, int small_species,
                                                         int large_species, const DrumGeometry& drum,
                                                         const Vec3d& gravity,
                                                         const std::vector<double>& radii_fractions,
                                                         const RadialConcentrationOptions& opt) {
  if (!(opt.annulus_width_fraction > 0)) throw Error("annulus width", "must be > 0", "a fraction of R, e.g. 0.1");
  const DrumFrame frame(drum, gravity);
  const double R = frame.drum().radius;
  std::vector<double> r;
  std::vector<int> role;
  radii_of(positions, species, small_species, large_species, frame, opt.origin, r, role);
  std::vector<AnnulusConcentration> out;
  for (double f : radii_fractions) {
    if (!(f >= 0 && f <= 1)) throw Error("concentration radius", "r/R = " + std::to_string(f), "0 <= r/R <= 1");
    AnnulusConcentration a;
    a.radius = f * R;
    const double hw = 0.5 * opt.annulus_width_fraction * R;
    a.r_inner = std::max(0.0, a.radius - hw);
    a.r_outer = std::min(R, a.radius + hw);
    a.area = M_PI * (a.r_outer * a.r_outer - a.r_inner * a.r_inner);
    for (std::size_t i = 0; i < r.size(); ++i) {
      // Half-open [inner, outer), except that the outer wall R belongs to the outermost annulus.
      const bool in = r[i] >= a.r_inner && (r[i] < a.r_outer || (a.r_outer >= R && r[i] <= R));
      if (in) (role[i] == 0 ? a.small_count : a.large_count) += 1;
    }
    a.small_per_area = a.small_count / a.area;
    a.large_per_area = a.large_count / a.area;
    const int n = a.small_count + a.large_count;
    a.small_fraction = n > 0 ? double(a.small_count) / n : std::numeric_limits<double>::quiet_NaN();
    out.push_back(a);
  }
  return out;
}

RadialDistribution radial_distribution(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species,
                                       int small_species, int large_species, const DrumGeometry& drum,
                                       const Vec3d& gravity, int bins, RadialOrigin origin) {
  if (bins < 1) throw Error("radial distribution bins", "is " + std::to_string(bins), ">= 1");
  const DrumFrame frame(drum, gravity);
  const double R = frame.drum().radius;
  std::vector<double> r;
  std::vector<int> role;
  radii_of(positions, species, small_species, large_species, frame, origin, r, role);
  RadialDistribution d;
  d.edges.resize(bins + 1);
  for (int k = 0; k <= bins; ++k) d.edges[k] = R * k / bins;
  d.small_count.assign(bins, 0);
  d.large_count.assign(bins, 0);
  for (std::size_t i = 0; i < r.size(); ++i) {
    const int k = std::min(bins - 1, static_cast<int>(r[i] / R * bins));
    (role[i] == 0 ? d.small_count : d.large_count)[k] += 1;
  }
  d.small_per_area.resize(bins);
  d.large_per_area.resize(bins);
  for (int k = 0; k < bins; ++k) {
    const double area = M_PI * (d.edges[k + 1] * d.edges[k + 1] - d.edges[k] * d.edges[k]);
    d.small_per_area[k] = d.small_count[k] / area;
    d.large_per_area[k] = d.large_count[k] / area;
  }
  return d;
}

}  // namespace tumbler::analysis
