#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "optimizer/search.hpp"

/// Textbook multi-objective problems with known Pareto fronts, to judge the search: ZDT1, ZDT2, ZDT3
/// (Zitzler, Deb & Thiele 2000; 2 objectives) and DTLZ2 (Deb et al. 2002; 3 objectives), each on n = 6
/// variables in [0, 1], reference point 1.1 in every objective.
namespace liftopt::optimizer {

/// One test problem: its objectives, reference point and the hypervolume of its true front.
struct TestProblem {
  std::string name;
  int variables = 6;
  int objectives = 2;
  std::vector<double> reference_point;
  double true_hypervolume = 0;
  /// Range of each objective over the true front (the scale of the optional noise).
  std::vector<double> front_range;
  /// The noise-free objectives at x (all in [0, 1]).
  std::vector<double> evaluate(const std::vector<double>& x) const;
};

/// "zdt1", "zdt2", "zdt3" or "dtlz2"; throws core::InputError naming the known problems otherwise.
TestProblem test_problem(const std::string& name);

/// Names of the built-in test problems.
std::vector<std::string> test_problem_names();

/// A search on a test problem.
struct TestRunOptions {
  std::string problem = "zdt1";
  int budget = 100;
  std::uint64_t seed = 1;
  /// Gaussian noise sd as a fraction of each objective's front range (0: exact); the evaluator then reports that
  /// sd as its standard error.
  double noise_fraction = 0;
  int batch_q = 1;
  int jobs = 1;
  int initial_designs = 0;         ///< 0: the search's default
  std::string archive_path;        ///< "" keeps it in memory
  bool resume = false;
  SearchOptions search;            ///< other settings (budget, seed, ... above take precedence)
};

/// What a test run scored. The hypervolume is of the TRUE objective values of the front the search reports.
struct TestRunResult {
  double hypervolume = 0;
  double hypervolume_ratio = 0;  ///< hypervolume / true-front hypervolume
  int evaluations = 0;
  double wall_seconds = 0;
  SearchResult search;
};

/// The problem's evaluator: its objectives at a design, plus Gaussian noise of `noise_fraction` of each
/// objective's front range drawn from the evaluation's seed (reported as the standard error).
Evaluator test_problem_evaluator(const TestProblem& problem, double noise_fraction);

/// Runs a search on a test problem (thread executor: the functions are cheap) and scores it.
TestRunResult run_test_problem(const TestRunOptions& options);

}  // namespace liftopt::optimizer
