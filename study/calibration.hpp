#pragma once
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dem/estimate.hpp"
#include "optimizer/executor.hpp"
#include "study/document.hpp"
#include "study/spec.hpp"
#include "optimizer/regression.hpp"

/// Calibration from measured power draws (seed 000 section 3): measured setups read from CSV, material
/// parameters fitted so that the DEM's net power matches them, and the linear calibration coefficient.
/// The pieces live in study/calibration/: measured_data.cpp (the CSV), parameters.cpp (--fit), loss.cpp,
/// predict.cpp (simulating the setups), emulators.cpp (per-setup GP emulators) and fit.cpp (calibrate).
namespace liftopt::study {

/// One measured mill configuration: the config keys that differ from the base config and its net power.
struct MeasuredSetup {
  std::string label;                       ///< the `setup` column, or "row N"
  std::vector<KeyValue> values;            ///< the setup's config keys, typed by the key table (empty cells are left out)
  std::vector<std::string> overrides;      ///< the same as "key=value" text, as the file has them (for labels)
  double measured_W = 0;                   ///< measured net power draw
  double reference_predicted_W = std::numeric_limits<double>::quiet_NaN();  ///< optional: another model's prediction
  int line = 0;                            ///< line in the file (for messages)
};

/// Reads a measured-power CSV: a header naming the columns, then one row per setup. Columns: `setup` (optional
/// label), `measured_net_power_W` (required, > 0), `reference_predicted_W` (optional), every other column a config
/// key. `#` starts a comment line; fields may be double-quoted. Throws core::InputError naming file:line and
/// column for every problem.
std::vector<MeasuredSetup> read_measured_csv(const std::string& path);

/// A fitted parameter: one or more config keys tied to one value ("a+b" in --fit), within bounds. Stiffnesses
/// and moduli are searched on a log scale, since their plausible range spans decades.
struct FitParameter {
  std::vector<std::string> keys;
  double lower = 0, upper = 0;
  bool log_scale = false;
  std::string name() const;  ///< the keys joined by '+'
  /// Value from the search coordinate (the value itself, or log10 of it).
  double value(double coordinate) const { return log_scale ? std::pow(10.0, coordinate) : coordinate; }
  double coordinate(double v) const { return log_scale ? std::log10(v) : v; }
};

/// Parses `--fit` items: "KEY", "KEY=LO:HI" or "KEY1+KEY2[=LO:HI]". Keys must be material parameters
/// (materials.NAME.FIELD) of `base`; without bounds, the field's default range is used (README:
/// "calibrate"). Throws core::InputError for every problem.
std::vector<FitParameter> parse_fit_parameters(const std::vector<std::string>& items, const MillSpec& base);

/// Net power predicted by the DEM for every setup at one set of parameter values.
struct SetupPrediction {
  std::vector<dem::Estimate> power_W;      ///< per setup, batch-means estimate
  double loss = 0;                         ///< mean over setups of ((predicted - measured) / measured)^2
  double loss_stderr = 0;                  ///< from the setups' standard errors (second order, see calibration/loss.cpp); NaN when one is unknown
  double wall_s = 0;
};

/// The loss of a set of predictions against the measurements (and its standard error).
void compute_loss(const std::vector<MeasuredSetup>& setups, SetupPrediction& p);

/// Everything a calibration needs: the base config, the measurements, what to fit and how hard to try.
struct CalibrationProblem {
  std::string config_path;                  ///< for the fit's identity and messages
  std::vector<std::string> base_overrides;  ///< the --set text, for the fit's identity
  SpecSource base;                          ///< the base config's settings, --set applied (read once)
  std::string measured_path;                ///< the measured-power CSV, for messages
  std::vector<MeasuredSetup> setups;
  std::vector<FitParameter> parameters;
};

/// The checked spec of one evaluation: the base settings, then the setup's keys, then the parameter values
/// (`values`, one per parameter; empty: the config's own), each a typed value; the caller sets run.seed. Throws core::InputError naming the
/// setup's file line or the --fit parameter that set a refused value.
MillSpec setup_spec(const CalibrationProblem& problem, std::size_t setup, const std::vector<double>& values);

/// Simulates every setup at `values` (one per parameter), `jobs` setups at a time (threads), each DEM run with
/// `threads_per_run` threads (0: the engine chooses) and the same seed (common random numbers, so the loss surface is not re-drawn at
/// every point). Throws core::RunError when a setup's run fails.
SetupPrediction predict_setups(const CalibrationProblem& problem, const std::vector<double>& values, int jobs,
                               int threads_per_run, std::uint64_t seed);

struct CalibrationOptions {
  int budget = 0;                  ///< parameter sets simulated in all (each = every setup); 0: 4 + 4 x parameters
  enum class Method { automatic, surrogate, direct } method = Method::automatic;
  int jobs = 1;                    ///< GP path: parameter sets at once (processes); direct path: setups at once
  std::uint64_t seed = 1;
  std::string archive_path;        ///< SQLite archive of every evaluation ("" or ":memory:" for none)
  bool resume = false;
  bool overwrite = false;          ///< replace an existing archive instead of refusing it
  bool allow_version_change = false;  ///< resume an archive made by another liftopt build
  /// When set, every parameter set the fit simulates (the search's and both emulator steps') runs on the executor
  /// this makes from calibration_evaluator(problem, options), e.g. MPI ranks; `jobs` is then ignored. It is made
  /// once per fit, after the archive was opened (an MPI executor releases its workers when destroyed). The
  /// direct method evaluates one set at a time, so it refuses an executor (core::InputError).
  std::function<std::unique_ptr<optimizer::Executor>(const optimizer::Evaluator&)> make_executor;
  /// One line per finished evaluation: index, parameter values, loss, its stderr, wall seconds, and the error
  /// when a setup's DEM run failed ("" otherwise; the loss is then NaN).
  std::function<void(int index, int budget, const std::vector<double>& values, double loss, double loss_stderr,
                     double wall_s, const std::string& error)> progress;
};

/// The method a fit of `parameters` parameters with these options uses (automatic resolved: the surrogate under 10
/// evaluations per parameter, direct otherwise).
CalibrationOptions::Method calibration_method(std::size_t parameters, const CalibrationOptions& options);

/// What simulates one parameter set for calibrate: the design is the search coordinates of every parameter (log10
/// for a log-scale one), every setup runs one after another with options.seed (common random numbers; the job's
/// own seed is ignored), each DEM run with threads_per_job(options.jobs) threads; the result is the loss, its
/// standard error and the prediction as JSON. Throws core::RunError when a setup's run fails. Worker processes
/// (MPI ranks) serve exactly this, without the archive.
optimizer::Evaluator calibration_evaluator(const CalibrationProblem& problem, const CalibrationOptions& options);

/// The result of a fit.
struct CalibrationResult {
  std::vector<double> values;      ///< fitted parameter values
  SetupPrediction prediction;      ///< the setups simulated at the fitted values
  std::string method;              ///< how it was fitted, in words
  int evaluations = 0;             ///< parameter sets simulated (this session and a resumed archive)
  double emulated_loss = std::numeric_limits<double>::quiet_NaN();  ///< surrogate: the emulators' loss at the answer
  std::vector<double> best_evaluated_values;   ///< the evaluated parameter set of lowest observed loss
  double best_evaluated_loss = 0;
  double wall_s = 0;
};

/// Fits the parameters (seed 000 section 3, automated). With a small budget (under 10 evaluations per parameter):
/// the optimizer's search on the loss (Latin hypercube, GP, expected improvement) for all but 2 evaluations, then
/// 2 steps to the loss minimum of per-setup GP emulators of net power, each simulated; the answer is the simulated
/// set the emulators, trained on every set, rank lowest (so its table is real DEM output).
/// With a large budget: NLopt directly on the simulated loss. Every evaluation is committed to the archive as it
/// finishes, and a resumed fit reuses the stored ones.
CalibrationResult calibrate(const CalibrationProblem& problem, const CalibrationOptions& options);

/// What calibrate() refuses of `options` for `parameters` fitted parameters before any DEM time (nothing to fit,
/// a surrogate budget under 4, the direct method on an executor): throws core::InputError. For the command to
/// call before it prints the fit's head, so that a refused fit announces no archive.
void check_calibration_options(std::size_t parameters, const CalibrationOptions& options);

}  // namespace liftopt::study
