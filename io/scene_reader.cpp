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
#include "io/detail/toml_section.hpp"
#include "io/initial_state.hpp"
#include "io/placed_mesh.hpp"

namespace tumbler::io {
namespace {

using namespace detail;

constexpr double kPi = 3.141592653589793238462643383279502884;

// ---- sections ---------------------------------------------------------------------------------

void read_simulation(const Section& root, Scene& sc) {
  const toml::table* t = root.table("simulation");
  if (!t) root.missing("simulation", "a [simulation] table with at least dt and end_time");
  Section s(root.ctx(), *t, "simulation", {"dt", "end_time", "gravity", "precision", "seed"});
  auto& sim = sc.simulation;
  sim.dt = s.req_real("dt", gt(0), "s");
  sim.end_time = s.req_real("end_time", gt(0), "s");
  s.require(sim.dt <= sim.end_time, "dt", "is larger than simulation.end_time = " + num(sim.end_time),
            "a time step in s, 0 < dt <= end_time");
  sim.gravity = s.vec3("gravity", sim.gravity, "m/s^2");
  sim.precision = s.choice("precision", 0, {"double", "float"}) == 0 ? Precision::Double : Precision::Float;
  sim.seed = std::uint64_t(s.integer("seed", std::int64_t(sim.seed), 0));
}

void read_materials(const Section& root, Scene& sc) {
  const auto tabs = root.tables("material");
  if (tabs.empty())
    throw Error(root.ctx().where("material", 0), "no [[material]] is defined",
                "at least one [[material]] with name and youngs_modulus");
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(root.ctx(), *tabs[i], fmt::format("material[{}]", i),
              {"name", "density", "youngs_modulus", "poisson_ratio"});
    MaterialSpec m;
    m.name = s.name("name", "a unique, non-empty material name");
    s.require(sc.material_index(m.name) < 0, "name", "duplicate material name", "a unique material name");
    m.density = s.real("density", m.density, gt(0), "kg/m^3");
    m.youngs_modulus = s.req_real("youngs_modulus", gt(0), "Pa");
    m.poisson_ratio = s.real("poisson_ratio", m.poisson_ratio, open(-1, 0.5), "");
    sc.materials.push_back(m);
  }
}

// A material reference: must name a [[material]]; may be omitted when there is exactly one.
std::string material_ref(const Section& s, const std::string& key, const Scene& sc,
                         const std::optional<std::string>& fallback = std::nullopt) {
  std::vector<std::string> names;
  for (const auto& m : sc.materials) names.push_back(m.name);
  const std::string valid = "the name of a [[material]]: " + quoted_list(names);
  auto v = s.opt_string(key, valid);
  if (!v) {
    if (fallback) return *fallback;
    if (sc.materials.size() == 1) return sc.materials[0].name;
    s.missing(key, valid + " (may be omitted only when there is exactly one material)");
  }
  if (sc.material_index(*v) < 0) {
    const std::string guess = closest(*v, names);
    s.fail(key, guess.empty() ? "unknown material" : "unknown material; did you mean \"" + guess + "\"?", valid);
  }
  return *v;
}

void read_interaction_values(const Section& s, InteractionSpec& x) {
  x.restitution = s.real("restitution", x.restitution, open_closed(0, 1), "");
  x.friction = s.real("friction", x.friction, ge(0), "");
  x.rolling_friction = s.real("rolling_friction", x.rolling_friction, ge(0), "");
}

void read_interactions(const Section& root, Scene& sc) {
  if (const toml::table* t = root.table("interaction_default")) {
    Section s(root.ctx(), *t, "interaction_default", {"restitution", "friction", "rolling_friction"});
    read_interaction_values(s, sc.interaction_default);
  }
  const auto tabs = root.tables("interaction");
  std::vector<std::string> names;
  for (const auto& m : sc.materials) names.push_back(m.name);
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(root.ctx(), *tabs[i], fmt::format("interaction[{}]", i),
              {"materials", "restitution", "friction", "rolling_friction"});
    const std::string valid =
        "an array of two material names, e.g. [\"glass\", \"steel\"]; known: " + quoted_list(names);
    const toml::node* n = s.node("materials");
    if (!n) s.missing("materials", valid);
    auto a = n->as_array();
    if (!a) s.fail("materials", "expected an array of two strings, got " + a_type(*n), valid);
    if (a->size() != 2) s.fail("materials", fmt::format("has {} elements, expected 2", a->size()), valid);
    std::string mat[2];
    for (std::size_t k = 0; k < 2; ++k) {
      auto str = a->get(k)->as_string();
      if (!str) s.fail("materials", fmt::format("element {} is not a string", k), valid);
      mat[k] = str->get();
      if (sc.material_index(mat[k]) < 0) {
        const std::string guess = closest(mat[k], names);
        s.fail("materials",
               "unknown material \"" + mat[k] + "\"" + (guess.empty() ? "" : "; did you mean \"" + guess + "\"?"),
               valid);
      }
    }
    for (const auto& other : sc.interactions)
      if ((other.material_a == mat[0] && other.material_b == mat[1]) ||
          (other.material_a == mat[1] && other.material_b == mat[0]))
        s.fail("materials", "this material pair already has an [[interaction]]", "each pair listed at most once");
    InteractionSpec x = sc.interaction_default;  // unspecified values inherit the default
    x.material_a = mat[0];
    x.material_b = mat[1];
    read_interaction_values(s, x);
    sc.interactions.push_back(x);
  }
}

