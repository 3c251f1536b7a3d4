#include "optimizer/local_minimise.hpp"

#include <algorithm>

#include "core/error.hpp"
#include "optimizer/nlopt_minimise.hpp"

namespace liftopt::optimizer {

LocalMinimum minimise_bounded(const std::function<double(const std::vector<double>&)>& f,
                              const std::vector<double>& lower, const std::vector<double>& upper,
                              std::vector<double> start, int max_evaluations) {
  const auto n = lower.size();
  if (n == 0 || upper.size() != n || start.size() != n || max_evaluations < 1)
    throw core::InputError("bounded minimisation: need matching, non-empty bounds and start, and a budget of 1 or more");
  NloptSettings s;
  s.algorithm = n >= 2 ? NloptAlgorithm::bobyqa : NloptAlgorithm::cobyla;
  s.lower = lower;
  s.upper = upper;
  s.initial_step.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(lower[i] < upper[i])) throw core::InputError("bounded minimisation: lower bound not below upper bound");
    start[i] = std::clamp(start[i], lower[i], upper[i]);
    s.initial_step[i] = 0.25 * (upper[i] - lower[i]);
  }
  s.max_evaluations = max_evaluations;
  s.xtol_rel = 1e-4;
  const NloptResult r = optimise_with_nlopt(
      [&f](std::span<const double> x, std::span<double>) { return f(std::vector<double>(x.begin(), x.end())); }, s,
      std::move(start));
  // Roundoff leaves the best point so far standing; a failure leaves nothing to trust.
  if (!r.usable()) throw core::RunError("bounded minimisation: " + r.message);
  if (r.best_x.empty()) throw core::RunError("bounded minimisation: the function was never evaluated");
  return {r.best_x, r.best_value, r.evaluations};
}

}  // namespace liftopt::optimizer
