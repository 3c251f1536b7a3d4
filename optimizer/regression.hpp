#pragma once
#include <cstddef>
#include <vector>

/// Proportional (through-the-origin) regression, the calibration coefficient of seed 000 section 3: measured power
/// = k x predicted power. Knows nothing of mills.
namespace liftopt::optimizer {

/// y = k x fitted by least squares through the origin, and how well it fits.
struct ProportionalFit {
  std::size_t points = 0;
  double coefficient = 0;            ///< k = sum(x y) / sum(x^2)
  double coefficient_stderr = 0;     ///< sqrt(s^2 / sum(x^2)), s^2 = SS_res / (n - 1); 0 for n < 2
  /// 1 - SS_res / sum((y - mean y)^2): the share of the spread of y about its mean that k x explains. Can be
  /// negative when a line through the origin fits worse than the mean.
  double r_squared = 0;
  /// 1 - SS_res / sum(y^2): the R^2 spreadsheets print for a trend line forced through the origin.
  double r_squared_uncentred = 0;
  /// R^2 of the reverse regression x = c y through the origin (centred on x); seed 000 does not say which
  /// definition its Figure 3 uses, and this one comes nearest to its 0.764 / 0.900.
  double r_squared_reverse = 0;
  double pearson_r_squared = 0;      ///< squared correlation of x and y (the R^2 of a line with intercept)
  std::vector<double> residuals;     ///< y_i - k x_i
  std::size_t worst = 0;             ///< index of the largest |residual|
};

/// Fits y = k x. Needs at least one x != 0 (throws core::InputError otherwise); x and y of equal length.
ProportionalFit fit_proportional(const std::vector<double>& x, const std::vector<double>& y);

/// The same fit without point `skip` (seed 000 Fig. 3 "without the off-the-curve point"); needs 3+ points.
ProportionalFit fit_proportional_without(const std::vector<double>& x, const std::vector<double>& y, std::size_t skip);

}  // namespace liftopt::optimizer