void read_species(const Section& root, Scene& sc) {
  const auto tabs = root.tables("species");
  if (tabs.empty())
    throw Error(root.ctx().where("species", 0), "no [[species]] is defined",
                "at least one [[species]] with name, shape, size, material and count or mass_fraction");
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(root.ctx(), *tabs[i], fmt::format("species[{}]", i),
              {"name", "shape", "radius", "semi_axes", "blockiness", "material", "count", "mass_fraction"});
    SpeciesSpec sp;
    sp.name = s.name("name", "a unique, non-empty species name");
    for (const auto& o : sc.species)
      s.require(o.name != sp.name, "name", "duplicate species name", "a unique species name");
    sp.shape = s.choice("shape", 0, {"sphere", "superquadric"}) == 0 ? ShapeKind::Sphere : ShapeKind::Superquadric;
    if (sp.shape == ShapeKind::Sphere) {
      s.require(!s.has("semi_axes"), "semi_axes", "semi_axes is for shape = \"superquadric\"",
                "for a sphere: radius only");
      s.require(!s.has("blockiness"), "blockiness", "blockiness is for shape = \"superquadric\"",
                "for a sphere: radius only");
      sp.radius = s.req_real("radius", gt(0), "m");
      sp.semi_axes = {sp.radius, sp.radius, sp.radius};
    } else {
      s.require(!s.has("radius"), "radius", "radius is for shape = \"sphere\"",
                "for a superquadric: semi_axes = [a, b, c] and blockiness = [n1, n2]");
      auto ax = s.opt_reals<3>("semi_axes", gt(0), "m");
      if (!ax) s.missing("semi_axes", "semi_axes = [a, b, c], each > 0 (m)");
      sp.semi_axes = *ax;
      const auto bl = s.opt_reals<2>("blockiness", closed(2, 10), "").value_or(std::array<double, 2>{2, 2});
      sp.n1 = bl[0];
      sp.n2 = bl[1];
    }
    sp.material = material_ref(s, "material", sc);
    const bool has_count = s.has("count"), has_frac = s.has("mass_fraction");
    if (has_count && has_frac)
      s.fail("mass_fraction", "both count and mass_fraction are given",
             "exactly one of count (an integer >= 0) or mass_fraction (in [0, 1])");
    // A scene that places its particles itself ([[particle]], [initial_state]) may leave count out (0).
    const bool places_own = root.has("particle") || root.has("initial_state");
    if (!has_count && !has_frac && !places_own)
      throw Error(root.ctx().where(s.path() + ".count", s.line()), "neither count nor mass_fraction is given",
                  "exactly one of count (an integer >= 0) or mass_fraction (in [0, 1])");
    if (!has_count && !has_frac) sp.count = 0;
    if (has_count) sp.count = s.integer("count", 0, 0);
    if (has_frac) sp.mass_fraction = s.real("mass_fraction", 0, closed(0, 1), "");
    if (i > 0 && (has_count || !has_frac) != (sc.species[0].count >= 0))
      s.fail(has_count ? "count" : "mass_fraction",
             std::string("this species gives ") + (has_count ? "count" : "mass_fraction") + " but species[0] gives " +
                 (has_count ? "mass_fraction" : "count"),
             "every species uses count, or every species uses mass_fraction");
    sc.species.push_back(sp);
  }
}

