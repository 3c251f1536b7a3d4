#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "optimizer/command_evaluator.hpp"
#include "study/document.hpp"
#include "study/spec.hpp"

/// A search's [search.evaluator] table: a user's own simulation (EDEM, Rocky, LIGGGHTS, a script) run as an
/// outside command for each design (optimizer/command_evaluator.hpp), read and checked like every other table
/// (file:line errors), with what it adds to the archive identity. Shared by the mill search and the generic
/// problem (study/generic_search.hpp).
///
///     [search.evaluator]
///     command = "/usr/bin/python3 {config_dir}/my_model.py"   # required; /bin/sh -c in the work folder
///     timeout_s = 600          # optional (default: none); the command's process group is killed past it
///     work_dir = "runs"        # optional (default: ARCHIVE-STEM.runs next to the archive); relative: to the config
///     version = "deck v3"      # optional: the user's own tag, part of the identity
///     inputs = ["deck.in"]     # optional: more files whose content is part of the identity
///     stderr_lines = 20        # optional: stderr lines quoted in a failed evaluation's reason
namespace liftopt::study {

/// The keys of [search.evaluator], in the order messages list them.
const std::vector<std::string>& evaluator_keys();

/// Reads `table` (the value of search.evaluator in `source`), appending each problem as
/// `WHERE: search.evaluator.KEY: what (got X; allowed Y)` to `problems`. Relative paths are taken from the
/// config's folder.
std::optional<ExternalEvaluatorSpec> read_evaluator_table(const SpecSource& source, const Node& table,
                                                          std::vector<std::string>& problems);

/// What the evaluator adds to the archive identity: evaluator.kind = "external", evaluator.command (as written),
/// evaluator.version, and evaluator.file.PATH = its FNV-1a fingerprint for each file the command names (a word
/// that is an existing file once {config_dir} is replaced; programs under /usr, /bin, /sbin, /lib are left out,
/// so that an update of the system does not refuse a resume) and each of `inputs`. timeout_s, work_dir and
/// stderr_lines are not in it: they change whether and where a design runs, not its result.
std::map<std::string, std::string> external_evaluator_identity(const ExternalEvaluatorSpec& e);

/// The root of the work folders: work_dir, or ARCHIVE-STEM.runs next to `archive_path`.
std::string evaluator_work_root(const ExternalEvaluatorSpec& e, const std::string& archive_path);

/// The command evaluator for `e`, its requests made by `request` and its results checked for `objectives`
/// (archive names).
optimizer::Evaluator external_evaluator(const ExternalEvaluatorSpec& e, const std::string& archive_path,
                                        const std::vector<std::string>& objectives, optimizer::RequestBuilder request);

}  // namespace liftopt::study
