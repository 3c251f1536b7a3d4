#pragma once
#include <string>
#include <vector>

#include "optimizer/executor.hpp"

/// The result document a simulation run outside liftopt hands back: what an external evaluator command writes
/// and what `liftopt tell` reads. One format for both, so a user's driver script works either way.
///
///     {"objectives": {"net_power": {"mean": 812.4, "stderr": 3.1}, "kinetic_energy": 5.2},
///      "extra": {...anything, stored verbatim...}}
///     {"error": "the solver diverged at t = 1.2 s"}
///
/// Each searched objective appears under its bare name ("net_power", not "net_power:min") in its own sense and
/// unit (a maximised objective is not negated); a plain number is a mean with an unknown standard error.
/// Objectives the search does not use are ignored; "extra" is optional.
namespace liftopt::optimizer {

/// A read result document: a finished evaluation, or the error the simulation reported.
struct ResultDocument {
  bool ok = false;
  Evaluation evaluation;  ///< ok: means/stderrs in the minimised sense of `objectives` (a NaN stderr: unknown)
  std::string error;      ///< not ok: the simulation's own reason
};

/// Reads `text` (from `where`, e.g. the file name, for messages) for the objectives named as the archive names
/// them ("net_power:min", "f2:max"). Throws core::InputError naming `where` and the key when the text is not
/// JSON, not an object, has neither "objectives" nor "error", lacks a searched objective, or gives a mean or
/// standard error that is not a finite number (a standard error must also be >= 0).
ResultDocument read_result_document(const std::string& text, const std::string& where,
                                    const std::vector<std::string>& objectives);

/// The bare name of an archive objective name: "net_power" for "net_power:min".
std::string bare_objective_name(const std::string& archive_name);
/// Whether an archive objective name is maximised ("...:max").
bool objective_is_maximised(const std::string& archive_name);

}  // namespace liftopt::optimizer