void read_planes(const Section& wall, Scene& sc) {
  const auto tabs = wall.tables("plane");
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(wall.ctx(), *tabs[i], fmt::format("wall.plane[{}]", i),
              {"name", "point", "normal", "material", "u_axis", "half_length_u", "half_length_v"});
    PlaneSpec p;
    p.name = s.has("name") ? s.name("name", "a unique, non-empty wall name") : fmt::format("plane{}", i);
    for (const auto& o : sc.planes)
      s.require(o.name != p.name, "name", "duplicate plane name", "a unique name per [[wall.plane]]");
    auto pt = s.opt_reals<3>("point", any_real(), "m");
    if (!pt) s.missing("point", "3 numbers: a point on the plane (m)");
    p.point = *pt;
    if (!s.has("normal")) s.missing("normal", "3 numbers, not all zero: the normal, pointing towards the particles");
    p.normal = s.direction("normal", p.normal);
    p.material = material_ref(s, "material", sc);
    const bool hu = s.has("half_length_u"), hv = s.has("half_length_v");
    if (hu != hv)
      s.fail(hu ? "half_length_v" : "half_length_u", "a finite plane needs both half_length_u and half_length_v",
             "both (m, > 0) for a finite rectangle, neither for an infinite plane");
    if (!hu && s.has("u_axis"))
      s.fail("u_axis", "u_axis is only used by a finite plane",
             "give half_length_u and half_length_v too, or drop u_axis");
    if (hu) {
      p.finite = true;
      p.half_length_u = s.req_real("half_length_u", gt(0), "m");
      p.half_length_v = s.req_real("half_length_v", gt(0), "m");
      const Vec3d n = p.normal;
      Vec3d u;
      if (s.has("u_axis")) {
        u = s.direction("u_axis", {1, 0, 0});
        const double d = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
        s.require(std::abs(d) < 1e-6, "u_axis", fmt::format("is not perpendicular to the normal (cosine {})", num(d)),
                  "a direction in the plane: u_axis . normal = 0");
      } else {  // an in-plane axis from x (or y when the normal is along x)
        Vec3d e = std::abs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
        const double d = e[0] * n[0] + e[1] * n[1] + e[2] * n[2];
        u = {e[0] - d * n[0], e[1] - d * n[1], e[2] - d * n[2]};
        const double l = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        u = {u[0] / l, u[1] / l, u[2] / l};
      }
      p.u_axis = u;
    }
    sc.planes.push_back(p);
  }
}

void read_drum(const Section& wall, Scene& sc) {
  const toml::table* t = wall.table("drum");
  if (!t) return;
  Section s(wall.ctx(), *t, "wall.drum",
            {"center", "axis", "radius", "length", "end_plates", "mantle_material", "end_material", "period", "rpm",
             "angular_velocity", "start_time"});
  DrumSpec& d = sc.drum;
  d.enabled = true;
  d.center = s.vec3("center", d.center, "m");
  d.axis = s.direction("axis", d.axis);
  d.radius = s.req_real("radius", gt(0), "m");
  d.length = s.req_real("length", gt(0), "m");
  d.end_plates = s.boolean("end_plates", d.end_plates);
  d.mantle_material = material_ref(s, "mantle_material", sc);
  d.end_material = material_ref(s, "end_material", sc, d.mantle_material);
  const char* speed_keys[] = {"period", "rpm", "angular_velocity"};
  std::vector<std::string> given;
  for (const char* k : speed_keys)
    if (s.has(k)) given.push_back(k);
  const std::string valid = "exactly one of period (s, > 0), rpm (turns per minute) or angular_velocity (rad/s)";
  if (given.empty()) throw Error(s.ctx().where("wall.drum.period", s.line()), "the drum speed is missing", valid);
  if (given.size() > 1) s.fail(given[1], "the drum speed is given twice (" + join(given, " and ") + ")", valid);
  if (given[0] == "period")
    d.angular_velocity = 2 * kPi / s.req_real("period", gt(0), "s");
  else if (given[0] == "rpm")
    d.angular_velocity = s.req_real("rpm", any_real(), "turns per minute") * 2 * kPi / 60;
  else
    d.angular_velocity = s.req_real("angular_velocity", any_real(), "rad/s");
  // A finite period or rpm can still give an infinite rate (period = 5e-324, rpm = 1e308).
  s.require(std::isfinite(d.angular_velocity), given[0], "gives an angular velocity too large to represent", valid);
  d.start_time = s.real("start_time", d.start_time, ge(0), "s");
}

