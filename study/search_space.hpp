#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "optimizer/design_space.hpp"
#include "optimizer/executor.hpp"
#include "study/document.hpp"
#include "study/spec.hpp"

/// The mill's search space: the [search] table's design variables as the optimizer's DesignSpace, with the
/// conditions the mill implies, and a design turned into typed settings, checked and evaluated.
namespace liftopt::study {

/// The search space of a config's [search] table, with the conditions the mill implies: a profile's own keys
/// only when that profile is chosen, and no lifter keys at all when the count is 0.
struct MillSpace {
  optimizer::DesignSpace space;
  std::vector<SearchVariable> variables;  ///< in space order
};

/// Builds the space of `c.search`; `constraint` says why a design is invalid ("" when it is valid). Throws
/// core::InputError for variables that no design could use.
MillSpace mill_space(const MillSpec& c, const std::function<std::string(const optimizer::Design&)>& constraint);

/// The typed settings that make a design: one per active variable.
std::vector<KeyValue> design_values(const MillSpace& space, const optimizer::Design& d);

/// A choice's label without the quotes its config text has ("rectangular" for "\"rectangular\"").
std::string choice_label(const std::string& choice_text);

/// Why the design cannot be run ("" when it can): its settings on top of `base` fail the config check, or its
/// lifter layout fails a geometry rule. Problems are joined with "; ".
std::string design_problems(const SpecSource& base, const MillSpace& space, const optimizer::Design& d);

/// Simulates a design (its settings on top of `base`, the run's seed `seed` with all 64 bits, `threads` DEM threads
/// when the config says 0) and returns its objectives as the optimizer minimises them (a maximised one negated),
/// with their standard errors. Throws core::RunError when the run fails, its energy balance does not close (unless
/// allowed), or an objective is undefined.
optimizer::Evaluation evaluate_design(const SpecSource& base, const MillSpace& space, const optimizer::Design& d,
                                      const std::vector<ObjectiveSpec>& objectives, std::uint64_t seed, int threads);

}  // namespace liftopt::study
