#pragma once
#include <functional>
#include <span>
#include <string>
#include <vector>

/// The one place liftopt drives NLopt (through its C interface): the algorithm, the box, the stopping rules and a
/// std::function objective. An exception thrown by the objective stops NLopt and is rethrown unchanged (NLopt's
/// C++ interface would turn it into nlopt::forced_stop or a generic failure); NLopt's own outcome comes back as a
/// status, never as an exception. Knows nothing of mills.
namespace liftopt::optimizer {

/// The NLopt algorithms liftopt uses.
enum class NloptAlgorithm {
  bobyqa,  ///< LN_BOBYQA: derivative-free, bounded quadratic models (Powell 2009); 2 or more variables
  cobyla,  ///< LN_COBYLA: derivative-free, linear models (Powell 1994); any number of variables
  lbfgs,   ///< LD_LBFGS: gradient-based, low-storage BFGS (Liu & Nocedal 1989)
};

/// True for the algorithms that ask the objective for its gradient.
bool needs_gradient(NloptAlgorithm a);

/// NLopt's name of the algorithm ("LN_BOBYQA", ...).
std::string algorithm_name(NloptAlgorithm a);

/// What to optimise over and when to stop. A tolerance of 0 is off; at least one stopping rule must be on.
struct NloptSettings {
  NloptAlgorithm algorithm = NloptAlgorithm::bobyqa;
  bool maximise = false;             ///< maximise the objective instead of minimising it
  std::vector<double> lower, upper;  ///< the box; NLopt evaluates only inside it
  std::vector<double> initial_step;  ///< derivative-free: the first step along each variable (empty: NLopt's own)
  double xtol_rel = 0;               ///< stop when a step moves every variable by less than this fraction of it
  double ftol_rel = 0;               ///< stop when a step changes the objective by less than this fraction of it
  int max_evaluations = 0;           ///< at most this many calls of the objective (0: no limit)
};

/// The objective at x. For a gradient-based algorithm `gradient` has one slot per variable, to be filled with
/// d objective / dx; for a derivative-free one it is empty. It may throw: see optimise_with_nlopt.
using NloptObjective = std::function<double(std::span<const double> x, std::span<double> gradient)>;

/// How NLopt ended. The first four are normal stops; roundoff_limited still leaves a usable point (NLopt could
/// make no further progress in floating point); the rest are failures with no trustworthy answer.
enum class NloptStatus {
  ftol_reached,             ///< NLOPT_FTOL_REACHED
  xtol_reached,             ///< NLOPT_XTOL_REACHED
  max_evaluations_reached,  ///< NLOPT_MAXEVAL_REACHED
  success,                  ///< NLOPT_SUCCESS (or another normal stop liftopt does not set: stopval, maxtime)
  roundoff_limited,         ///< NLOPT_ROUNDOFF_LIMITED
  failure,                  ///< NLOPT_FAILURE (e.g. a failed line search)
  invalid_arguments,        ///< NLOPT_INVALID_ARGS: bounds, start or settings NLopt refused (see message)
  out_of_memory,            ///< NLOPT_OUT_OF_MEMORY
};

/// "x tolerance reached", "roundoff limited", ... (for messages).
std::string status_name(NloptStatus s);

struct NloptResult {
  NloptStatus status = NloptStatus::failure;
  std::string message;        ///< the status, with NLopt's own explanation where it gave one
  std::vector<double> x;      ///< where NLopt ended: its best point for a normal or roundoff-limited stop
  double value = 0;           ///< NLopt's objective value at x
  std::vector<double> best_x; ///< the evaluated point with the best objective (the first of equals; empty if none)
  double best_value = 0;      ///< the objective there (NaN values never count as best)
  int evaluations = 0;        ///< calls of the objective that returned

  bool stopped_normally() const { return status <= NloptStatus::success; }
  /// A normal stop or roundoff_limited: x is an answer.
  bool usable() const { return status <= NloptStatus::roundoff_limited; }
};

/// Runs NLopt on `objective` from `start` (which must lie inside the box). Bounds, start and steps of different
/// lengths are a programmer's error (std::invalid_argument); whatever NLopt itself refuses comes back as
/// NloptStatus::invalid_arguments with its reason. If the objective throws, NLopt is stopped at once and that
/// exception propagates from here, unchanged.
NloptResult optimise_with_nlopt(const NloptObjective& objective, const NloptSettings& settings, std::vector<double> start);

}  // namespace liftopt::optimizer