void read_insertion(const Section& root, Scene& sc) {
  const toml::table* t = root.table("insertion");
  if (!t) return;
  Section s(root.ctx(), *t, "insertion",
            {"region", "total_count", "total_mass", "batch_size", "every_steps", "velocity", "max_attempts"});
  InsertionSpec& in = sc.insertion;
  const toml::table* rt = s.table("region");
  if (!rt)
    s.missing("region",
              "region = { type = \"box\", lo = [..], hi = [..] } or "
              "{ type = \"cylinder\", center = [..], axis = [..], radius = .., length = .. }");
  {
    // The type decides which keys are valid, so read it before the unknown-key check.
    Section probe(root.ctx(), *rt, "insertion.region", {"type", "lo", "hi", "center", "axis", "radius", "length"});
    if (!probe.has("type")) probe.missing("type", "one of \"box\", \"cylinder\"");
    const int kind = probe.choice("type", 0, {"box", "cylinder"});
    RegionSpec& r = in.region;
    if (kind == 0) {
      Section b(root.ctx(), *rt, "insertion.region", {"type", "lo", "hi"});
      r.kind = RegionSpec::Kind::Box;
      auto lo = b.opt_reals<3>("lo", any_real(), "m");
      if (!lo) b.missing("lo", "3 numbers: the lower corner (m)");
      auto hi = b.opt_reals<3>("hi", any_real(), "m");
      if (!hi) b.missing("hi", "3 numbers: the upper corner (m)");
      r.lo = *lo;
      r.hi = *hi;
      for (int k = 0; k < 3; ++k)
        b.require(r.hi[k] > r.lo[k], "hi", fmt::format("component {} is not above lo ({})", k, num(r.lo[k])),
                  "hi > lo in every component");
    } else {
      Section c(root.ctx(), *rt, "insertion.region", {"type", "center", "axis", "radius", "length"});
      r.kind = RegionSpec::Kind::Cylinder;
      r.center = c.vec3("center", r.center, "m");
      r.axis = c.direction("axis", r.axis);
      r.radius = c.req_real("radius", gt(0), "m");
      r.length = c.req_real("length", gt(0), "m");
    }
  }
  if (s.has("total_count") && s.has("total_mass"))
    s.fail("total_mass", "both total_count and total_mass are given", "at most one of total_count or total_mass");
  in.total_count = s.integer("total_count", in.total_count, 1);
  in.total_mass = s.real("total_mass", in.total_mass, gt(0), "kg");
  in.batch_size = s.integer("batch_size", in.batch_size, 0);
  in.every_steps = s.integer("every_steps", in.every_steps, 1);
  in.velocity = s.vec3("velocity", in.velocity, "m/s");
  in.max_attempts = int(s.integer("max_attempts", in.max_attempts, 1, std::numeric_limits<int>::max()));
}

void read_output(const Section& root, Scene& sc) {
  if (const toml::table* t = root.table("output")) {
    Section s(root.ctx(), *t, "output", {"every", "enabled"});
    sc.output.every_time = s.real("every", sc.output.every_time, ge(0), "s");
    sc.output.enabled = s.boolean("enabled", sc.output.enabled);
  }
  if (const toml::table* t = root.table("checkpoint")) {
    Section s(root.ctx(), *t, "checkpoint", {"every", "every_wall_seconds", "enabled"});
    sc.checkpoint.every_time = s.real("every", sc.checkpoint.every_time, ge(0), "s");
    sc.checkpoint.every_wall_seconds = s.real("every_wall_seconds", sc.checkpoint.every_wall_seconds, ge(0), "s");
    sc.checkpoint.enabled = s.boolean("enabled", sc.checkpoint.enabled);
  }
}

