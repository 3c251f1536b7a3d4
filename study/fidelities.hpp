#pragma once
#include <string>
#include <vector>

#include "study/document.hpp"

/// [search.fidelities]: the fidelity levels of a multi-fidelity mill search, cheapest first, each a set of config
/// keys applied on top of the config like --set (e.g. fewer measured revolutions):
///
///   [search.fidelities]
///   levels = ["one_revolution", "two_revolutions", "full"]   # cheapest first; the last is the full fidelity
///   one_revolution = { "run.measured_revolutions" = 1, "run.spinup_revolutions" = 0.5 }
///   two_revolutions = { "run.measured_revolutions" = 2 }
///   full = {}
///   rule = "design_then_level"   # optional: or "augmented_ei" (optimizer::FidelityRule)
///   cheap_cpu_share_max = 0.5     # optional: the cheaper levels' most share of the CPU seconds, in (0, 1]
///
/// The order is the `levels` array's (a TOML table keeps no order). Each level's resolved config is checked like
/// the config itself (study::MillSearch) before any DEM time is spent.
namespace liftopt::study {

struct FidelityLevelSpec {
  std::string name;
  std::vector<KeyValue> overrides;  ///< in key order
  std::vector<std::string> set_by;  ///< per override: "FILE:LINE:COLUMN: search.fidelities.NAME" for messages
};

/// Reads the [search.fidelities] table `table` of `source` (problems appended as "FILE:LINE:COLUMN: KEY: what",
/// warnings likewise). Checks: a `levels` array of at least 2 distinct names (none of "levels", "rule", "cheap_cpu_share_max"); a table (possibly empty) of
/// "section.key" = value for each, and no table that `levels` does not name; no override of a search.* key.
/// Whether a key exists and its value is allowed is checked when the level is applied (level_source, then
/// read_spec), as for --set.
/// `rule` and `cheap_share` receive the optional `rule` ("design_then_level" or "augmented_ei") and
/// `cheap_cpu_share_max` keys (left as they are when absent).
std::vector<FidelityLevelSpec> read_fidelities(const SpecSource& source, const Node& table, std::vector<std::string>& problems,
                                               std::vector<std::string>& warnings, std::string& rule, double& cheap_share);

/// `base` with `level`'s overrides set on top (each recorded as set by its line of the file); throws
/// core::InputError from set_value for a path no value can be set at.
SpecSource level_source(const SpecSource& base, const FidelityLevelSpec& level);

}  // namespace liftopt::study
