#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "optimizer/design_space.hpp"

/// The SQLite archive of one search: every finished evaluation, committed as soon as it finishes, and what the
/// evaluations depend on (the archive's identity), so that a resumed search never mixes two kinds of result.
namespace liftopt::optimizer {

/// Layout of the archive's tables. 1: means/stderrs/design values as space-separated text, no identity (refused:
/// its rows cannot be checked against the settings that made them). 2: JSON arrays, identity, reference point.
/// 3: as 2, plus the table of reservations handed out by `ask` (optimizer/ask_tell.hpp). A version-2 archive
/// is read as it is and gets the (empty) table when it is opened to be continued; a liftopt that writes version
/// 2 refuses a version-3 archive without writing to it (it finds a table it does not know). 4: as 3, plus each
/// evaluation's fidelity level (column `level`: the level's name, NULL in a single-fidelity search) and the meta
/// `fidelity_levels` (the ordered level names, cheapest first, the last the full fidelity; absent in a
/// single-fidelity search); the same design may be stored once per level. A version-2 or -3 archive continued
/// gets the (NULL) column; an older liftopt refuses a version-4 archive by its schema_version.
inline constexpr int archive_schema_version = 4;
/// The oldest layout this liftopt reads and continues (upgraded to archive_schema_version when continued).
inline constexpr int archive_oldest_readable_schema = 2;

/// liftopt's version ("0.2.0"), the git commit it was built from ("3894d39abcd1", "unknown" outside a git
/// checkout) and whether the tree had uncommitted changes, all taken at build time.
std::string liftopt_version();
std::string liftopt_commit();
bool liftopt_modified();
/// One string of the three, as archived with every evaluation: "0.2.0+3894d39abcd1" or "0.2.0+3894d39abcd1.modified".
std::string liftopt_build();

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
  std::vector<double> means, stderrs; ///< a NaN standard error is "unknown" (stored as JSON null)
  std::string extra_json;             ///< what the evaluator added (may be empty)
  std::string error;                  ///< failed: the error; invalid: the reason
  double wall_s = 0;
  std::uint64_t seed = 0;             ///< the seed the evaluator was given, all 64 bits
  std::string version;                ///< liftopt_build() of the liftopt that ran it
  std::string level;                  ///< the fidelity level's name; "" in a single-fidelity search
};

/// A design handed out by `ask` and not yet evaluated here, or told since (optimizer/ask_tell.hpp).
struct Reservation {
  std::int64_t id = 0;             ///< the reservation id (never reused)
  Design design;
  std::string design_json;
  std::uint64_t seed = 0;          ///< the evaluation seed, fixed at reservation
  std::int64_t submission = 0;     ///< submission index the seed was made from
  double reserved_at_s = 0;        ///< Unix time of its latest hand-out [s]
  int handed_out = 1;              ///< how often it was handed out (more than once once it expired)
  std::int64_t evaluation_id = 0;  ///< the evaluation its result was stored as; 0 while reserved
  double told_at_s = 0;            ///< Unix time of its result [s]; 0 while reserved
  bool told() const { return evaluation_id != 0; }
};

/// How an archive is opened.
struct ArchiveOptions {
  bool resume = false;                ///< an existing archive is continued (a missing one is created)
  bool overwrite = false;             ///< an existing liftopt archive is replaced by a new, empty one
  bool allow_version_change = false;  ///< resume an archive made by another liftopt version or commit
  std::vector<std::string> objectives;  ///< names (minimised sense), stored and checked; every row must have as many
  std::vector<std::string> variables;   ///< names in Design::values order, stored and checked
  /// Fidelity level names, cheapest first (the last is the full fidelity); empty for a single-fidelity search.
  /// Stored as meta fidelity_levels and checked on resume like the identity.
  std::vector<std::string> levels;
  /// What decides an evaluation's result, key -> value as JSON text (e.g. "config.mill.speed_rpm" -> "71"). A
  /// resume must hold the same keys and values; the archive adds liftopt.version and liftopt.commit itself.
  std::map<std::string, std::string> identity;
  /// Seconds to wait for another liftopt's lock on the archive before refusing (0: refuse at once).
  double lock_wait_s = 0;
  /// What a refused continuation is called in messages ("--resume", "ask").
  std::string continuation = "--resume";
};

/// Default time after which a reservation never told is handed out again [s] (24 h).
inline constexpr double default_reservation_expiry_s = 24 * 3600.0;