void read_numerics(const Section& root, Scene& sc) {
  const toml::table* t = root.table("numerics");
  if (!t) return;
  Section s(root.ctx(), *t, "numerics",
            {"skin", "accumulation", "damping", "newton_tolerance", "newton_max_iterations", "curvature",
             "sort_particles", "separation_cache", "guard", "guard_max_overlap", "guard_speed_factor", "guard_every"});
  NumericsSpec& n = sc.numerics;
  n.skin = s.real("skin", n.skin, ge(0), "m");
  n.accumulation =
      Accumulation(s.choice("accumulation", int(n.accumulation), {"auto", "half_atomic", "half_scatter", "full"}));
  n.damping = DampingForm(s.choice("damping", int(n.damping), {"liggghts", "exact"}));
  n.newton_tolerance = s.real("newton_tolerance", n.newton_tolerance, open(0, 1), "relative to the particle size");
  n.newton_max_iterations = int(s.integer("newton_max_iterations", n.newton_max_iterations, 1, 1000));
  n.curvature = CurvatureRule(s.choice("curvature", int(n.curvature), {"mean", "gaussian", "bounding"}));
  n.sort_particles = s.boolean("sort_particles", n.sort_particles);
  n.separation_cache = s.boolean("separation_cache", n.separation_cache);
  n.guard = s.boolean("guard", n.guard);
  n.guard_max_overlap =
      s.real("guard_max_overlap", n.guard_max_overlap, open_closed(0, 1), "fraction of the smaller radius");
  n.guard_speed_factor = s.real("guard_speed_factor", n.guard_speed_factor, closed(1, 1e6), "times the reference speed");
  n.guard_every = s.integer("guard_every", n.guard_every, 1, 1000000);
}

std::vector<std::string> species_names(const Scene& sc) {
  std::vector<std::string> names;
  for (const auto& sp : sc.species) names.push_back(sp.name);
  return names;
}

// [[particle]]: one particle each, placed as given before insertion.
void read_particles(const Section& root, Scene& sc) {
  const auto tabs = root.tables("particle");
  const auto names = species_names(sc);
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(root.ctx(), *tabs[i], fmt::format("particle[{}]", i),
              {"species", "position", "velocity", "angular_velocity", "orientation", "rotation_axis",
               "rotation_angle"});
    ParticleSpec p;
    p.origin = s.ctx().where(s.path(), s.line());
    const std::string valid = "the name of a [[species]]: " + quoted_list(names);
    auto name = s.opt_string("species", valid);
    if (!name) {
      if (sc.species.size() != 1) s.missing("species", valid + " (may be omitted only when there is exactly one species)");
      name = sc.species[0].name;
    }
    p.species = sc.species_index(*name);
    if (p.species < 0) {
      const std::string guess = closest(*name, names);
      s.fail("species", guess.empty() ? "unknown species" : "unknown species; did you mean \"" + guess + "\"?", valid);
    }
    auto x = s.opt_reals<3>("position", any_real(), "m");
    if (!x) s.missing("position", "3 numbers: the centre of the particle (m)");
    p.position = *x;
    p.velocity = s.vec3("velocity", p.velocity, "m/s");
    p.angular_velocity = s.vec3("angular_velocity", p.angular_velocity, "rad/s, world frame");
    const bool has_q = s.has("orientation"), has_axis = s.has("rotation_axis"), has_angle = s.has("rotation_angle");
    const std::string valid_rot =
        "orientation = [w, x, y, z] (a unit quaternion, body to world), or rotation_axis = [x, y, z] with "
        "rotation_angle (rad), or neither (the body axes along x, y, z)";
    if (has_q && (has_axis || has_angle))
      s.fail(has_axis ? "rotation_axis" : "rotation_angle", "the orientation is given twice", valid_rot);
    if (has_axis != has_angle)
      s.fail(has_axis ? "rotation_axis" : "rotation_angle",
             "rotation_axis and rotation_angle go together", valid_rot);
    if (has_q) {
      const auto q = *s.opt_reals<4>("orientation", any_real(), "");
      const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      s.require(len > 1e-12 && std::isfinite(len), "orientation", "a quaternion of zero length is no rotation",
                valid_rot);
      for (int k = 0; k < 4; ++k) p.orientation[std::size_t(k)] = q[std::size_t(k)] / len;
      if (std::abs(len - 1) > 1e-6)
        sc.warnings.push_back(fmt::format("{}: orientation {} has length {}; normalised to [{}, {}, {}, {}]",
                                          s.ctx().where(s.key_path("orientation"), line_of(s.node("orientation"))),
                                          value_text(*s.node("orientation")), num(len), num(p.orientation[0]),
                                          num(p.orientation[1]), num(p.orientation[2]), num(p.orientation[3])));
    } else if (has_axis) {
      const Vec3d a = s.direction("rotation_axis", {0, 0, 1});
      const double angle = s.req_real("rotation_angle", any_real(), "rad");
      const double c = std::cos(0.5 * angle), sn = std::sin(0.5 * angle);
      p.orientation = {c, sn * a[0], sn * a[1], sn * a[2]};
    }
    sc.particles.push_back(p);
  }
}

