#pragma once
#include <nlohmann/json_fwd.hpp>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "study/spec.hpp"
#include "study/mill_case.hpp"
#include "study/progress.hpp"
#include "dem/run_record.hpp"
#include "objectives/mill_objectives.hpp"

/// One design, simulated and measured: shared by evaluate, sweep, optimize and calibrate.
namespace liftopt::study {

struct Evaluation {
  MillCase mill_case;
  dem::RunRecord run;
  objectives::MillObjectives objectives;
};

/// What a run will cost and whether its time step is safe, worked out before any DEM time is spent.
struct RunPlan {
  int particles = 0;                 ///< as the filler places them (the run places the same)
  double timestep_s = 0;             ///< the step the run will use
  double critical_timestep_s = 0;    ///< the DEM's stability scale: Rayleigh time (Hertz) or sqrt(m_min / k_max) (linear)
  double settle_steps_max = 0;       ///< settling stops earlier once the charge is at rest; at most run.settle_max_s
  double spinup_steps = 0, window_steps = 0;
  double particle_steps = 0;         ///< particles x (spinup_steps + window_steps): what run.max_particle_steps bounds
  double expected_wall_s = 0;        ///< of those, at rate_particle_steps_per_s_per_thread on one thread
  /// refusals: particle-steps (or settling's cap) beyond run.max_particle_steps, unstable fixed step, empty window
  std::vector<std::string> problems;
  std::vector<std::string> warnings; ///< a fixed step above 0.35 of the critical one
};

/// Plans the run of `mill_case` (built from `config`): fills the media as the run will (no time stepping) and
/// asks the DEM for its critical time step. Counts are doubles, so no step count can overflow.
RunPlan plan_run(const MillSpec& config, const MillCase& mill_case);

/// Throws core::InputError with plan_run's problems for `config` (a command's check before its first run).
void check_run_plan(const MillSpec& config);

/// A duration for a message: "12 s", "3.4 min", "2.1 h", "8.7 days".
std::string format_duration(double seconds);

/// The end-of-window energy balance against run.energy_balance_tolerance.
struct EnergyCheck {
  bool ok = true;
  double mismatch = 0;   ///< (work - dissipated - change of mechanical energy) / work
  double tolerance = 0;  ///< run.energy_balance_tolerance
  bool allowed = false;  ///< run.allow_energy_mismatch: flagged, but not a failed evaluation in a search
  /// "energy balance misses by -67 % of the walls' work (tolerance 5 %)" for messages.
  std::string message() const;
};

/// Checks the run's energy balance: a mismatch beyond the tolerance (or one that is not a number) means the
/// run went numerically wrong (a step too long for the contacts, lost contacts), whatever its figures say.
EnergyCheck check_energy_balance(const MillSpec& config, const dem::RunRecord& run);

/// Every error of the config's lifter layout (geometry validity rules), as messages naming the rule.
std::vector<std::string> layout_problems(const MillSpec& config);

/// An objective an adaptive run stops on and the relative standard error it must reach.
struct StopTarget {
  std::string objective;         ///< "net_power"
  double relative_stderr = 0;    ///< 0.01
};

/// The stop objectives of a config's runs, the same for evaluate and for each candidate of a search: every
/// [search] objective with search.target_relative_stderr's value for it (a number for all of them, or a table's
/// entry for the objectives it names) or else run.target_relative_stderr; without [search] objectives, net_power with run.target_relative_stderr. Empty:
/// a fixed-length run.
std::vector<StopTarget> stop_targets(const MillSpec& config);

/// Fewest batches whose standard error the stop test trusts: a batch-means variance from fewer degrees of
/// freedom is so uncertain (a chi-square of 1 or 2) that a sequential test would stop on an unlucky small one.
inline constexpr int stop_min_batches = 4;

/// The first measured revolution at whose end the stop test runs: one revolution's lifter-pitch batches cannot
/// show how one revolution differs from the next, so a first revolution's error can be too small.
inline constexpr int stop_first_revolution = 2;

/// Why the stop test can never end a run of `config` early (run.measured_revolutions too few for the batches a
/// stop objective's standard error needs), one message each naming the key, its value and what is allowed; empty
/// when it can. `lifters_vary`: a search whose designs set the lifter counts, so the config's own counts do not
/// fix the batches a revolution (only what holds for every count is refused). `where` gives a key's position
/// ("file:line:col" or the --set that gave it). `fidelity_level`: the [search.fidelities] level `config` is the
/// config of (empty: the config as it is), so each message says what to set in that level's table.
std::vector<std::string> unreachable_stop_targets(const MillSpec& config, bool lifters_vary,
                                                  const std::function<std::string(const std::string& key)>& where,
                                                  const std::string& fidelity_level = "");

/// Throws core::InputError with unreachable_stop_targets for the config's own lifter counts: for a command that
/// runs the config as it is (evaluate, each sweep point, each calibration setup), before any DEM time. read_spec
/// has refused what holds for any counts, with its file position.
void check_stop_targets_reachable(const MillSpec& config);

/// A search's check of its stop targets, for its base config: without a design variable that sets a lifter count,
/// every design has the base's counts (check_stop_targets_reachable, which throws). With one, the warning a search
/// gets once when some designs' counts (1, or a prime above 8) leave one batch a revolution, too few for the stop
/// rule within run.measured_revolutions: those designs always run the maximum, the others may stop early.
std::vector<std::string> check_search_stop_targets(const MillSpec& base);

/// The stop test: each target's objective has a finite mean, a standard error from at least stop_min_batches
/// batches, and stderr x dem::student_t_one_sigma(batches - 1) <= relative_stderr x |mean|.
bool precision_reached(const objectives::MillObjectives& o, const std::vector<StopTarget>& targets);

/// Runs the DEM for a config (after checking its layout; an invalid one throws core::InputError) and computes its objectives. `show_progress`: progress on stderr
/// (ProgressOptions::Mode::automatic).
/// `picture_frames` > 0 also records that many particle frames over the last revolution (RunRecord::frames).
Evaluation evaluate_config(const MillSpec& config, bool show_progress, int picture_frames = 0);

/// The same, with progress shown as `progress` says (study/progress.hpp).
Evaluation evaluate_config(const MillSpec& config, const ProgressOptions& progress, int picture_frames = 0);

/// The evaluation under fixed keys (README: "JSON output"), e.g. net_power_W, net_power_stderr_W, ...
nlohmann::json evaluation_json(const MillSpec& config, const Evaluation& e);

/// The human-readable report of an evaluation.
/// What a report or a table says in place of "±" when its runs have no standard errors: batch means need two
/// whole measured revolutions (dem/simulate.cpp), so a window under two has no spread to give.
inline constexpr std::string_view no_standard_errors = "no standard errors: they need 2 or more whole measured revolutions";

std::string evaluation_report(const MillSpec& config, const Evaluation& e);

/// The time series as CSV: time, torque, power, kinetic energy, contacts.
std::string time_series_csv(const Evaluation& e);

}  // namespace liftopt::study
