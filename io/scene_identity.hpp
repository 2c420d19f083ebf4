// Whether a checkpoint belongs to a scene: a resume may change [simulation] end_time (to run a
// finished run further, or to stop it earlier) and nothing else, since any other difference
// would continue a different simulation from this state.
#pragma once

#include <string>

namespace tumbler::io {

// The scene text without the end_time line of its [simulation] table.
std::string scene_text_without_end_time(const std::string& text);

// a and b are the same scene but for [simulation] end_time.
inline bool same_scene_but_end_time(const std::string& a, const std::string& b) {
  return scene_text_without_end_time(a) == scene_text_without_end_time(b);
}

}  // namespace tumbler::io
