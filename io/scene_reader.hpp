// Scene files: TOML -> tumbler::Scene, validated completely at load (docs/scenes.md lists every
// key). Every problem is a tumbler::Error naming the file, the line, the key path
// (`species[1].radius`), the offending value, the reason and what would be valid.
#pragma once

#include <string>

#include "core/scene.hpp"

namespace tumbler::io {

// Reads and parses the file at `path`; Scene::source_path = path.
Scene load_scene(const std::string& path);

// The text of the scene file at `path` (an Error naming the file when it cannot be read).
std::string read_scene_text(const std::string& path);

// Parses scene text; `source_name` is used in messages and stored as Scene::source_path.
// Scene::source_text keeps `text` verbatim. Axis and normal vectors come back normalised;
// drum period / rpm become DrumSpec::angular_velocity (rad/s).
Scene parse_scene(const std::string& text, const std::string& source_name);

}  // namespace tumbler::io
