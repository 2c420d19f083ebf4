// The scene reader's tables of the model and the run (io/detail/scene_tables.hpp): simulation,
// materials, interactions, species, output and checkpoint, numerics. One function per table,
// each reading its keys through a Section and checking every value as it goes.
#include "io/detail/scene_tables.hpp"

#include <fmt/format.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace tumbler::io::detail {

std::string material_ref(const Section& s, const std::string& key, const Scene& sc,
                         const std::optional<std::string>& fallback) {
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

// ---- time stepping, materials and their interactions ----------------------------------------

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

namespace {

void read_interaction_values(const Section& s, InteractionSpec& x) {
  x.restitution = s.real("restitution", x.restitution, open_closed(0, 1), "");
  x.friction = s.real("friction", x.friction, ge(0), "");
  x.rolling_friction = s.real("rolling_friction", x.rolling_friction, ge(0), "");
}

// interaction[i].materials: two known material names, a pair no earlier [[interaction]] lists.
std::array<std::string, 2> interaction_pair(const Section& s, const Scene& sc, const std::vector<std::string>& names) {
  const std::string valid = "an array of two material names, e.g. [\"glass\", \"steel\"]; known: " + quoted_list(names);
  const toml::node* n = s.node("materials");
  if (!n) s.missing("materials", valid);
  auto a = n->as_array();
  if (!a) s.fail("materials", "expected an array of two strings, got " + a_type(*n), valid);
  if (a->size() != 2) s.fail("materials", fmt::format("has {} elements, expected 2", a->size()), valid);
  std::array<std::string, 2> mat;
  for (std::size_t k = 0; k < 2; ++k) {
    auto str = a->get(k)->as_string();
    if (!str) s.fail("materials", fmt::format("element {} is not a string", k), valid);
    mat[k] = str->get();
    if (sc.material_index(mat[k]) < 0) {
      const std::string guess = closest(mat[k], names);
      s.fail("materials",
             "unknown material \"" + mat[k] + "\"" + (guess.empty() ? "" : "; did you mean \"" + guess + "\"?"), valid);
    }
  }
  for (const auto& other : sc.interactions)
    if ((other.material_a == mat[0] && other.material_b == mat[1]) ||
        (other.material_a == mat[1] && other.material_b == mat[0]))
      s.fail("materials", "this material pair already has an [[interaction]]", "each pair listed at most once");
  return mat;
}

}  // namespace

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
    const std::array<std::string, 2> mat = interaction_pair(s, sc, names);
    InteractionSpec x = sc.interaction_default;  // unspecified values inherit the default
    x.material_a = mat[0];
    x.material_b = mat[1];
    read_interaction_values(s, x);
    sc.interactions.push_back(x);
  }
}

// ---- species ---------------------------------------------------------------------------------

namespace {

// shape, and radius (a sphere) or semi_axes and blockiness (a superquadric).
void read_species_shape(const Section& s, SpeciesSpec& sp) {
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
}

// count or mass_fraction: exactly one, the same one as species[0] (i is this species' index).
void read_species_amount(const Section& root, const Section& s, std::size_t i, const Scene& sc, SpeciesSpec& sp) {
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
}

}  // namespace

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
    read_species_shape(s, sp);
    sp.material = material_ref(s, "material", sc);
    read_species_amount(root, s, i, sc, sp);
    sc.species.push_back(sp);
  }
}

// ---- the run: output, checkpoint, numerics ----------------------------------------------------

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
             "sort_particles", "separation_cache", "contact_reuse", "contact_reuse_steps", "guard", "guard_max_overlap",
             "guard_speed_factor", "guard_every"});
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
  n.contact_reuse = s.real("contact_reuse", n.contact_reuse, closed(0, 0.1), "relative motion since the last solve, in smaller semi-axes");
  n.contact_reuse_steps = int(s.integer("contact_reuse_steps", n.contact_reuse_steps, 1, 1000));
  n.guard = s.boolean("guard", n.guard);
  n.guard_max_overlap =
      s.real("guard_max_overlap", n.guard_max_overlap, open_closed(0, 1), "fraction of the smaller radius");
  n.guard_speed_factor = s.real("guard_speed_factor", n.guard_speed_factor, closed(1, 1e6), "times the reference speed");
  n.guard_every = s.integer("guard_every", n.guard_every, 1, 1000000);
}

}  // namespace tumbler::io::detail
