#pragma once
#include <cmath>
#include <span>

/// Means with standard errors from batch means (DESIGN.md section 4).
namespace liftopt::dem {

/// A mean and its standard error; stderr is NaN when fewer than two batches were available.
struct Estimate {
  double mean = 0;
  double stderr_ = NAN;  ///< standard error of the mean (named with _ because `stderr` is a C macro)
  int batches = 0;
};

/// Mean and standard error of the mean of independent batch values (each a whole-revolution average):
/// stderr = s / sqrt(n), s the sample standard deviation of the batch values.
Estimate batch_means(std::span<const double> batch_values);

}  // namespace liftopt::dem
