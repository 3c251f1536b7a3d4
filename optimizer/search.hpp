#pragma once
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include "optimizer/archive.hpp"
#include "optimizer/cokriging.hpp"
#include "optimizer/design_space.hpp"
#include "optimizer/executor.hpp"
#include "optimizer/gaussian_process.hpp"
#include "optimizer/pareto.hpp"

/// The search driver: initial Latin hypercube, then rounds of GP-surrogate proposals (EHVI for 2-3 objectives,
/// ParEGO for 4 or more), evaluated through an executor and committed to the archive one by one.
///
/// A multi-fidelity search (SearchOptions::levels with two or more names, run with a LevelEvaluator) runs the
/// initial Latin hypercube at the cheapest level and its first valid designs (a nested subset, which makes the
/// recursive co-kriging exact; Le Gratiet & Garnier 2014, section 3) at every higher level; each round then fits
/// one recursive co-kriging model per objective (optimizer/cokriging.hpp: Kennedy & O'Hagan 2000 in Le Gratiet &
/// Garnier's form) on the levels that have data and picks design and level by Huang et al.'s (2006) augmented EI,
/// EHVI for several objectives (optimizer/multifidelity_acquisition.hpp), with each level's cost its measured
/// mean wall time per evaluation. Only full-fidelity rows make the front and the hypervolume.
namespace liftopt::optimizer {

/// What is searched: the design space and the objective names (all minimised; the caller flips maximised ones).
struct SearchSpec {
  DesignSpace space;
  std::vector<std::string> objectives;
  /// Text identifying the search (variables and objectives), stored in and checked against the archive.
  std::string definition() const;
};

/// How the acquisition is maximised: a candidate pool (random designs + perturbations of the incumbent front),
/// then BOBYQA polish of the continuous variables of the best few.
struct AcquisitionOptions {
  /// automatic: exact EHVI for 2-3 objectives, ParEGO for 1 or 4+; or force one of them.
  enum class Kind { automatic, ehvi, parego } kind = Kind::automatic;
  int random_candidates = 1000;
  int perturbed_candidates = 400;
  int polish_starts = 4;
  int polish_evaluations = 150;
  double parego_rho = 0.05;
};

/// One line of progress: the evaluation just finished and where the search stands, or (record null) a note.
struct Progress {
  const EvaluationRecord* record = nullptr;  ///< its `level` names the fidelity level ("" in single fidelity)
  /// With no record: what the search did besides an evaluation, one line (e.g. a reservation of `ask` ended
  /// as told by an evaluation of the same design, without running it again).
  std::string note;
  int finished = 0;        ///< evaluations run (ok + failed), including those of a resumed archive
  int budget = 0;
  double hypervolume = 0;  ///< of the ok evaluations so far, w.r.t. the current reference point
  double elapsed_s = 0;
  double remaining_s = 0;  ///< estimate from this session's evaluation rate
  double cpu_s = 0;        ///< sum of the wall_s of every evaluation of the archive (all levels)
  /// CPU seconds (wall_s summed) spent at each fidelity level, cheapest first (one entry in single fidelity).
  std::vector<double> level_cpu_s;
};

/// Which executor runs the evaluations.
enum class ExecutorKind { processes, threads };

/// How a multi-fidelity search picks the next evaluation's level (docs/multifidelity.md has the measurements).
enum class FidelityRule {
  /// Design first by the full-fidelity acquisition, then the cheapest level still uncertain there
  /// (choose_design_then_level, after Kandasamy et al. 2016), with the cheaper levels run there too where their
  /// cross-validation contradicts their emulator (nested_levels).
  design_then_level,
  /// Design and level together by Huang et al.'s augmented EI (choose_design_and_level).
  augmented_ei,
};

/// Settings of a search (Ceres-style options; every field has a usable default).
struct SearchOptions {
  int budget = 50;                      ///< evaluations to run (ok + failed; invalid designs are not run)
  int batch_q = 1;                      ///< proposals per round (kriging believer)
  int jobs = 1;                         ///< evaluations at once
  int initial_designs = 0;              ///< Latin hypercube size; 0: 2 (d + 1) for d variables, at least 6
  std::uint64_t seed = 1;
  std::string archive_path;             ///< "" or ":memory:" keeps the archive in memory
  bool resume = false;
  bool overwrite = false;               ///< replace an existing archive (otherwise a new search refuses it)
  bool allow_version_change = false;    ///< resume an archive made by another liftopt build
  /// What decides an evaluation's result besides the design (the evaluator and its settings), key -> JSON text;
  /// stored in the archive with the search seed and checked on resume (see ArchiveOptions::identity).
  std::map<std::string, std::string> identity;
  ExecutorKind executor = ExecutorKind::processes;
  /// When set, builds the executor instead (e.g. MPI ranks); `executor` is then ignored.
  std::function<std::unique_ptr<Executor>(const LevelEvaluator&, std::size_t jobs)> make_executor;
  /// Fidelity level names, cheapest first; the last is the full fidelity. Empty: a single-fidelity search (one
  /// name: the same search, its rows labelled with that name). Two or more: the multi-fidelity search (see
  /// above), stored in the archive (meta fidelity_levels) and checked on resume.
  std::vector<std::string> levels;
  /// Designs of the initial Latin hypercube also run at each higher level (the first valid ones, nested);
  /// 0: max(3, ceil(initial / 3)). Multi-fidelity only.
  int initial_high_designs = 0;
  /// Most share of the CPU seconds the levels below the full one may take (multi-fidelity only): a proposal at
  /// a cheap level that would take their share of all CPU seconds spent (plus the expected cost of the running
  /// evaluations and of this one) above it goes to the full level instead. Augmented EI alone over-sampled the
  /// cheap level (Currin, docs/multifidelity.md: 171 cheap and 3 full runs in 2 of 10 seeds); half keeps at
  /// least half of the budget for the points that are reported. The initial design's share is what it is.
  double cheap_cpu_share_max = 0.5;
  FidelityRule fidelity_rule = FidelityRule::design_then_level;
  /// Stop submitting new evaluations once the archive's evaluations (all levels, earlier sessions included)
  /// have spent this many CPU seconds (the sum of their wall_s); 0: no CPU budget. `budget` still applies.
  double cpu_budget_s = 0;
  /// Hypervolume reference point (minimised units), stored in the archive when the search starts. Empty: fixed
  /// once the first `initial_designs` evaluations (ok or failed) are in, from their ok values: the worst value
  /// of each objective plus 10 % of its range (1e-12 + 10 % of |worst| when the range is zero), and stored. Until
  /// then the same rule over all ok values so far stands in. A stored point is never moved.
  std::vector<double> reference_point;
  GpFitOptions gp;
  AcquisitionOptions acquisition;
  std::function<void(const Progress&)> progress;
  /// Problems with these options (empty when fine).
  std::vector<std::string> problems() const;
};

/// What a search returns: the whole archive, the Pareto front and its hypervolume.
struct SearchResult {
  std::vector<EvaluationRecord> evaluations;  ///< archive order (includes failed and invalid)
  std::vector<std::size_t> pareto;            ///< indices into evaluations of the reported Pareto front
  /// Values the front was chosen on: the observed means, or the GP posterior means when any evaluation reports a
  /// standard error (noisy objectives), one row per evaluation (empty rows for failed/invalid).
  std::vector<std::vector<double>> front_values;
  std::vector<double> reference_point;
  double hypervolume = 0;                     ///< of front_values over the front
  /// Of the non-dominated observed means (what `liftopt pareto` reports); equals `hypervolume` without noise.
  double observed_hypervolume = 0;
  int ok = 0, failed = 0, invalid = 0;
  double wall_s = 0;
  bool exhausted = false;                     ///< stopped early: no new valid design could be found
};

/// State carried from one proposal round to the next (warm-start hyperparameters, random stream).
struct ProposalState {
  std::mt19937_64 rng{1};
  std::vector<std::optional<GpHyperparameters>> hyper;  ///< per objective
  std::optional<GpHyperparameters> scalarised_hyper;    ///< ParEGO
  std::vector<std::optional<CoKrigingHyperparameters>> cokriging_hyper;  ///< per objective (multi-fidelity)
};

/// A design and the fidelity level to run it at (multi-fidelity search).
struct LevelDesign {
  Design design;
  int level = 0;
  /// A run at a cheaper level of the design of the next entry (nested_levels), worth its CPU only with that run.
  bool nested = false;
};

/// The fidelity level index of an archived evaluation in `levels` (0 when `levels` has fewer than two names; -1
/// for a row without a level, e.g. an invalid design, which is run at none).
int level_index(const std::vector<std::string>& levels, const EvaluationRecord& record);

/// Each level's measured cost: the mean wall_s of its ok and failed evaluations (NaN for a level without one).
std::vector<double> measured_level_costs(const std::vector<EvaluationRecord>& records, const std::vector<std::string>& levels);

/// CPU seconds (wall_s summed) of the ok and failed evaluations at each level.
std::vector<double> level_cpu_seconds(const std::vector<EvaluationRecord>& records, const std::vector<std::string>& levels);

/// The multi-fidelity counterpart of propose_batch (options.levels has two or more names): `q` new (design,
/// level) pairs, never one already run or running at its level, chosen by the fidelity rule on co-kriging
/// models of the finished evaluations with each level's measured cost and the cap on the cheap levels' CPU
/// share (SearchOptions::cheap_cpu_share_max); running ones are fantasised at their level. With
/// design_then_level a chosen design may come with runs at cheaper levels too (nested_levels), just before it and
/// marked `nested`, so that more than `q` pairs can come back. run_search submits such a group whole, or, when
/// the budget (SearchOptions::budget, or cpu_budget_s by the levels' measured costs) would end inside it, its
/// chosen run alone.
std::vector<LevelDesign> propose_fidelity_batch(const SearchSpec& spec, const std::vector<EvaluationRecord>& finished,
                                                const std::vector<LevelDesign>& running, std::size_t q,
                                                const std::vector<double>& reference_point, const SearchOptions& options,
                                                ProposalState& state);

/// Chooses `q` new designs given the finished evaluations and the ones still running (fantasised at their
/// posterior mean). Exposed for benchmarks and tests; run_search calls it.
std::vector<Design> propose_batch(const SearchSpec& spec, const std::vector<EvaluationRecord>& finished,
                                  const std::vector<Design>& running, std::size_t q,
                                  const std::vector<double>& reference_point, const SearchOptions& options,
                                  ProposalState& state);

/// The reference point of SearchOptions::reference_point when it is empty (see there).
std::vector<double> automatic_reference_point(const std::vector<std::vector<double>>& values, std::size_t objectives);

/// Runs (or resumes) a search. Invalid designs never reach the evaluator; a failed evaluation does not stop it.
/// An archive holding reservations of `ask` (optimizer/ask_tell.hpp): the expired ones are run first (same
/// design, seed and id; their result tells them), the live ones count as running (fantasised, in the budget) and
/// are left for their own `tell`.
SearchResult run_search(const SearchSpec& spec, const Evaluator& evaluator, const SearchOptions& options);
/// The same with a level-aware evaluator: the multi-fidelity search when options.levels has two or more names,
/// otherwise the single-fidelity one with every evaluation at level 0.
SearchResult run_search(const SearchSpec& spec, const LevelEvaluator& evaluator, const SearchOptions& options);

// Pieces shared by run_search and ask/tell (optimizer/ask_tell.hpp), so that an archive is the same whichever
// way it is driven.

/// SplitMix64 (Steele, Lea & Flood 2014): one well-mixed 64-bit value from another.
std::uint64_t splitmix64(std::uint64_t x);
/// The seed of the evaluation submitted `submission`-th (0-based, counting every ok or failed evaluation and
/// every reservation of the archive): splitmix64(search_seed * 0x100000001B3 + submission).
std::uint64_t evaluation_seed(std::uint64_t search_seed, std::uint64_t submission);
/// Size of the initial Latin hypercube: options.initial_designs, or 2 (d + 1) for d variables (at least 6).
int initial_design_count(const DesignSpace& space, const SearchOptions& options);
/// Designs of it run at each higher fidelity level: options.initial_high_designs, or max(3, ceil(n / 3)) of the
/// n, never more than n.
int initial_high_design_count(const DesignSpace& space, const SearchOptions& options);

/// The initial design as run_search hands it out: the Latin hypercube of `n` designs drawn from
/// mt19937_64(seed), in order, without those in `seen`; `rng` continues that stream and draws the replacement
/// of an invalid one (random_new_design), so a replacement too is the same whoever draws it.
struct InitialDesign {
  std::deque<Design> designs;
  std::mt19937_64 rng;
};
InitialDesign initial_design(const DesignSpace& space, int n, std::uint64_t seed, const DesignSet& seen);

/// A random valid design not in `seen` (not the same as any of it; std::nullopt after 2000 tries).
std::optional<Design> random_new_design(const DesignSpace& space, const DesignSet& seen, std::mt19937_64& rng);

/// The reference point fixed once the first `initial` evaluations (ok or failed) are in, from their ok values
/// (SearchOptions::reference_point); empty while fewer are in.
std::vector<double> initial_reference_point(const std::vector<EvaluationRecord>& records, int initial, std::size_t objectives);

/// Throws core::InputError listing what is wrong with `options` for `spec` (SearchOptions::problems and more).
void check_search(const SearchSpec& spec, const SearchOptions& options);

/// Opens the archive of a search as run_search does (options.archive_path, .resume, .overwrite, the identity
/// with the search seed), stores options.reference_point in it or checks it against the stored one; `reference`
/// gets the archive's point (empty until fixed). `archive` adds lock_wait_s and continuation.
std::unique_ptr<Archive> open_search_archive(const SearchSpec& spec, const SearchOptions& options,
                                             std::vector<double>& reference, const ArchiveOptions& archive = {});

/// Result of a finished/stored search without running anything (front, hypervolume) from archive records. With
/// options.levels of two or more names only the full-fidelity (last level's) rows make the front and the
/// hypervolumes; the counts are of every row.
SearchResult summarise(const SearchSpec& spec, std::vector<EvaluationRecord> evaluations,
                       const SearchOptions& options);

}  // namespace liftopt::optimizer
