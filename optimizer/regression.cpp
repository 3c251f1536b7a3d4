#include "optimizer/regression.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace liftopt::optimizer {
namespace {

/// Least squares through the origin of b on a: k, residual sum of squares and centred R^2 of b.
struct OriginFit {
  double k = 0, ss_res = 0, r2_centred = 0, r2_uncentred = 0, sum_aa = 0;
};

OriginFit fit_origin(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  double sab = 0, saa = 0, sb = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += a[i] * b[i];
    saa += a[i] * a[i];
    sb += b[i];
    sbb += b[i] * b[i];
  }
  OriginFit f;
  f.sum_aa = saa;
  f.k = sab / saa;
  for (std::size_t i = 0; i < n; ++i) f.ss_res += (b[i] - f.k * a[i]) * (b[i] - f.k * a[i]);
  const double mean_b = sb / static_cast<double>(n);
  double ss_tot = 0;
  for (std::size_t i = 0; i < n; ++i) ss_tot += (b[i] - mean_b) * (b[i] - mean_b);
  f.r2_centred = ss_tot > 0 ? 1.0 - f.ss_res / ss_tot : (f.ss_res == 0 ? 1.0 : 0.0);
  f.r2_uncentred = sbb > 0 ? 1.0 - f.ss_res / sbb : 1.0;
  return f;
}

}  // namespace

ProportionalFit fit_proportional(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size())
    throw core::InputError("proportional fit: " + std::to_string(x.size()) + " predicted values but " +
                           std::to_string(y.size()) + " measured values");
  bool any_x = false, any_y = false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw core::InputError("proportional fit: value " + std::to_string(i + 1) + " is not a finite number");
    any_x = any_x || x[i] != 0;
    any_y = any_y || y[i] != 0;
  }
  if (!any_x) throw core::InputError("proportional fit: every predicted value is 0; no coefficient can be fitted");
  ProportionalFit f;
  f.points = x.size();
  const OriginFit forward = fit_origin(x, y);
  f.coefficient = forward.k;
  f.r_squared = forward.r2_centred;
  f.r_squared_uncentred = forward.r2_uncentred;
  f.coefficient_stderr = f.points >= 2 ? std::sqrt(forward.ss_res / static_cast<double>(f.points - 1) / forward.sum_aa) : 0.0;
  f.r_squared_reverse = any_y ? fit_origin(y, x).r2_centred : 0.0;
  const double n = static_cast<double>(f.points);
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < f.points; ++i) mx += x[i] / n, my += y[i] / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < f.points; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  f.pearson_r_squared = sxx > 0 && syy > 0 ? sxy * sxy / (sxx * syy) : 0.0;
  for (std::size_t i = 0; i < f.points; ++i) {
    f.residuals.push_back(y[i] - f.coefficient * x[i]);
    if (std::abs(f.residuals[i]) > std::abs(f.residuals[f.worst])) f.worst = i;
  }
  return f;
}

ProportionalFit fit_proportional_without(const std::vector<double>& x, const std::vector<double>& y, std::size_t skip) {
  if (x.size() < 3 || skip >= x.size())
    throw core::InputError("proportional fit without one point: needs 3 or more points and a valid index");
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (i != skip) xs.push_back(x[i]), ys.push_back(y[i]);
  return fit_proportional(xs, ys);
}

}  // namespace liftopt::optimizer
