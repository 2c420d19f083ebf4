// The one error type: what is wrong, where, and what would be valid.
#pragma once

#include <stdexcept>
#include <string>

namespace tumbler {

class Error : public std::runtime_error {
 public:
  // where: "scene.toml:12 [species.small].radius"; what: the problem; valid: what is accepted.
  Error(const std::string& where, const std::string& what, const std::string& valid = "")
      : std::runtime_error(format(where, what, valid)), where_(where), problem_(what), valid_(valid) {}
  explicit Error(const std::string& what) : std::runtime_error(what), problem_(what) {}

  const std::string& where() const { return where_; }
  const std::string& problem() const { return problem_; }
  const std::string& valid() const { return valid_; }

 private:
  static std::string format(const std::string& where, const std::string& what, const std::string& valid) {
    std::string s = where.empty() ? what : where + ": " + what;
    if (!valid.empty()) s += " (valid: " + valid + ")";
    return s;
  }
  std::string where_, problem_, valid_;
};

}  // namespace tumbler
