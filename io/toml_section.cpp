// The scene reader's TOML access layer (io/detail/toml_section.hpp): typo suggestions, the
// words of messages, and Section's typed getters.
#include "io/detail/toml_section.hpp"

#include <algorithm>
#include <sstream>
#include <utility>

#include "core/error.hpp"

namespace tumbler::io::detail {
namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "table";
    case toml::node_type::array:
      return "array";
    case toml::node_type::string:
      return "string";
    case toml::node_type::integer:
      return "integer";
    case toml::node_type::floating_point:
      return "float";
    case toml::node_type::boolean:
      return "boolean";
    case toml::node_type::date:
      return "date";
    case toml::node_type::time:
      return "time";
    case toml::node_type::date_time:
      return "date-time";
    default:
      return "nothing";
  }
}

}  // namespace

// ---- words for messages ---------------------------------------------------------------------

std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  return best_d <= limit ? best : std::string();
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

std::string quoted_list(const std::vector<std::string>& v) {
  std::vector<std::string> q;
  for (const auto& s : v) q.push_back("\"" + s + "\"");
  return join(q, ", ");
}

std::string num(double x) { return fmt::format("{}", x); }

std::string value_text(const toml::node& n) {
  if (auto s = n.as_string()) return "\"" + s->get() + "\"";
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto f = n.as_floating_point()) return num(f->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::vector<std::string> parts;
    for (auto&& e : *a) parts.push_back(value_text(e));
    return "[" + join(parts) + "]";
  }
  if (auto t = n.as_table()) {
    std::vector<std::string> parts;
    for (auto&& [k, v] : *t) parts.push_back(std::string(k.str()) + " = " + value_text(v));
    return "{ " + join(parts) + " }";
  }
  std::ostringstream os;
  os << toml::toml_formatter{n, toml::format_flags::none};
  return os.str();
}

std::string a_type(const toml::node& n) {
  const std::string t = type_name(n);
  return (t == "integer" || t == "array" ? "an " : "a ") + t;
}

// ---- valid ranges ---------------------------------------------------------------------------

std::string Interval::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return fmt::format("a number in {}{}, {}{}", lo_open ? "(" : "[", num(lo), num(hi), hi_open ? ")" : "]");
  if (has_lo) return fmt::format("a number {} {}", lo_open ? ">" : ">=", num(lo));
  if (has_hi) return fmt::format("a number {} {}", hi_open ? "<" : "<=", num(hi));
  return "a finite number";
}

std::string with_unit(const std::string& s, const char* unit) { return (unit && *unit) ? s + " (" + unit + ")" : s; }

// ---- one table ------------------------------------------------------------------------------

Section::Section(const Context& ctx, const toml::table& t, std::string path, std::vector<std::string> known)
    : ctx_(ctx), t_(t), path_(std::move(path)), known_(std::move(known)) {
  for (auto&& [k, v] : t_) {
    const std::string key(k.str());
    if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
    std::string what = "unknown key '" + key + "'";
    const std::string guess = closest(key, known_);
    if (!guess.empty()) what += "; did you mean '" + guess + "'?";
    throw Error(ctx_.where(key_path(key), k.source().begin.line), what,
                (path_.empty() ? std::string("top-level keys: ") : "keys of " + path_ + ": ") + join(known_));
  }
}

void Section::fail(const std::string& key, const std::string& what, const std::string& valid) const {
  const toml::node* n = node(key);
  std::string w = what;
  if (n) w = "value " + value_text(*n) + ": " + what;
  throw Error(ctx_.where(key_path(key), n ? line_of(n) : line()), w, valid);
}

void Section::missing(const std::string& key, const std::string& valid) const {
  throw Error(ctx_.where(key_path(key), line()), "required key '" + key + "' is missing", valid);
}

std::optional<double> Section::opt_real(const std::string& key, Interval iv, const char* unit) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const std::string valid = with_unit(iv.text(), unit);
  double x;
  if (auto i = n->as_integer())
    x = double(i->get());
  else if (auto f = n->as_floating_point())
    x = f->get();
  else
    fail(key, "expected a number, got " + a_type(*n), valid);
  if (!std::isfinite(x)) fail(key, "must be finite", valid);
  if (!iv.contains(x)) fail(key, "out of range", valid);
  return x;
}

double Section::req_real(const std::string& key, Interval iv, const char* unit) const {
  auto x = opt_real(key, iv, unit);
  if (!x) missing(key, with_unit(iv.text(), unit));
  return *x;
}

std::optional<std::int64_t> Section::opt_int(const std::string& key, std::int64_t lo, std::int64_t hi) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const std::string valid = hi == std::numeric_limits<std::int64_t>::max()
                                ? fmt::format("an integer >= {}", lo)
                                : fmt::format("an integer in [{}, {}]", lo, hi);
  auto i = n->as_integer();
  if (!i) fail(key, "expected an integer, got " + a_type(*n), valid);
  if (i->get() < lo || i->get() > hi) fail(key, "out of range", valid);
  return i->get();
}

bool Section::boolean(const std::string& key, bool def) const {
  const toml::node* n = node(key);
  if (!n) return def;
  auto b = n->as_boolean();
  if (!b) fail(key, "expected a boolean, got " + a_type(*n), "true or false");
  return b->get();
}

std::optional<std::string> Section::opt_string(const std::string& key, const std::string& valid) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto s = n->as_string();
  if (!s) fail(key, "expected a string, got " + a_type(*n), valid);
  return s->get();
}

std::string Section::name(const std::string& key, const std::string& valid) const {
  auto s = opt_string(key, valid);
  if (!s) missing(key, valid);
  require(!s->empty(), key, "must not be empty", valid);
  return *s;
}

int Section::choice(const std::string& key, int def, const std::vector<std::string>& choices) const {
  const std::string valid = "one of " + quoted_list(choices);
  auto s = opt_string(key, valid);
  if (!s) return def;
  for (std::size_t i = 0; i < choices.size(); ++i)
    if (*s == choices[i]) return int(i);
  const std::string guess = closest(*s, choices);
  fail(key, guess.empty() ? "not a known choice" : "not a known choice; did you mean \"" + guess + "\"?", valid);
}

Vec3d Section::direction(const std::string& key, Vec3d def) const {
  auto d = opt_reals<3>(key, any_real(), "");
  if (!d) return def;
  const double len = std::sqrt((*d)[0] * (*d)[0] + (*d)[1] * (*d)[1] + (*d)[2] * (*d)[2]);
  require(len > 1e-300 && std::isfinite(len), key, "a direction must not be the zero vector",
          "3 numbers, not all zero (normalised on load)");
  return {(*d)[0] / len, (*d)[1] / len, (*d)[2] / len};
}

const toml::table* Section::table(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  if (!n->is_table())
    fail(key, "expected a table, got " + a_type(*n), "a table: [" + key_path(key) + "] or an inline { ... }");
  return n->as_table();
}

std::vector<const toml::table*> Section::tables(const std::string& key) const {
  std::vector<const toml::table*> out;
  const toml::node* n = node(key);
  if (!n) return out;
  const std::string valid = "an array of tables: one [[" + key_path(key) + "]] header per entry";
  if (!n->is_array()) fail(key, "expected an array of tables, got " + a_type(*n), valid);
  for (auto&& e : *n->as_array()) {
    if (!e.is_table()) fail(key, "an element is " + a_type(e) + ", not a table", valid);
    out.push_back(e.as_table());
  }
  return out;
}

}  // namespace tumbler::io::detail
