// The scene reader's checks across tables, once every table is read: how many particles to
// insert (counts or mass fractions, and the [insertion] table they need) and the insertion
// region against the walls. Not part of the public io interface.
#pragma once

#include <toml++/toml.h>

#include "core/scene.hpp"
#include "io/detail/toml_section.hpp"

namespace tumbler::io::detail {

// `root` is the parsed scene file (for the lines of messages), `sc` what the table readers made
// of it. Throws tumbler::Error on the first inconsistency.
void check_consistency(const Context& ctx, const toml::table& root, const Scene& sc);

}  // namespace tumbler::io::detail
