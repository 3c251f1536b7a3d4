#pragma once
#include <cmath>
#include <span>

/// Means with standard errors from batch means (DESIGN.md section 4).
namespace liftopt::dem {

/// A mean and its standard error; stderr is NaN when fewer than two batches were available.
struct Estimate {
  double mean = 0;
  double stderr_ = NAN;  ///< standard error of the mean (named with _ because `stderr` is a C macro)
  int batches = 0;       ///< the batches the standard error comes from (its degrees of freedom are batches - 1)
};

/// Mean and standard error of the mean of independent batch values (each a whole-revolution average):
/// stderr = s / sqrt(n), s the sample standard deviation of the batch values.
Estimate batch_means(std::span<const double> batch_values);

/// The estimate of a window of whole revolutions that is also cut into finer batches (an adaptive run's batches
/// of one lifter pitch, RunRecord::batches_per_revolution of them per revolution; `sub_values` in time order).
/// The mean is the revolutions' (as batch_means(revolution_values)). The standard error is the larger of two
/// batch-means estimates, so that it is never smaller than the revolutions' own:
///  - the revolutions' (none below two revolutions);
///  - the finer batches', inflated by sqrt((1 + r) / (1 - r)) for their lag-1 autocorrelation r clipped to
///    [0, 0.9] (the AR(1) variance factor of a mean; a negative r, which would shrink it, is taken as 0).
/// On the Tehran lab mill over 16 revolutions the pitch batches (a quarter revolution) of the net power have r =
/// -0.27 and a standard error 1.5 times the revolutions' (the lifters' passing is a periodic swing that whole
/// pitches cancel, and the pitch means alternate about the mean); those of the kinetic energy r = +0.17 and 0.95
/// times. `batches` is the count behind the standard error chosen. Without finer batches than revolutions this
/// is batch_means(revolution_values).
Estimate window_estimate(std::span<const double> revolution_values, std::span<const double> sub_values);

/// The Student-t factor of a standard error from `dof` degrees of freedom at one standard error's coverage
/// (68.27 %): the quantile t(0.8413, dof), so that mean ± factor x stderr covers as mean ± stderr does with a
/// known variance. 1.84 for 1 degree of freedom, 1.20 for 3, 1.08 for 7, 1.02 for 30; infinity for dof < 1.
double student_t_one_sigma(int dof);

}  // namespace liftopt::dem
