#include "io/scene_identity.hpp"

#include <sstream>

namespace tumbler::io {

std::string scene_text_without_end_time(const std::string& text) {
  std::istringstream in(text);
  std::string line, out, table;
  while (std::getline(in, line)) {
    const std::size_t a = line.find_first_not_of(" \t");
    if (a != std::string::npos && line[a] == '[') {
      const std::size_t b = line.find(']', a);
      table = line.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
      table.erase(0, table.find_first_not_of(" \t"));
      table.erase(table.find_last_not_of(" \t") + 1);
    } else if (table == "simulation" && a != std::string::npos && line.compare(a, 8, "end_time") == 0) {
      const std::size_t e = line.find_first_not_of(" \t", a + 8);
      if (e != std::string::npos && line[e] == '=') continue;
    }
    out += line;
    out += '\n';
  }
  return out;
}

}  // namespace tumbler::io
