#include "study/search_problem.hpp"

#include "study/evaluation.hpp"
#include "study/external_evaluator.hpp"
#include "study/generic_search.hpp"
#include "study/search_space.hpp"

namespace liftopt::study {

SearchProblem read_search_problem(std::shared_ptr<const SpecSource> source) {
  SearchProblem p;
  if (is_generic_problem(*source)) {
    auto g = std::make_shared<const GenericSearch>(source);
    p.objectives = g->objectives();
    p.spec = g->spec();
    p.identity = g->identity();
    p.reference_point = g->reference_point();
    p.variable_keys = g->variable_keys();
    p.budget = g->budget(), p.batch = g->batch(), p.initial_designs = g->initial_designs();
    p.command = g->evaluator_spec().command;
    p.evaluator = [g](int, const std::string& archive) { return g->evaluator(archive); };
    p.work_root = [g](const std::string& archive) { return evaluator_work_root(g->evaluator_spec(), archive); };
    p.owner = g;
    return p;
  }
  auto m = std::make_shared<const MillSearch>(source);
  const MillSpec& base = m->base();
  p.objectives = m->objectives();
  p.spec = m->spec();
  p.identity = m->identity();
  p.reference_point = m->reference_point();
  p.variable_keys = m->variable_keys();
  p.budget = base.search.budget, p.batch = base.search.batch, p.initial_designs = base.search.initial_designs;
  p.warnings = base.warnings;
  if (!m->external())
    for (auto& w : check_search_stop_targets(base)) p.warnings.push_back(std::move(w));
  if (m->external()) {
    p.command = base.search.evaluator->command;
    p.evaluator = [m](int, const std::string& archive) { return m->external_evaluator(archive); };
    p.work_root = [m](const std::string& archive) { return evaluator_work_root(*m->base().search.evaluator, archive); };
  } else {
    p.evaluator = [m](int threads, const std::string&) { return m->dem_evaluator(threads); };
    p.levels = m->level_names();
    if (!p.levels.empty()) p.level_evaluator = [m](int threads) { return m->dem_level_evaluator(threads); };
    const optimizer::SearchOptions so = m->search_options(0);
    p.fidelity_rule = so.fidelity_rule;
    p.cheap_cpu_share_max = so.cheap_cpu_share_max;
    p.work_root = [](const std::string&) { return std::string(); };
  }
  p.owner = m;
  return p;
}

}  // namespace liftopt::study
