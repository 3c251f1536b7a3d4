#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optimizer/executor.hpp"
#include "optimizer/search.hpp"
#include "study/document.hpp"
#include "study/mill_search.hpp"
#include "study/spec.hpp"

/// A search of a problem that is not a mill: the user's own function or simulation behind [search.evaluator],
/// with variables and objectives of free names. The same shape as MillSearch (spec, identity, request), so
/// `optimize` runs either the same way; the mill path does not change.
///
///     [search]
///     objectives = ["f1:min", "f2:min"]
///     units = { f1 = "1", f2 = "1" }          # optional; "" where not given
///     budget = 40                             # and batch, initial_designs, reference_point as for a mill
///     x1 = { min = 0.0, max = 1.0 }           # a continuous variable (a float bound)
///     n = { min = 1, max = 8 }                # an integer variable (both bounds integers)
///     mode = ["fast", "fine"]                 # a choice (strings or numbers)
///     [search.evaluator]
///     command = "/usr/bin/python3 {config_dir}/model.py"
namespace liftopt::study {

/// Whether `source` is a generic problem: no [mill] table (every mill config has one).
bool is_generic_problem(const SpecSource& source);

class GenericSearch {
 public:
  /// Reads and checks `source` ([search] and [search.evaluator] only). Throws core::InputError listing every
  /// problem as `file:line:col: key: what (got X; allowed Y)`.
  explicit GenericSearch(std::shared_ptr<const SpecSource> source);

  const std::string& path() const { return source_->file; }
  const std::vector<SearchObjective>& objectives() const { return objectives_; }
  const optimizer::SearchSpec& spec() const { return spec_; }
  /// The evaluator's identity (the archive checks the variables and objectives itself).
  const std::map<std::string, std::string>& identity() const { return identity_; }
  const std::vector<double>& reference_point() const { return reference_point_; }
  std::vector<std::string> variable_keys() const;
  int budget() const { return budget_; }
  int batch() const { return batch_; }
  int initial_designs() const { return initial_designs_; }
  const ExternalEvaluatorSpec& evaluator_spec() const { return evaluator_; }

  /// The command evaluator; work folders under work_dir, by default ARCHIVE-STEM.runs next to `archive_path`.
  optimizer::Evaluator evaluator(const std::string& archive_path) const;
  /// The request document: {"liftopt", "seed", "objectives", "design": {name: value}, "config"}; a choice's
  /// value as the config writes it (a string or a number), an integer variable as an integer.
  nlohmann::json request(const optimizer::Design& d, std::uint64_t seed) const;

 private:
  struct Variable {
    std::string name;
    SearchVariable::Kind kind;
    std::vector<nlohmann::json> choices;
  };
  std::shared_ptr<const SpecSource> source_;
  std::vector<Variable> variables_;
  std::vector<SearchObjective> objectives_;
  optimizer::SearchSpec spec_;
  std::map<std::string, std::string> identity_;
  std::vector<double> reference_point_;
  int budget_ = 24, batch_ = 2, initial_designs_ = 8;
  ExternalEvaluatorSpec evaluator_;
};

}  // namespace liftopt::study
