#include "analysis/lacey_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace tumbler::analysis {

LaceyIndex lacey_index(const std::vector<Vec3d>& positions, const std::vector<std::int32_t>& species, int small_species,
                       int large_species, const DrumGeometry& drum, const Vec3d& gravity, const LaceyOptions& opt) {
  if (positions.size() != species.size()) throw Error("lacey_index", "positions and species differ in length");
  if (opt.axial_cells < 1 || opt.cross_cells < 1) throw Error("Lacey cells", "must be >= 1 in each direction");
  const DrumFrame frame(drum, gravity);
  const double R = frame.drum().radius, l = frame.drum().length;
  const int na = opt.axial_cells, nc = opt.cross_cells;
  const std::size_t cells = std::size_t(na) * nc * nc;
  std::vector<double> n(cells, 0.0), s(cells, 0.0);
  auto bin = [](double u, int nb) { return u <= 0 ? 0 : u >= nb ? nb - 1 : static_cast<int>(u); };
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const bool is_s = species[i] == small_species;
    if (!is_s && species[i] != large_species) continue;
    const DrumCoordinates q = frame.coordinates(positions[i]);
    const int ia = axial_bin(q.axial, l, na);
    const int ix = bin((q.x + R) / (2 * R) * nc, nc), iy = bin((q.y + R) / (2 * R) * nc, nc);
    const std::size_t k = (std::size_t(ia) * nc + ix) * nc + iy;
    n[k] += 1;
    if (is_s) s[k] += 1;
  }
  LaceyIndex out;
  out.index = std::numeric_limits<double>::quiet_NaN();
  double total = 0, total_s = 0;
  for (std::size_t k = 0; k < cells; ++k)
    if (n[k] >= opt.min_particles && n[k] > 0) {
      total += n[k];
      total_s += s[k];
      ++out.cells;
    }
  if (out.cells == 0) return out;
  out.p = total_s / total;
  out.mean_per_cell = total / out.cells;
  double ss = 0;
  for (std::size_t k = 0; k < cells; ++k)
    if (n[k] >= opt.min_particles && n[k] > 0) {
      const double d = s[k] / n[k] - out.p;
      ss += n[k] * d * d;
    }
  out.sigma2 = ss / total;
  out.sigma0_2 = out.p * (1 - out.p);
  out.sigmar_2 = out.sigma0_2 / out.mean_per_cell;
  if (out.sigma0_2 > 0 && out.sigma0_2 > out.sigmar_2)
    out.index = (out.sigma0_2 - out.sigma2) / (out.sigma0_2 - out.sigmar_2);
  return out;
}

LaceyOptions lacey_auto_cells(const DrumGeometry& drum, std::size_t n, double solid_volume, int target) {
  LaceyOptions o;
  if (n == 0 || !(solid_volume > 0) || target < 1) return o;
  const double bed_volume = solid_volume / 0.6;
  const double h = std::cbrt(bed_volume * target / double(n));
  o.axial_cells = std::max(1, static_cast<int>(std::lround(drum.length / h)));
  o.cross_cells = std::max(1, static_cast<int>(std::lround(2 * drum.radius / h)));
  o.min_particles = std::max(1, target / 3);
  return o;
}

}  // namespace tumbler::analysis
