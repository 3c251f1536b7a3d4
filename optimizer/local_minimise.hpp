#pragma once
#include <functional>
#include <vector>

/// Bounded, derivative-free minimisation through NLopt (BOBYQA in 2+ dimensions, COBYLA in 1, where BOBYQA
/// needs at least two), for calibration fits: directly on an expensive function, or on a cheap emulator of it.
/// Knows nothing of mills.
namespace liftopt::optimizer {

struct LocalMinimum {
  std::vector<double> x;      ///< best point found, inside the bounds
  double value = 0;           ///< the function there
  int evaluations = 0;        ///< function evaluations used
};

/// Minimises `f` over the box [lower, upper] from `start`, with at most `max_evaluations` calls of `f` (each call
/// may be a whole set of DEM runs). The initial step is a quarter of each side. `f` may throw; the exception
/// propagates after NLopt has stopped. Runs through optimise_with_nlopt (optimizer/nlopt_minimise.hpp).
LocalMinimum minimise_bounded(const std::function<double(const std::vector<double>&)>& f,
                              const std::vector<double>& lower, const std::vector<double>& upper,
                              std::vector<double> start, int max_evaluations);

}  // namespace liftopt::optimizer
