#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "optimizer/archive.hpp"
#include "optimizer/result_document.hpp"
#include "optimizer/search.hpp"

/// Ask / tell over a search archive: `ask` hands out the next designs to evaluate (reserving them in the
/// archive), whoever runs them (a job array, a user's own simulator) hands each result back with `tell`. Built on
/// the proposal code of run_search, so an archive is the same whichever way it is driven, and the two mix:
///
/// - Same designs, same seeds. The k-th evaluation handed out (k = 0, 1, ...: every ok or failed evaluation and
///   every reservation of the archive counts) has seed evaluation_seed(options.seed, k), as in run_search (k is
///   past every reservation's: one ended without a run keeps its index and seed, never handed out again). The
///   initial Latin hypercube is run_search's, in its order (invalid designs recorded and replaced as it does).
///   After it, each `ask` proposes as a resumed run_search does: a GP fit of everything told, the reserved designs
///   fantasised at their posterior mean (kriging believer), the proposal state restarted from the search seed.
/// - One transaction. `ask` opens the archive, reserves its designs in one BEGIN IMMEDIATE transaction and closes
///   it; so does `tell`. Two processes asking at once never get the same design: the archive's lock (an
///   exclusive flock on ARCHIVE.lock) admits one at a time, and ask and tell wait for it up to
///   AskTellSettings::lock_wait_s instead of being refused at once. A run_search (optimize) holds the lock for
///   its whole life, so ask and tell wait for it to finish, and are refused after lock_wait_s.
/// - Expiry. A reservation never told expires AskTellSettings::expire_after_h hours (default 24, stored in the
///   archive by the ask that sets it) after it was handed out. An expired reservation is handed out again by the
///   next ask first (same design, same seed, same id) before any new design. A late result for it is still
///   taken by `tell`, once: the first result told for an id is stored, any later one refused. An expired
///   reservation that is no design of the search (a value outside its domain, a choice the space does not have,
///   a design its constraint refuses: written by an outside driver or another liftopt) is not handed out again:
///   ask ends it as told by an invalid row holding the reason, as run_search does, and hands out a new design
///   in its place (AskTellSettings::note says which it ended).
/// - Budget. options.budget counts told + reserved evaluations (invalid designs are not run and not counted);
///   `ask` hands out fewer designs (or none) when it is reached, expired ones still.
/// - run_search (optimize --resume) on an archive with reservations runs the expired ones first (same design,
///   seed, id; telling them), counts the live ones as running (fantasised, in the budget) and leaves them for
///   their tell.
///
/// Not on NFS or other network file systems: the archive's flock and SQLite's WAL mode (a shared-memory index
/// beside the file) need locks and shared memory that every process sees, which NFS does not provide reliably;
/// two hosts could then be handed the same design or corrupt the archive. Keep the archive on a local disk of one
/// host and run every ask and tell there (job-array tasks reach it through that host, e.g. ssh), or let one
/// optimize run drive the evaluations (its MPI executor).
namespace liftopt::optimizer {

/// Settings of ask and tell besides the search's own (SearchOptions).
struct AskTellSettings {
  /// Hours after which a reservation never told is handed out again; stored in the archive. 0: the stored
  /// value (24 h when none was stored).
  double expire_after_h = 0;
  /// Seconds to wait for the archive's lock (another ask, tell or optimize holds it) before refusing.
  double lock_wait_s = 10;
  /// Unix time of the call [s]; 0: the clock. (Tests set it to move through expiry.)
  double now_s = 0;
  /// Key/values `ask` stores in the archive's meta table in its transaction (what re-creates the search, e.g.
  /// the config it was made from); keys must not be one of the archive's own.
  std::map<std::string, std::string> meta;
  /// Called by `ask` once its transaction is committed, with one line for each reservation it ended instead of
  /// handing it out (an expired one that is no design of the search: its id, design and reason).
  std::function<void(const std::string&)> note;
};

/// A design handed out by `ask`.
struct Proposal {
  std::int64_t id = 0;           ///< the reservation id, to give back to tell
  Design design;
  std::string design_json;       ///< {"name": value, ...} as the archive stores it
  std::uint64_t seed = 0;        ///< the seed to run it with
  std::int64_t submission = 0;   ///< its submission index (the seed is made from it)
  bool handed_out_again = false; ///< an expired reservation handed out once more
  double expires_at_s = 0;       ///< Unix time after which it is handed out again [s]
};

/// Hands out up to `count` designs of the search stored at `archive_path` (created when missing), reserving them;
/// fewer when the budget is reached or the space is exhausted. options.archive_path, .resume and .overwrite are
/// not used (the archive is always continued); options.identity and .seed are checked against the archive as a
/// resume does (every difference listed). Throws core::InputError for bad input or a refused archive.
std::vector<Proposal> ask(const std::string& archive_path, const SearchSpec& spec, const SearchOptions& options,
                          std::size_t count, const AskTellSettings& settings = {});

/// What `tell` stored.
struct Told {
  EvaluationRecord record;  ///< the evaluation as archived (ok or failed)
  Reservation reservation;  ///< the reservation it ends
  int finished = 0;         ///< ok + failed evaluations in the archive now
  int reserved = 0;         ///< reservations still waiting for their result
};

/// Stores the result of reservation `id` (ok: `result.evaluation` in the minimised sense, one mean per objective,
/// stderrs empty or one each, NaN for unknown; not ok: failed with `result.error`) as an evaluation and ends the
/// reservation, in one transaction. Refused (core::InputError) for an id never handed out or already told, or
/// an evaluation with the wrong number of objectives. A reservation that is no design of the search (a value
/// outside its domain, a choice the space does not have, a design its constraint refuses) is ended as told by an
/// invalid row holding the reason, as run_search ends one, that transaction committed, and its result refused
/// (core::InputError, naming the id, the design and the reason): nothing of the result is stored. A later tell
/// for a reservation so ended (by tell, ask or run_search) is refused with the reason its invalid row holds.
Told tell(const std::string& archive_path, const SearchSpec& spec, const SearchOptions& options, std::int64_t id,
          const ResultDocument& result, const AskTellSettings& settings = {});

/// A reservation as `liftopt ask --list` shows it.
struct ReservationState {
  Reservation reservation;
  bool expired = false;
  double expires_at_s = 0;  ///< Unix time [s]
};

/// The reservations not yet told of a stored search, oldest first, without taking its lock (read only).
std::vector<ReservationState> open_reservations(const ArchiveContents& archive, double now_s = 0);

/// Unix time now [s].
double unix_now_s();

}  // namespace liftopt::optimizer