/// An open archive file (WAL mode), held by one process at a time.
///
/// On disk the archive takes an exclusive flock() on the side file ARCHIVE.lock, which holds the owner's PID,
/// for as long as it is open: a second liftopt on the same archive is refused naming that PID, and a killed
/// owner's lock goes with its process. SQLite's own locks are no substitute: they are held only for the length
/// of one transaction, while a search holds its archive for hours between them, and two writers would interleave
/// their evaluations (or, before opening, one would replace the file the other writes to).
///
/// A file that is not a liftopt archive (no liftopt meta, or tables liftopt does not write) is refused and never
/// written to; a damaged file or row is core::InputError naming the file and the row id.
class Archive {
 public:
  /// Opens `path` (":memory:" or "" for none on disk). A new archive stores `definition` and `options`'
  /// objectives, variables and identity; an existing one is refused unless `options.resume` (then it must hold
  /// the same, and every difference is listed) or `options.overwrite`.
  Archive(const std::string& path, const std::string& definition, const ArchiveOptions& options);
  /// Reopens an archive to read it or to resume it with the definition alone (identity not checked).
  Archive(const std::string& path, const std::string& definition, bool resume);
  ~Archive();
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  /// Every stored evaluation, in order of completion, each checked (throws core::InputError on a damaged row).
  std::vector<EvaluationRecord> load() const;
  /// Stores and commits one evaluation (sets its id and version); a design already stored at the record's level
  /// is not stored again (id 0).
  void append(EvaluationRecord& record);
  /// The stored search definition.
  std::string definition() const;
  /// A value of the archive's key/value table ("" when absent), e.g. "reference_point".
  std::string meta(const std::string& key) const;
  /// Sets a value of the key/value table (committed at once).
  void set_meta(const std::string& key, const std::string& value);
  /// The stored hypervolume reference point (empty until the search fixed one).
  std::vector<double> reference_point() const;
  void set_reference_point(const std::vector<double>& point);

  /// Every reservation (reserved and told), by id.
  std::vector<Reservation> reservations() const;
  /// Stores a new reservation (sets its id).
  void reserve(Reservation& r);
  /// Hands an expired reservation out again at `now_s` (same design, seed and id).
  void hand_out_again(std::int64_t id, double now_s);
  /// Marks a reservation told: its result is evaluation `evaluation_id`.
  void mark_told(std::int64_t id, std::int64_t evaluation_id, double now_s);
  /// The time after which a reservation never told expires [s] (stored; default_reservation_expiry_s).
  double reservation_expiry_s() const;
  void set_reservation_expiry_s(double seconds);
  /// One write transaction around several calls (BEGIN IMMEDIATE: taken at once, so no two writers interleave).
  void begin();
  void commit();
  void rollback() noexcept;

 private:
  friend struct ArchiveContents read_archive(const std::string& path);
  friend struct ArchiveContents read_archive_locked(const std::string& path, double lock_wait_s);
  Archive() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What `read_archive` finds in a stored search.
struct ArchiveContents {
  std::string definition;                 ///< variables and objectives, as text
  std::vector<std::string> objectives;    ///< names, in order (minimised sense); none in a sweep's archive
  std::vector<std::string> variables;     ///< names, in order (the order of Design::values)
  /// Fidelity level names, cheapest first (the last is the full fidelity); empty for a single-fidelity search.
  std::vector<std::string> levels;
  std::map<std::string, std::string> identity;  ///< as stored (see ArchiveOptions::identity)
  std::vector<double> reference_point;    ///< empty when the search never fixed one
  std::vector<EvaluationRecord> evaluations;
  std::vector<Reservation> reservations;  ///< empty for a version-2 archive
  double reservation_expiry_s = default_reservation_expiry_s;
  std::map<std::string, std::string> meta;  ///< the whole key/value table
};

/// Reads a stored search without knowing its definition (for `liftopt pareto ARCHIVE`); throws
/// core::InputError when the file is missing, is not a liftopt archive or is damaged. It takes no lock: the front
/// of a search still running can be read.
ArchiveContents read_archive(const std::string& path);

/// read_archive under the archive's lock (ARCHIVE.lock), waited for up to `lock_wait_s` seconds: for ask and tell,
/// whose reads must not see an archive another ask is creating or writing. Throws core::InputError when the lock
/// is not had in time.
ArchiveContents read_archive_locked(const std::string& path, double lock_wait_s);

/// Ends reservation `r`, which is no design of the search for `reason` (a value outside its domain, a choice the
/// space lacks, refused by the constraint), as told by an invalid row holding the reason: the row of `records`
/// with its values when there is one, else a new row of its design as handed out (the space cannot write a choice
/// it does not have) at `level`, appended to the archive and to `records`. Such a reservation is never run: its
/// result could not be stored as the design it names. In the caller's transaction; the row's id.
std::int64_t end_reservation_as_invalid(Archive& archive, std::vector<EvaluationRecord>& records, const Reservation& r,
                                        const std::string& reason, const std::string& level, double now_s);

}  // namespace liftopt::optimizer
