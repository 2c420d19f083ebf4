// The scene reader's TOML access layer: a `Section` wraps one TOML table with its key path; it
// rejects unknown keys on construction (before any value check, so a typo is reported as a typo
// and not as a missing key) and offers typed getters that check type, finiteness and range.
// Every problem is a tumbler::Error naming the file, the line, the key path, the value as
// written, the reason and what would be valid. Includes toml++: with a CUDA Kokkos, every .cpp
// that includes this header is compiled for the host alone (io/CMakeLists.txt).
// Not part of the public io interface.
#pragma once

#include <fmt/format.h>
#include <toml++/toml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/scene.hpp"

namespace tumbler::io::detail {

// ---- words for messages ---------------------------------------------------------------------

// The closest candidate when it is close enough to be a plausible typo, else "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates);

std::string join(const std::vector<std::string>& v, const char* sep = ", ");
std::string quoted_list(const std::vector<std::string>& v);  // "a", "b"
std::string num(double x);                                   // shortest round-trip form

// The value as the user wrote it (near enough): for messages.
std::string value_text(const toml::node& n);

// "a table", "an integer": for "expected X, got Y".
std::string a_type(const toml::node& n);

// ---- where a problem is ---------------------------------------------------------------------

struct Context {
  std::string file;
  std::string where(const std::string& path, std::uint32_t line) const {
    std::string w = file;
    if (line > 0) w += ":" + std::to_string(line);
    if (!path.empty()) w += ": " + path;
    return w;
  }
};

inline std::uint32_t line_of(const toml::node* n) { return n ? n->source().begin.line : 0; }

// ---- valid ranges ---------------------------------------------------------------------------

// Closed or open bounds for a real value; the text is generated for the "valid" part.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;

  bool contains(double x) const { return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi); }
  std::string text() const;
};
inline Interval any_real() { return {}; }
inline Interval gt(double a) { return {a, std::numeric_limits<double>::infinity(), true, true}; }
inline Interval ge(double a) { return {a, std::numeric_limits<double>::infinity(), false, true}; }
inline Interval open(double a, double b) { return {a, b, true, true}; }
inline Interval closed(double a, double b) { return {a, b, false, false}; }
inline Interval open_closed(double a, double b) { return {a, b, true, false}; }

// ---- one table ------------------------------------------------------------------------------

// One TOML table with its key path ("species[1]", "wall.drum", "" for the root).
class Section {
 public:
  // Throws on the first key of `t` that is not in `known`, suggesting the closest known key.
  Section(const Context& ctx, const toml::table& t, std::string path, std::vector<std::string> known);

  const std::string& path() const { return path_; }
  std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::uint32_t line() const { return path_.empty() ? 0 : t_.source().begin.line; }
  const toml::node* node(const std::string& key) const { return t_.get(key); }
  bool has(const std::string& key) const { return t_.contains(key); }
  const Context& ctx() const { return ctx_; }

  // Error about the value at `key` (line of the value, or of the table when the key is absent).
  [[noreturn]] void fail(const std::string& key, const std::string& what, const std::string& valid) const;
  void require(bool ok, const std::string& key, const std::string& what, const std::string& valid) const {
    if (!ok) fail(key, what, valid);
  }
  [[noreturn]] void missing(const std::string& key, const std::string& valid) const;

  std::optional<double> opt_real(const std::string& key, Interval iv, const char* unit) const;
  double real(const std::string& key, double def, Interval iv, const char* unit) const {
    return opt_real(key, iv, unit).value_or(def);
  }
  double req_real(const std::string& key, Interval iv, const char* unit) const;

  std::optional<std::int64_t> opt_int(const std::string& key, std::int64_t lo, std::int64_t hi) const;
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t lo,
                       std::int64_t hi = std::numeric_limits<std::int64_t>::max()) const {
    return opt_int(key, lo, hi).value_or(def);
  }

  bool boolean(const std::string& key, bool def) const;

  std::optional<std::string> opt_string(const std::string& key, const std::string& valid) const;
  // A non-empty name.
  std::string name(const std::string& key, const std::string& valid) const;

  // Index of the value in `choices`, or `def` when absent.
  int choice(const std::string& key, int def, const std::vector<std::string>& choices) const;

  // K numbers, each in `iv`.
  template <std::size_t K>
  std::optional<std::array<double, K>> opt_reals(const std::string& key, Interval iv, const char* unit) const;
  Vec3d vec3(const std::string& key, Vec3d def, const char* unit) const {
    return opt_reals<3>(key, any_real(), unit).value_or(def);
  }
  // A direction: 3 numbers, not all zero; returned normalised.
  Vec3d direction(const std::string& key, Vec3d def) const;

  // Sub-table (a [header] table or an inline table), or nullptr.
  const toml::table* table(const std::string& key) const;
  // Array of tables ([[key]]), empty when absent.
  std::vector<const toml::table*> tables(const std::string& key) const;

 private:
  const Context& ctx_;
  const toml::table& t_;
  std::string path_;
  std::vector<std::string> known_;
};

// "a number in (0, 1)" with " (unit)" appended when there is one.
std::string with_unit(const std::string& s, const char* unit);

template <std::size_t K>
std::optional<std::array<double, K>> Section::opt_reals(const std::string& key, Interval iv, const char* unit) const {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const std::string valid = with_unit(fmt::format("an array of {} numbers, each {}", K, iv.text()), unit);
  auto a = n->as_array();
  if (!a) fail(key, "expected an array of " + std::to_string(K) + " numbers, got " + a_type(*n), valid);
  if (a->size() != K) fail(key, fmt::format("has {} elements, expected {}", a->size(), K), valid);
  std::array<double, K> out{};
  for (std::size_t i = 0; i < K; ++i) {
    const toml::node& e = *a->get(i);
    if (auto in = e.as_integer())
      out[i] = double(in->get());
    else if (auto f = e.as_floating_point())
      out[i] = f->get();
    else
      fail(key, fmt::format("element {} is {}, expected a number", i, a_type(e)), valid);
    if (!std::isfinite(out[i])) fail(key, fmt::format("element {} is not finite", i), valid);
    if (!iv.contains(out[i])) fail(key, fmt::format("element {} = {} is out of range", i, num(out[i])), valid);
  }
  return out;
}

}  // namespace tumbler::io::detail
