#include "optimizer/acquisition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace liftopt::optimizer {
namespace {
constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;
}  // namespace

double expected_shortfall(double a, double mean, double sd) {
  if (a == -std::numeric_limits<double>::infinity()) return 0.0;
  if (!(sd > 0)) return std::max(a - mean, 0.0);
  const double b = (a - mean) / sd;
  const double pdf = kInvSqrt2Pi * std::exp(-0.5 * b * b);
  if (b < -8.0) {
    // b Phi(b) + phi(b) cancels; the asymptotic Mills-ratio series phi (1/b^2 - 3/b^4 + 15/b^6 - 105/b^8) does not.
    const double i2 = 1.0 / (b * b);
    return sd * pdf * i2 * (1.0 - 3.0 * i2 * (1.0 - 5.0 * i2 * (1.0 - 7.0 * i2)));
  }
  const double cdf = 0.5 * std::erfc(-b * kInvSqrt2);
  return sd * (b * cdf + pdf);
}

double expected_improvement(double best, double mean, double sd) { return expected_shortfall(best, mean, sd); }

double augmented_chebyshev(const std::vector<double>& f, const std::vector<double>& w, double rho) {
  double mx = -std::numeric_limits<double>::infinity(), sum = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    mx = std::max(mx, w[k] * f[k]);
    sum += w[k] * f[k];
  }
  return mx + rho * sum;
}

BoxDecomposition non_dominated_boxes(const std::vector<Point>& front_in, const Point& ref) {
  const std::size_t m = ref.size();
  BoxDecomposition bd;
  bd.objectives = m;
  std::vector<Point> front;
  for (const auto& p : front_in) {
    bool in = true;
    for (std::size_t k = 0; k < m && in; ++k) in = p[k] < ref[k];
    if (in) front.push_back(p);
  }
  {
    std::vector<Point> nd;
    for (auto i : pareto_front(front)) nd.push_back(front[i]);
    front = std::move(nd);
  }
  bd.coordinates.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    auto& c = bd.coordinates[k];
    c.push_back(-std::numeric_limits<double>::infinity());
    for (const auto& p : front) c.push_back(p[k]);
    c.push_back(ref[k]);
    std::sort(c.begin() + 1, c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
  }
  const std::size_t g = m - 1;  // grid dimensions
  std::vector<std::size_t> cells(g);
  std::size_t total = 1;
  for (std::size_t k = 0; k < g; ++k) {
    cells[k] = bd.coordinates[k].size() - 1;
    total *= cells[k];
  }
  const auto& last = bd.coordinates[g];
  std::vector<std::size_t> idx(g, 0);
  for (std::size_t cell = 0; cell < total; ++cell) {
    std::size_t rest = cell;
    for (std::size_t k = 0; k < g; ++k) {
      idx[k] = rest % cells[k];
      rest /= cells[k];
    }
    double h = ref[g];
    for (const auto& p : front) {
      bool covers = true;
      for (std::size_t k = 0; k < g && covers; ++k) covers = p[k] <= bd.coordinates[k][idx[k]];
      if (covers) h = std::min(h, p[g]);
    }
    const int hi = static_cast<int>(std::lower_bound(last.begin(), last.end(), h) - last.begin());
    if (hi == 0) continue;
    for (std::size_t k = 0; k < g; ++k) {
      bd.lower.push_back(static_cast<int>(idx[k]));
      bd.upper.push_back(static_cast<int>(idx[k] + 1));
    }
    bd.lower.push_back(0);
    bd.upper.push_back(hi);
  }
  return bd;
}

double expected_hypervolume_improvement(const BoxDecomposition& bd, const std::vector<double>& mean,
                                        const std::vector<double>& sd) {
  const std::size_t m = bd.objectives;
  std::vector<std::vector<double>> g(m);
  for (std::size_t k = 0; k < m; ++k) {
    g[k].resize(bd.coordinates[k].size());
    for (std::size_t i = 0; i < g[k].size(); ++i) g[k][i] = expected_shortfall(bd.coordinates[k][i], mean[k], sd[k]);
  }
  double total = 0;
  const std::size_t nb = bd.boxes();
  for (std::size_t b = 0; b < nb; ++b) {
    double v = 1;
    for (std::size_t k = 0; k < m; ++k) {
      const auto& gk = g[k];
      v *= gk[bd.upper[b * m + k]] - gk[bd.lower[b * m + k]];
    }
    total += v;
  }
  return std::max(total, 0.0);
}

double hypervolume_improvement(const BoxDecomposition& bd, const std::vector<double>& y) {
  const std::size_t m = bd.objectives;
  double total = 0;
  for (std::size_t b = 0; b < bd.boxes(); ++b) {
    double v = 1;
    for (std::size_t k = 0; k < m && v > 0; ++k) {
      const double lo = std::max(bd.coordinates[k][bd.lower[b * m + k]], y[k]);
      v *= std::max(0.0, bd.coordinates[k][bd.upper[b * m + k]] - lo);
    }
    total += v;
  }
  return total;
}

}  // namespace liftopt::optimizer
