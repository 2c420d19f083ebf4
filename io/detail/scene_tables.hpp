// The scene reader's table readers: each reads one top-level table (or array of tables) of a
// scene file into `Scene`, checking every value as it goes (docs/scenes.md lists every key).
// parse_scene calls them in the order below; later tables refer to earlier ones (a species to
// its material, a mesh's name to the planes'). io/scene_tables_model.cpp holds the model and the
// run, io/scene_tables_geometry.cpp the walls and where the particles start. Checks across
// tables follow once all are read (io/detail/scene_checks.hpp). Not part of the public io
// interface.
#pragma once

#include <optional>
#include <string>

#include "core/scene.hpp"
#include "io/detail/toml_section.hpp"

namespace tumbler::io::detail {

// A material reference at `key`: must name a [[material]]. When the key is absent: `fallback`
// if given, else the only material (an error when there are several).
std::string material_ref(const Section& s, const std::string& key, const Scene& sc,
                         const std::optional<std::string>& fallback = std::nullopt);

// `root` is the top-level table, `wall` the [wall] table.
void read_simulation(const Section& root, Scene& sc);
void read_materials(const Section& root, Scene& sc);
void read_interactions(const Section& root, Scene& sc);
void read_species(const Section& root, Scene& sc);
void read_planes(const Section& wall, Scene& sc);
void read_drum(const Section& wall, Scene& sc);
void read_meshes(const Section& wall, Scene& sc);  // reads each STL file too
void read_insertion(const Section& root, Scene& sc);
void read_output(const Section& root, Scene& sc);  // [output] and [checkpoint]
void read_numerics(const Section& root, Scene& sc);
void read_particles(const Section& root, Scene& sc);
// The [initial_state] table only; the file itself is read by io/initial_state.hpp.
void read_initial_state_spec(const Section& root, Scene& sc);

}  // namespace tumbler::io::detail
