#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "optimizer/design_space.hpp"

/// The SQLite archive of one search: every finished evaluation, committed as soon as it finishes.
namespace liftopt::optimizer {

/// Outcome of one evaluation.
enum class Status { ok, failed, invalid };

/// "ok", "failed" or "invalid".
const char* status_name(Status s);

/// One archived evaluation. `means`/`stderrs` are in the minimised sense the search saw.
struct EvaluationRecord {
  std::int64_t id = 0;                ///< row id, in order of completion
  Design design;
  std::string design_json;            ///< {"name": value, ...} for people and other tools
  Status status = Status::ok;
  std::vector<double> means, stderrs;
  std::string extra_json;             ///< what the evaluator added (may be empty)
  std::string error;                  ///< failed: the error; invalid: the reason
  double wall_s = 0;
  std::uint64_t seed = 0;
  std::string version;                ///< liftopt version that ran it
};

/// An open archive file (WAL mode). Holds the search definition; a resumed archive must match it.
class Archive {
 public:
  /// Opens `path` (":memory:" or "" for none on disk). A new file gets `definition`; an existing one must hold
  /// the same definition and is only reopened with `resume` (otherwise core::InputError: refuse to mix searches).
  Archive(const std::string& path, const std::string& definition, bool resume);
  ~Archive();
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  /// Every stored evaluation, in order of completion.
  std::vector<EvaluationRecord> load() const;
  /// Stores and commits one evaluation (sets its id and version); a design already stored is not stored again.
  void append(EvaluationRecord& record);
  /// The stored search definition.
  std::string definition() const;
  /// A value of the archive's key/value table ("" when absent), e.g. "objectives" or "variables".
  std::string meta(const std::string& key) const;
  /// Sets a value of the key/value table (committed at once).
  void set_meta(const std::string& key, const std::string& value);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What `read_archive` finds in a stored search.
struct ArchiveContents {
  std::string definition;                 ///< variables and objectives, as text
  std::vector<std::string> objectives;    ///< names, in order (minimised sense)
  std::vector<std::string> variables;     ///< names, in order (the order of Design::values)
  std::vector<EvaluationRecord> evaluations;
};

/// Reads a stored search without knowing its definition (for `liftopt pareto ARCHIVE`); throws
/// core::InputError when the file is missing or is not a liftopt archive.
ArchiveContents read_archive(const std::string& path);

}  // namespace liftopt::optimizer