// The folder of the scene file ("" for a bare name), so relative paths read from it.
std::string folder_of(const std::string& file) {
  const auto cut = file.find_last_of('/');
  return cut == std::string::npos ? std::string() : file.substr(0, cut + 1);
}

// [[wall.mesh]]: an STL surface, placed at load time (scale, then rotation, then offset) and
// optionally moving rigidly. The file is read here, so a missing or bad file is a scene error
// and the reader's warnings (degenerate facets, open edges) become scene warnings.
void read_meshes(const Section& wall, Scene& sc) {
  const auto tabs = wall.tables("mesh");
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    const std::string path = fmt::format("wall.mesh[{}]", i);
    Section s(wall.ctx(), *tabs[i], path,
              {"name", "file", "material", "scale", "offset", "rotation", "motion", "axis", "point", "period", "rpm",
               "angular_velocity", "start_time", "velocity"});
    MeshSpec m;
    m.name = s.has("name") ? s.name("name", "a unique, non-empty wall name") : fmt::format("mesh{}", i);
    // The name is also the mesh's group in trajectory.h5 (docs/output.md).
    s.require(m.name != "." && m.name != ".." && m.name.find_first_of("/:") == std::string::npos, "name",
              "cannot name the mesh's group in the trajectory", "a name without '/' or ':', other than '.' and '..'");
    for (const auto& o : sc.meshes)
      s.require(o.name != m.name, "name", "duplicate mesh name", "a unique name per [[wall.mesh]]");
    for (const auto& o : sc.planes)
      s.require(o.name != m.name, "name", "the name of a [[wall.plane]] too", "a name no other wall uses");
    m.file = s.name("file", "the path of an STL file (ASCII or binary), relative to the scene file");
    m.path = m.file[0] == '/' ? m.file : folder_of(sc.source_path) + m.file;
    m.material = material_ref(s, "material", sc);
    m.scale = s.real("scale", m.scale, gt(0), "file units to m");
    m.offset = s.vec3("offset", m.offset, "m");
    if (const toml::table* rt = s.table("rotation")) {
      const Section r(s.ctx(), *rt, path + ".rotation", {"axis", "angle_deg"});
      if (!r.has("axis")) r.missing("axis", "3 numbers, not all zero: the axis of the load-time rotation");
      m.rotation_axis = r.direction("axis", m.rotation_axis);
      m.rotation_angle = r.req_real("angle_deg", any_real(), "degrees") * kPi / 180;
    }

    const int motion = s.choice("motion", 0, {"none", "rotation", "translation"});
    m.motion = motion == 1 ? MeshSpec::Motion::Rotation : motion == 2 ? MeshSpec::Motion::Translation : MeshSpec::Motion::None;
    const char* rotation_keys[] = {"axis", "point", "period", "rpm", "angular_velocity"};
    if (motion != 1)
      for (const char* k : rotation_keys)
        s.require(!s.has(k), k, std::string(k) + " is only used with motion = \"rotation\"",
                  "motion = \"rotation\" with axis, point and one of period, rpm or angular_velocity");
    if (motion != 2)
      s.require(!s.has("velocity"), "velocity", "velocity is only used with motion = \"translation\"",
                "motion = \"translation\" with velocity");
    if (motion == 0)
      s.require(!s.has("start_time"), "start_time", "start_time is only used by a moving mesh",
                "motion = \"rotation\" or \"translation\", or drop start_time");
    if (motion == 1) {
      if (!s.has("axis")) s.missing("axis", "3 numbers, not all zero: the rotation axis (right-hand rule)");
      m.axis = s.direction("axis", m.axis);
      m.point = s.vec3("point", m.point, "m");
      const char* speed_keys[] = {"period", "rpm", "angular_velocity"};
      std::vector<std::string> given;
      for (const char* k : speed_keys)
        if (s.has(k)) given.push_back(k);
      const std::string valid = "exactly one of period (s, > 0), rpm (turns per minute) or angular_velocity (rad/s)";
      if (given.empty()) throw Error(s.ctx().where(path + ".period", s.line()), "the mesh's rotation speed is missing", valid);
      if (given.size() > 1) s.fail(given[1], "the rotation speed is given twice (" + join(given, " and ") + ")", valid);
      if (given[0] == "period")
        m.angular_velocity = 2 * kPi / s.req_real("period", gt(0), "s");
      else if (given[0] == "rpm")
        m.angular_velocity = s.req_real("rpm", any_real(), "turns per minute") * 2 * kPi / 60;
      else
        m.angular_velocity = s.req_real("angular_velocity", any_real(), "rad/s");
      s.require(std::isfinite(m.angular_velocity), given[0], "gives an angular velocity too large to represent", valid);
    }
    if (motion == 2) {
      if (!s.has("velocity")) s.missing("velocity", "3 numbers: the mesh's velocity (m/s)");
      m.velocity = s.vec3("velocity", m.velocity, "m/s");
    }
    m.start_time = s.real("start_time", m.start_time, ge(0), "s");

    // The file: its own errors name it and the problem; say which scene key led to it.
    PlacedMesh mesh;
    try {
      mesh = load_placed_mesh(m.path, m.scale, m.rotation_axis, m.rotation_angle, m.offset);
    } catch (const Error& e) {
      throw Error(s.ctx().where(s.key_path("file"), line_of(s.node("file"))),
                  e.where().empty() ? e.problem() : e.where() + ": " + e.problem(),
                  e.valid().empty() ? "a readable ASCII or binary STL file" : e.valid());
    }
    for (const auto& w : mesh.warnings) sc.warnings.push_back(fmt::format("{} (\"{}\"): {}", path, m.name, w));
    m.vertices = std::move(mesh.vertices);
    m.triangles = std::move(mesh.triangles);
    sc.meshes.push_back(std::move(m));
  }
}

