#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "optimizer/archive.hpp"
#include "study/search_objective.hpp"

/// A stored search, sweep or calibration as a table: one flat row per evaluation with its objectives in the sense
/// they are reported in, for programs (the Python module's load_archive(), a data frame).
namespace liftopt::study {

/// An objective as an archive names it ("net_power:min", "kinetic_energy:max", "f1"): the archive holds the
/// minimised value the search saw, so a ":max" objective is stored negated.
struct ArchivedObjective : SearchObjective {
  std::string mean_key;      ///< its column: the evaluation JSON's key ("net_power_W"), else the name ("f1")
  std::string stderr_key;    ///< "net_power_stderr_W", else NAME_stderr
};

/// The objective an archive names `archive_name` (its direction after the last colon, ":min" when none).
ArchivedObjective archived_objective(const std::string& archive_name);

/// Every evaluation of `a`, in order of completion, one object each with these keys in this order:
/// - id, status ("ok", "failed", "invalid");
/// - each design variable by name (null where it is inactive; a choice as its bare label), leaving out a variable
///   no evaluation sets (a sweep's archive key "design_hash" is a hash, not a design value), then the keys of the
///   stored designs that are no variable (a sweep's swept keys);
/// - each objective's mean and standard error in the reported sense (null when unknown or not ok), then the
///   other figures of the objective table that the evaluations' own results hold (a sweep stores no objectives);
/// - wall_s, seed, version, error (null when none).
nlohmann::ordered_json archive_rows(const optimizer::ArchiveContents& a);

/// What the archive is about: path, definition, objectives (name, direction, unit, archive_name, mean_key,
/// stderr_key), variables, identity (each value as the JSON it is stored as), reference_point (the minimised sense
/// the hypervolume is taken in; empty until the search fixed one), evaluations and ok (counts).
nlohmann::ordered_json archive_summary(const std::string& path, const optimizer::ArchiveContents& a);

}  // namespace liftopt::study
