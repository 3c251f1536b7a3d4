#pragma once
#include <stdexcept>
#include <string>
#include <vector>

namespace liftopt::core {

/// Something the user can fix in the input (config, command line, data file). Holds every problem found,
/// each already formatted as `file:line:col: key: what is wrong (got X; allowed Y)`.
class InputError : public std::runtime_error {
 public:
  explicit InputError(std::string problem)
      : std::runtime_error(problem), problems_{std::move(problem)} {}
  explicit InputError(std::vector<std::string> problems)
      : std::runtime_error(join(problems)), problems_(std::move(problems)) {}
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  static std::string join(const std::vector<std::string>& p) {
    std::string s;
    for (const auto& x : p) s += (s.empty() ? "" : "\n") + x;
    return s;
  }
  std::vector<std::string> problems_;
};

/// A simulation or computation that went numerically wrong (NaN, runaway overlap, a ball leaving the mill).
/// The message names the cause, the time, step and particle, and a likely fix.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace liftopt::core
