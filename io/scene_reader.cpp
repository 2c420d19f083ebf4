// TOML scene reader: parses the text, reads each table through io/detail/scene_tables.hpp (a
// Section per table, io/detail/toml_section.hpp, rejecting unknown keys and checking every
// value), checks the tables against each other (io/detail/scene_checks.hpp), then reads and
// checks the particles the scene places itself (io/initial_state.hpp).
#include "io/scene_reader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "io/detail/scene_checks.hpp"
#include "io/detail/scene_tables.hpp"
#include "io/detail/toml_section.hpp"
#include "io/initial_state.hpp"

namespace tumbler::io {

using detail::Context;
using detail::Section;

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
  if (const toml::node* en = root.get("ensemble"))
    throw Error(ctx.where("ensemble", en->source().begin.line), "an ensemble of scenes, not one scene",
                "`tumbler check` or `tumbler run` on the file, which expand its members (docs/scenes.md, [ensemble])");
  Scene sc;
  sc.source_path = source_name;
  sc.source_text = text;
  const Section top(ctx, root, "",
                    {"simulation", "material", "interaction_default", "interaction", "species", "wall", "insertion",
                     "output", "checkpoint", "numerics", "particle", "initial_state"});
  detail::read_simulation(top, sc);
  detail::read_materials(top, sc);
  detail::read_interactions(top, sc);
  detail::read_species(top, sc);
  if (const toml::table* w = top.table("wall")) {
    const Section wall(ctx, *w, "wall", {"plane", "drum", "mesh"});
    detail::read_planes(wall, sc);
    detail::read_drum(wall, sc);
    detail::read_meshes(wall, sc);
  }
  detail::read_insertion(top, sc);
  detail::read_output(top, sc);
  detail::read_numerics(top, sc);
  detail::read_particles(top, sc);
  detail::read_initial_state_spec(top, sc);
  detail::check_consistency(ctx, root, sc);
  if (sc.initial_state.format != InitialStateSpec::Format::None) {
    auto rows = read_initial_state(sc);
    sc.particles.insert(sc.particles.begin(), rows.begin(), rows.end());
  }
  if (!sc.particles.empty()) check_given_particles(sc);
  return sc;
}

std::string read_scene_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the scene file", "the path of a readable TOML scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path, "error while reading the scene file", "a readable TOML scene file");
  return ss.str();
}

Scene load_scene(const std::string& path) { return parse_scene(read_scene_text(path), path); }

}  // namespace tumbler::io
