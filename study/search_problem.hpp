#pragma once
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "optimizer/executor.hpp"
#include "optimizer/search.hpp"
#include "study/document.hpp"
#include "study/mill_search.hpp"

/// What `optimize` needs of a search from a config, whichever kind it is: a mill searched with liftopt's DEM, a
/// mill whose designs an outside command evaluates ([search.evaluator]), or a problem that is not a mill
/// (study/generic_search.hpp). One shape, so the command runs them all the same way.
namespace liftopt::study {

struct SearchProblem {
  std::vector<SearchObjective> objectives;
  optimizer::SearchSpec spec;
  std::map<std::string, std::string> identity;
  std::vector<double> reference_point;   ///< minimised sense; empty: fixed from the initial design
  std::vector<std::string> variable_keys;
  int budget = 24, batch = 2, initial_designs = 8;  ///< the config's search.budget, batch, initial_designs
  std::vector<std::string> warnings;
  /// The outside command, "" for liftopt's DEM.
  std::string command;
  /// The evaluator: `threads` DEM threads per run (the DEM's), work folders next to `archive_path` (a command's).
  std::function<optimizer::Evaluator(int threads, const std::string& archive_path)> evaluator;
  /// Fidelity level names, cheapest first ([search.fidelities]; empty: single fidelity), and then the
  /// level-aware DEM evaluator (`threads` DEM threads per run).
  std::vector<std::string> levels;
  std::function<optimizer::LevelEvaluator(int threads)> level_evaluator;
  /// search.fidelities.rule: how each run's level is chosen.
  optimizer::FidelityRule fidelity_rule = optimizer::FidelityRule::design_then_level;
  double cheap_cpu_share_max = 0.5;  ///< search.fidelities.cheap_cpu_share_max
  /// Where a command's work folders go for `archive_path` ("" for the DEM).
  std::function<std::string(const std::string& archive_path)> work_root;
  std::shared_ptr<const void> owner;  ///< what the space's validity check refers to (the mill search)
};

/// Reads and checks the search of `source` (throws core::InputError naming the file and key).
SearchProblem read_search_problem(std::shared_ptr<const SpecSource> source);

}  // namespace liftopt::study
