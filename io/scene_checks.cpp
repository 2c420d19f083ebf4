// The scene reader's checks across tables (io/detail/scene_checks.hpp).
#include "io/detail/scene_checks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace tumbler::io::detail {
namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;

double dot3(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Every species gives count, or every species gives mass_fraction (the table reader saw to
// that). Mass fractions must sum to 1 and need an [insertion] with a total; counts must not
// come with a total, and a positive count needs an [insertion].
void check_particle_amounts(const Context& ctx, const toml::table& root, const Scene& sc) {
  const toml::table* ins_t = root["insertion"].as_table();
  const auto ins_line = line_of(ins_t);
  const bool by_fraction = sc.species[0].mass_fraction >= 0;
  std::int64_t total = 0;
  for (const auto& sp : sc.species)  // saturating: counts near INT64_MAX must not wrap the total
    total = sp.count > 0 && sp.count > std::numeric_limits<std::int64_t>::max() - total
                ? std::numeric_limits<std::int64_t>::max()
                : total + std::max<std::int64_t>(sp.count, 0);
  if (by_fraction) {
    double sum = 0;
    std::vector<std::string> parts;
    for (const auto& sp : sc.species) {
      sum += sp.mass_fraction;
      parts.push_back(fmt::format("\"{}\" {}", sp.name, num(sp.mass_fraction)));
    }
    const auto* sp0 = root["species"].as_array()->get(0)->as_table();
    if (std::abs(sum - 1) > 1e-6)
      throw Error(ctx.where("species[*].mass_fraction", line_of(sp0->get("mass_fraction"))),
                  fmt::format("mass fractions sum to {} ({})", num(sum), join(parts)),
                  "mass fractions that sum to 1 within 1e-6");
    if (!ins_t)
      throw Error(ctx.where("insertion", 0), "species use mass_fraction but there is no [insertion] table",
                  "an [insertion] table with region and total_count or total_mass");
    if (sc.insertion.total_count < 0 && sc.insertion.total_mass < 0)
      throw Error(ctx.where("insertion.total_count", ins_line),
                  "species use mass_fraction but insertion gives neither total_count nor total_mass",
                  "insertion.total_count (an integer >= 1) or insertion.total_mass (kg, > 0)");
  } else if (ins_t) {
    for (const char* k : {"total_count", "total_mass"})
      if (ins_t->contains(k))
        throw Error(ctx.where(std::string("insertion.") + k, line_of(ins_t->get(k))),
                    std::string(k) + " is only used with species mass fractions; these species give count",
                    "drop insertion." + std::string(k) + ", or give mass_fraction for every species");
  } else if (total > 0) {
    throw Error(ctx.where("insertion", 0),
                fmt::format("{} particles to insert but there is no [insertion] table", total),
                "an [insertion] table with a region");
  }
}

// Points on the boundary of the insertion region whose convex hull is the region (the rim
// circles of a cylinder are sampled finely): every point must be inside the drum.
std::vector<Vec3d> region_hull_points(const RegionSpec& r) {
  std::vector<Vec3d> pts;
  if (r.kind == RegionSpec::Kind::Box) {
    for (int m = 0; m < 8; ++m)
      pts.push_back({(m & 1) ? r.hi[0] : r.lo[0], (m & 2) ? r.hi[1] : r.lo[1], (m & 4) ? r.hi[2] : r.lo[2]});
    return pts;
  }
  const Vec3d a = r.axis;
  Vec3d e = std::abs(a[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const double d = dot3(e, a);
  Vec3d u{e[0] - d * a[0], e[1] - d * a[1], e[2] - d * a[2]};
  const double lu = std::sqrt(dot3(u, u));
  u = {u[0] / lu, u[1] / lu, u[2] / lu};
  const Vec3d v{a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]};
  constexpr int kRim = 720;
  for (int end = -1; end <= 1; end += 2)
    for (int k = 0; k < kRim; ++k) {
      const double phi = 2 * kPi * k / kRim, c = std::cos(phi) * r.radius, sn = std::sin(phi) * r.radius;
      Vec3d p;
      for (int j = 0; j < 3; ++j) p[j] = r.center[j] + end * 0.5 * r.length * a[j] + c * u[j] + sn * v[j];
      pts.push_back(p);
    }
  return pts;
}

// `where` locates insertion.region in the messages.
void check_region_inside_drum(const std::string& where, const std::vector<Vec3d>& pts, const DrumSpec& d) {
  const double tol = 1e-9 * std::max(d.radius, d.length);
  for (const auto& p : pts) {
    const Vec3d rel{p[0] - d.center[0], p[1] - d.center[1], p[2] - d.center[2]};
    const double s = dot3(rel, d.axis);
    const Vec3d radial{rel[0] - s * d.axis[0], rel[1] - s * d.axis[1], rel[2] - s * d.axis[2]};
    const double rho = std::sqrt(dot3(radial, radial));
    if (rho > d.radius + tol || std::abs(s) > 0.5 * d.length + tol)
      throw Error(where,
                  fmt::format("the point ({}, {}, {}) of the region is outside the drum (distance from the axis "
                              "{} m, axial offset {} m)",
                              num(p[0]), num(p[1]), num(p[2]), num(rho), num(s)),
                  fmt::format("a region inside the drum: distance from the axis <= radius = {} m and axial "
                              "offset from the centre <= length/2 = {} m",
                              num(d.radius), num(0.5 * d.length)));
  }
}

// On the particle side (the side the normal points to) of every infinite plane.
void check_region_before_planes(const std::string& where, const std::vector<Vec3d>& pts,
                                const std::vector<PlaneSpec>& planes) {
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const auto& pl = planes[i];
    if (pl.finite) continue;
    for (const auto& p : pts) {
      const Vec3d rel{p[0] - pl.point[0], p[1] - pl.point[1], p[2] - pl.point[2]};
      if (dot3(rel, pl.normal) < -1e-12)
        throw Error(where,
                    fmt::format("the point ({}, {}, {}) of the region is behind wall.plane[{}] (\"{}\")", num(p[0]),
                                num(p[1]), num(p[2]), i, pl.name),
                    "a region on the side of every infinite plane that its normal points to");
    }
  }
}

}  // namespace

void check_consistency(const Context& ctx, const toml::table& root, const Scene& sc) {
  check_particle_amounts(ctx, root, sc);
  // The insertion region must lie inside the drum and on the particle side of infinite planes.
  if (const toml::table* ins_t = root["insertion"].as_table()) {
    const std::string where = ctx.where("insertion.region", line_of(ins_t->get("region")));
    const auto pts = region_hull_points(sc.insertion.region);
    if (sc.drum.enabled) check_region_inside_drum(where, pts, sc.drum);
    check_region_before_planes(where, pts, sc.planes);
    if (sc.insertion.grows()) {
      const std::string gw = ctx.where("insertion.grow_from", line_of(ins_t->get("grow_from")));
      // Growth scales every particle of a species: a given particle would shrink with it.
      if (!sc.particles.empty() || sc.initial_state.format != InitialStateSpec::Format::None)
        throw Error(gw, "particles that grow in place cannot share the run with given particles ([[particle]], [initial_state]), "
                        "which would shrink with them",
                    "grow_from with inserted particles only, or the given particles without grow_from");
      if (sc.drum.enabled && sc.drum.angular_velocity != 0 && sc.drum.start_time < sc.insertion.grow_time)
        throw Error(gw,
                    fmt::format("the drum starts turning at {} s, before the particles have grown (grow_time {} s)",
                                num(sc.drum.start_time), num(sc.insertion.grow_time)),
                    "wall.drum.start_time >= insertion.grow_time, so the drum turns a bed of full-size particles");
    }
  }
}

}  // namespace tumbler::io::detail