void read_initial_state_spec(const Section& root, Scene& sc) {
  const toml::table* t = root.table("initial_state");
  if (!t) return;
  Section s(root.ctx(), *t, "initial_state", {"file", "format", "frame", "time"});
  InitialStateSpec& is = sc.initial_state;
  is.file = s.name("file", "the path of a CSV file or of a trajectory.h5, relative to the scene file");
  is.path = (!is.file.empty() && is.file[0] == '/') ? is.file : folder_of(sc.source_path) + is.file;
  auto ends_with = [&](const char* e) {
    const std::string x(e);
    return is.file.size() >= x.size() && is.file.compare(is.file.size() - x.size(), x.size(), x) == 0;
  };
  int fmt_def = -1;
  if (ends_with(".csv") || ends_with(".CSV")) fmt_def = 0;
  if (ends_with(".h5") || ends_with(".hdf5")) fmt_def = 1;
  const int f = s.choice("format", fmt_def, {"csv", "trajectory"});
  if (f < 0)
    s.missing("format", "\"csv\" or \"trajectory\" (may be omitted for a file name ending in .csv, .h5 or .hdf5)");
  is.format = f == 0 ? InitialStateSpec::Format::Csv : InitialStateSpec::Format::Trajectory;
  if (is.format == InitialStateSpec::Format::Csv)
    for (const char* k : {"frame", "time"})
      s.require(!s.has(k), k, std::string(k) + " selects a frame of a trajectory, not of a CSV file",
                "drop " + std::string(k) + ", or format = \"trajectory\"");
  if (s.has("frame") && s.has("time"))
    s.fail("time", "both frame and time are given", "at most one of frame (an index) or time (s)");
  is.frame = s.integer("frame", is.frame, std::numeric_limits<std::int64_t>::min());
  is.time = s.real("time", is.time, ge(0), "s");
}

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
