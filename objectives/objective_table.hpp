#pragma once
#include <span>
#include <string_view>

#include "objectives/mill_objectives.hpp"

/// The closed family of objectives a search can optimise, one row each: the name the config and the archive use,
/// its unit, its keys in evaluation JSON, its labels in the tables and reports, and where its value sits in
/// MillObjectives. Every list of objectives (the [search] check, the JSON, the sweep table and CSV, the Pareto
/// report) is read off this table, so a new objective is one row here and its computation in mill_objectives.cpp.
namespace liftopt::objectives {

struct ObjectiveInfo {
  std::string_view name;             ///< in [search].objectives and the archive ("net_power" of "net_power:min")
  std::string_view unit;             ///< "W", "J", "J/contact"; "-" for a fraction
  std::string_view json_key;         ///< evaluation JSON's key of the mean: "net_power_W"
  std::string_view json_stderr_key;  ///< and of its standard error: "net_power_stderr_W"
  std::string_view label;            ///< in tables, before "[unit]": "net power"
  std::string_view report_label;     ///< in evaluate's report: "net power (torque x omega)"
  std::string_view report_unit;      ///< after the value in evaluate's report: "W", "of mass"
  int table_digits;                  ///< significant digits of the mean in sweep's table
  std::string_view description;      ///< what the figure is, in one line
  Estimate (*value)(const MillObjectives&);
  /// An objective of the grinding model: defined only for a config with an [ore] table (study/ore.cpp), so a
  /// search on it without one is refused and a report without one leaves it out.
  bool needs_ore = false;
};

/// Every objective, in the fixed order of the [search] message, the sweep table and its CSV columns.
std::span<const ObjectiveInfo> objective_table();

/// The row of `name` ("net_power"), or nullptr for a name that is no objective.
const ObjectiveInfo* find_objective(std::string_view name);

/// The row of `name`, for code that names an objective itself (a report's layout); throws std::out_of_range for
/// a name that is no objective, a mistake in liftopt rather than in the input.
const ObjectiveInfo& objective(std::string_view name);

}  // namespace liftopt::objectives
