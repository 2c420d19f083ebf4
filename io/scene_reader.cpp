// TOML scene reader. Each table is read through a Section (io/detail/toml_section.hpp), which
// rejects unknown keys on construction and offers typed getters that check type, finiteness and
// range. Cross-section consistency (names, mass fractions, insertion region inside the drum) is
// checked at the end.
#include "io/scene_reader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "io/detail/scene_tables.hpp"
#include "io/detail/toml_section.hpp"
#include "io/initial_state.hpp"

namespace tumbler::io {
namespace {

using namespace detail;

constexpr double kPi = 3.141592653589793238462643383279502884;

// ---- cross-section checks ---------------------------------------------------------------------

double dot3(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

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

void check_consistency(const Context& ctx, const toml::table& root, Scene& sc) {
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

  // The insertion region must lie inside the drum and on the particle side of infinite planes.
  if (ins_t) {
    const auto* rt = ins_t->get("region");
    const std::string where = ctx.where("insertion.region", line_of(rt));
    const auto pts = region_hull_points(sc.insertion.region);
    if (sc.drum.enabled) {
      const auto& d = sc.drum;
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
    for (std::size_t i = 0; i < sc.planes.size(); ++i) {
      const auto& pl = sc.planes[i];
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
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& source_name) {
  const Context ctx{source_name};
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw Error(fmt::format("{}:{}:{}", source_name, b.line, b.column),
                std::string("malformed TOML: ") + std::string(e.description()), "TOML v1.0 syntax (https://toml.io)");
  }
  Scene sc;
  sc.source_path = source_name;
  sc.source_text = text;
  const Section top(ctx, root, "",
                    {"simulation", "material", "interaction_default", "interaction", "species", "wall", "insertion",
                     "output", "checkpoint", "numerics", "particle", "initial_state"});
  read_simulation(top, sc);
  read_materials(top, sc);
  read_interactions(top, sc);
  read_species(top, sc);
  if (const toml::table* w = top.table("wall")) {
    const Section wall(ctx, *w, "wall", {"plane", "drum", "mesh"});
    read_planes(wall, sc);
    read_drum(wall, sc);
    read_meshes(wall, sc);
  }
  read_insertion(top, sc);
  read_output(top, sc);
  read_numerics(top, sc);
  read_particles(top, sc);
  read_initial_state_spec(top, sc);
  check_consistency(ctx, root, sc);
  if (sc.initial_state.format != InitialStateSpec::Format::None) {
    auto rows = read_initial_state(sc);
    sc.particles.insert(sc.particles.begin(), rows.begin(), rows.end());
  }
  if (!sc.particles.empty()) check_given_particles(sc);
  return sc;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the scene file", "the path of a readable TOML scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path, "error while reading the scene file", "a readable TOML scene file");
  return parse_scene(ss.str(), path);
}

}  // namespace tumbler::io
