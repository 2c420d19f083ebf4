#include "analysis/frame_measures.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <limits>

#include "analysis/axial_segregation.hpp"

namespace tumbler::analysis {

std::optional<Vec3d> gravity_from_scene(const std::string& text) {
  if (text.empty()) return std::nullopt;
  try {
    const toml::table t = toml::parse(text);
    const toml::array* g = t.at_path("simulation.gravity").as_array();
    if (!g || g->size() != 3) return std::nullopt;
    Vec3d v{};
    for (std::size_t i = 0; i < 3; ++i) {
      const auto x = (*g)[i].value<double>();
      if (!x) return std::nullopt;
      v[i] = *x;
    }
    if (v[0] == 0 && v[1] == 0 && v[2] == 0) return std::nullopt;
    return v;
  } catch (...) {
    return std::nullopt;
  }
}

LaceyOptions lacey_cells_for_bed(const std::vector<Vec3d>& pos, const std::vector<std::int32_t>& sp,
                                 const std::vector<double>& volumes, int small, int large, const DrumGeometry& drum,
                                 const Vec3d& gravity) {
  // Sized for ~30 particles of a bed packed at 0.6; a looser bed (fewer per occupied cell) gets
  // coarser cells, halving up to four times.
  double solid = 0;
  for (std::size_t i = 0; i < sp.size(); ++i) solid += volumes[sp[i]];
  LaceyOptions o = lacey_auto_cells(drum, pos.size(), solid);
  for (int tries = 0; tries < 4; ++tries) {
    const LaceyIndex trial = lacey_index(pos, sp, small, large, drum, gravity, o);
    if (trial.cells > 0 && trial.mean_per_cell >= 2.0 * o.min_particles) break;
    if (o.axial_cells == 1 && o.cross_cells == 1) break;
    o.axial_cells = std::max(1, o.axial_cells / 2);
    o.cross_cells = std::max(1, o.cross_cells / 2);
  }
  return o;
}

FrameMeasures measure_frame(const std::vector<Vec3d>& pos, const std::vector<Vec3d>& vel,
                            const std::vector<std::int32_t>& sp, const std::vector<double>& masses, int small,
                            int large, const DrumGeometry& drum, const Vec3d& gravity,
                            const FrameMeasureOptions& opt) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const bool pair = small >= 0 && large >= 0 && small != large;
  FrameMeasures m{};
  for (std::size_t i = 0; i < vel.size() && i < sp.size(); ++i)
    m.kinetic_energy += 0.5 * masses[sp[i]] * (vel[i][0] * vel[i][0] + vel[i][1] * vel[i][1] + vel[i][2] * vel[i][2]);
  m.angle_deg = free_surface_angle(pos, sp, -1, drum, gravity, opt.free_surface).angle_deg;
  m.axial_ratio = pair ? axial_segregation(pos, sp, small, drum, opt.axial_bins).ratio : kNaN;
  m.radial_index =
      pair ? radial_segregation_index(pos, sp, small, large, drum, gravity, opt.radial_segregation).index : kNaN;
  m.lacey = pair ? lacey_index(pos, sp, small, large, drum, gravity, opt.lacey).index : kNaN;
  return m;
}

}  // namespace tumbler::analysis
