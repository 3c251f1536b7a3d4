#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "optimizer/local_minimise.hpp"
#include "study/calibration/detail.hpp"

namespace liftopt::study::calibration_detail {

std::vector<double> to_unit(const std::vector<opt::Variable>& variables, const std::vector<double>& coords) {
  std::vector<double> u(coords.size());
  for (std::size_t k = 0; k < coords.size(); ++k) {
    const auto& c = std::get<opt::Continuous>(variables[k].domain);
    u[k] = (coords[k] - c.lower) / (c.upper - c.lower);
  }
  return u;
}

std::vector<double> from_unit(const std::vector<opt::Variable>& variables, const std::vector<double>& u) {
  std::vector<double> coords(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) {
    const auto& c = std::get<opt::Continuous>(variables[k].domain);
    coords[k] = c.lower + u[k] * (c.upper - c.lower);
  }
  return coords;
}

PowerEmulators fit_emulators(const CalibrationProblem& problem, const std::vector<opt::Variable>& variables,
                             const std::vector<opt::EvaluationRecord>& records, std::uint64_t seed) {
  PowerEmulators e;
  e.problem = &problem;
  const std::size_t d = variables.size(), n_setups = problem.setups.size();
  for (const auto& r : records) {
    if (r.status != opt::Status::ok) continue;
    SetupPrediction p = prediction_from_json(r.extra_json);
    if (p.power_W.size() != n_setups) continue;
    bool finite = true;
    for (const auto& x : p.power_W) finite = finite && std::isfinite(x.mean);
    if (!finite) continue;
    e.unit.push_back(to_unit(variables, r.design.values));
    e.simulated.push_back(p);
  }
  if (e.unit.size() < 2) throw core::RunError("calibrate: fewer than 2 parameter sets simulated successfully; each failed set's error is on its progress line");
  const auto n = static_cast<Eigen::Index>(e.unit.size());
  Eigen::MatrixXd x(n, static_cast<Eigen::Index>(d));
  for (Eigen::Index i = 0; i < n; ++i)
    for (std::size_t k = 0; k < d; ++k) x(i, static_cast<Eigen::Index>(k)) = e.unit[static_cast<std::size_t>(i)][k];
  for (std::size_t s = 0; s < n_setups; ++s) {
    Eigen::VectorXd y(n), noise(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const dem::Estimate& est = e.simulated[static_cast<std::size_t>(i)].power_W[s];
      y[i] = est.mean;
      noise[i] = std::isfinite(est.stderr_) ? est.stderr_ * est.stderr_ : 0.0;
    }
    opt::GpFitOptions g;
    g.seed = seed + s;
    e.gp.push_back(opt::GaussianProcess::fit(x, y, noise, g));
  }
  return e;
}

std::vector<double> emulated_optimum(const CalibrationProblem& problem, const std::vector<opt::Variable>& variables,
                                     const std::vector<opt::EvaluationRecord>& stored, std::uint64_t seed) {
  const PowerEmulators e = fit_emulators(problem, variables, stored, seed);
  const std::size_t d = variables.size();
  std::vector<std::size_t> order(e.unit.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return e.simulated[a].loss < e.simulated[b].loss; });
  std::vector<std::vector<double>> starts = {std::vector<double>(d, 0.5)};
  for (std::size_t i = 0; i < std::min<std::size_t>(3, order.size()); ++i) starts.push_back(e.unit[order[i]]);
  opt::LocalMinimum best;
  best.value = std::numeric_limits<double>::infinity();
  const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& u) { return e.loss(u); };
  for (const auto& s : starts) {
    const opt::LocalMinimum m = opt::minimise_bounded(f, std::vector<double>(d, 0.0), std::vector<double>(d, 1.0), s, 200);
    if (m.value < best.value) best = m;
  }
  return from_unit(variables, best.x);
}

}  // namespace liftopt::study::calibration_detail
