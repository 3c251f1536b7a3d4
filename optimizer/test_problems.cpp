#include "optimizer/test_problems.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "core/error.hpp"

namespace liftopt::optimizer {
namespace {

double zdt_g(const std::vector<double>& x) {
  double s = 0;
  for (std::size_t i = 1; i < x.size(); ++i) s += x[i];
  return 1.0 + 9.0 * s / double(x.size() - 1);
}

// ZDT3's front: the non-dominated part of f2 = 1 - sqrt(f1) - f1 sin(10 pi f1). Its hypervolume against
// (1.1, 1.1) is the integral over f1 of 1.1 - (running minimum of f2), on a grid of 2e6 cells (error ~1e-6).
double zdt3_true_hypervolume() {
  const int n = 2'000'000;
  const double a_max = 1.1, h = a_max / n;
  double area = 0, running = 1.1;
  for (int i = 0; i < n; ++i) {
    const double a = (i + 0.5) * h;
    if (a <= 1.0) running = std::min(running, 1.0 - std::sqrt(a) - a * std::sin(10 * std::numbers::pi * a));
    area += (1.1 - std::min(running, 1.1)) * h;
  }
  return area;
}

}  // namespace

std::vector<std::string> test_problem_names() { return {"zdt1", "zdt2", "zdt3", "dtlz2"}; }

TestProblem test_problem(const std::string& name) {
  TestProblem p;
  p.name = name;
  if (name == "zdt1") {
    // front f2 = 1 - sqrt(f1): HV = int_0^1 (0.1 + sqrt a) da + 0.1 * 1.1 = 0.1 + 2/3 + 0.11
    p.true_hypervolume = 0.1 + 2.0 / 3.0 + 0.11;
    p.front_range = {1.0, 1.0};
  } else if (name == "zdt2") {
    // front f2 = 1 - f1^2: HV = int_0^1 (0.1 + a^2) da + 0.11 = 0.1 + 1/3 + 0.11
    p.true_hypervolume = 0.1 + 1.0 / 3.0 + 0.11;
    p.front_range = {1.0, 1.0};
  } else if (name == "zdt3") {
    static const double hv = zdt3_true_hypervolume();
    p.true_hypervolume = hv;
    p.front_range = {0.8518328654, 1.0 + 0.7733534};  // f1 in [0, 0.852], f2 in [-0.773, 1]
  } else if (name == "dtlz2") {
    // front: the unit sphere in the positive octant; everything in [0, 1.1]^3 outside it is dominated
    p.objectives = 3;
    p.true_hypervolume = 1.1 * 1.1 * 1.1 - std::numbers::pi / 6.0;
    p.front_range = {1.0, 1.0, 1.0};
  } else {
    std::string known;
    for (const auto& n : test_problem_names()) known += (known.empty() ? "" : ", ") + n;
    throw core::InputError("unknown test problem '" + name + "' (known: " + known + ")");
  }
  p.reference_point.assign(static_cast<std::size_t>(p.objectives), 1.1);
  return p;
}

std::vector<double> TestProblem::evaluate(const std::vector<double>& x) const {
  if (name == "dtlz2") {
    double g = 0;
    for (std::size_t i = 2; i < x.size(); ++i) g += (x[i] - 0.5) * (x[i] - 0.5);
    const double a = x[0] * std::numbers::pi / 2, b = x[1] * std::numbers::pi / 2;
    return {(1 + g) * std::cos(a) * std::cos(b), (1 + g) * std::cos(a) * std::sin(b), (1 + g) * std::sin(a)};
  }
  const double g = zdt_g(x), f1 = x[0], r = f1 / g;
  if (name == "zdt1") return {f1, g * (1 - std::sqrt(r))};
  if (name == "zdt2") return {f1, g * (1 - r * r)};
  return {f1, g * (1 - std::sqrt(r) - r * std::sin(10 * std::numbers::pi * f1))};
}

Evaluator test_problem_evaluator(const TestProblem& problem, double noise) {
  return [problem, noise](const Design& d, std::uint64_t seed) {
    Evaluation e;
    e.means = problem.evaluate(d.values);
    e.stderrs.assign(e.means.size(), 0.0);
    if (noise > 0) {
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> g(0.0, 1.0);
      for (std::size_t k = 0; k < e.means.size(); ++k) {
        e.stderrs[k] = noise * problem.front_range[k];
        e.means[k] += e.stderrs[k] * g(rng);
      }
    }
    return e;
  };
}

TestRunResult run_test_problem(const TestRunOptions& o) {
  const TestProblem problem = test_problem(o.problem);
  std::vector<Variable> vars;
  for (int i = 0; i < problem.variables; ++i) vars.push_back({"x" + std::to_string(i + 1), Continuous{0.0, 1.0}, {}});
  SearchSpec spec{DesignSpace(std::move(vars)), {}};
  for (int k = 0; k < problem.objectives; ++k) spec.objectives.push_back("f" + std::to_string(k + 1));

  const double noise = o.noise_fraction;
  const Evaluator evaluator = test_problem_evaluator(problem, noise);
  SearchOptions so = o.search;
  so.budget = o.budget;
  so.seed = o.seed;
  so.batch_q = o.batch_q;
  so.jobs = o.jobs;
  if (o.initial_designs > 0) so.initial_designs = o.initial_designs;
  so.archive_path = o.archive_path;
  so.resume = o.resume;
  so.executor = ExecutorKind::threads;
  so.reference_point = problem.reference_point;
  // what decides an evaluation's result: zdt1 and zdt2 share variables and objective names, not values
  so.identity["evaluator.kind"] = "\"test problem\"";
  so.identity["evaluator.problem"] = "\"" + problem.name + "\"";
  char noise_text[40];
  std::snprintf(noise_text, sizeof noise_text, "%.17g", noise);
  so.identity["evaluator.noise_fraction"] = noise_text;

  const auto t0 = std::chrono::steady_clock::now();
  TestRunResult r;
  r.search = run_search(spec, evaluator, so);
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<Point> truth;
  for (auto i : r.search.pareto) truth.push_back(problem.evaluate(r.search.evaluations[i].design.values));
  r.hypervolume = hypervolume(truth, problem.reference_point);
  r.hypervolume_ratio = r.hypervolume / problem.true_hypervolume;
  r.evaluations = r.search.ok + r.search.failed;
  return r;
}

}  // namespace liftopt::optimizer
