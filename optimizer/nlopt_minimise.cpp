#include "optimizer/nlopt_minimise.hpp"

#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <stdexcept>

#include <nlopt.h>

namespace liftopt::optimizer {
namespace {

nlopt_algorithm nlopt_code(NloptAlgorithm a) {
  switch (a) {
    case NloptAlgorithm::bobyqa: return NLOPT_LN_BOBYQA;
    case NloptAlgorithm::cobyla: return NLOPT_LN_COBYLA;
    case NloptAlgorithm::lbfgs: return NLOPT_LD_LBFGS;
  }
  throw std::invalid_argument("optimise_with_nlopt: unknown algorithm");
}

NloptStatus status_of(nlopt_result r) {
  switch (r) {
    case NLOPT_FTOL_REACHED: return NloptStatus::ftol_reached;
    case NLOPT_XTOL_REACHED: return NloptStatus::xtol_reached;
    case NLOPT_MAXEVAL_REACHED: return NloptStatus::max_evaluations_reached;
    case NLOPT_ROUNDOFF_LIMITED: return NloptStatus::roundoff_limited;
    case NLOPT_INVALID_ARGS: return NloptStatus::invalid_arguments;
    case NLOPT_OUT_OF_MEMORY: return NloptStatus::out_of_memory;
    case NLOPT_FAILURE:
    case NLOPT_FORCED_STOP:  // only the objective stops NLopt, and then its exception is rethrown instead
      return NloptStatus::failure;
    default: return r > 0 ? NloptStatus::success : NloptStatus::failure;
  }
}

// What the C callback needs. Nothing may leave the callback as an exception (it unwinds through C frames): the
// objective's exception is kept here, NLopt is told to stop, and optimise_with_nlopt rethrows it.
struct Call {
  const NloptObjective* objective = nullptr;
  nlopt_opt opt = nullptr;
  bool maximise = false;
  int evaluations = 0;
  std::vector<double> best_x;
  double best_value = std::numeric_limits<double>::quiet_NaN();
  std::exception_ptr error;
};

double callback(unsigned n, const double* x, double* grad, void* data) noexcept {
  auto* c = static_cast<Call*>(data);
  if (c->error) return c->maximise ? -HUGE_VAL : HUGE_VAL;  // already stopping
  double y = 0;
  try {
    y = (*c->objective)(std::span<const double>(x, n), grad ? std::span<double>(grad, n) : std::span<double>());
    ++c->evaluations;
    const bool better = c->best_x.empty() ? !std::isnan(y) : c->maximise ? y > c->best_value : y < c->best_value;
    if (better) {
      c->best_value = y;
      c->best_x.assign(x, x + n);
    }
  } catch (...) {
    c->error = std::current_exception();
    nlopt_force_stop(c->opt);
    // the worst value, should the algorithm look at it before it checks the stop
    return c->maximise ? -HUGE_VAL : HUGE_VAL;
  }
  return y;
}

}  // namespace

bool needs_gradient(NloptAlgorithm a) { return a == NloptAlgorithm::lbfgs; }

std::string algorithm_name(NloptAlgorithm a) {
  switch (a) {
    case NloptAlgorithm::bobyqa: return "LN_BOBYQA";
    case NloptAlgorithm::cobyla: return "LN_COBYLA";
    case NloptAlgorithm::lbfgs: return "LD_LBFGS";
  }
  return "unknown";
}

std::string status_name(NloptStatus s) {
  switch (s) {
    case NloptStatus::ftol_reached: return "objective tolerance reached";
    case NloptStatus::xtol_reached: return "step tolerance reached";
    case NloptStatus::max_evaluations_reached: return "evaluation budget used up";
    case NloptStatus::success: return "converged";
    case NloptStatus::roundoff_limited: return "stopped by roundoff (the best point so far stands)";
    case NloptStatus::failure: return "NLopt failed";
    case NloptStatus::invalid_arguments: return "NLopt refused its arguments";
    case NloptStatus::out_of_memory: return "NLopt ran out of memory";
  }
  return "unknown NLopt status";
}

NloptResult optimise_with_nlopt(const NloptObjective& objective, const NloptSettings& s, std::vector<double> start) {
  const auto n = static_cast<unsigned>(start.size());
  if (n == 0 || s.lower.size() != n || s.upper.size() != n || (!s.initial_step.empty() && s.initial_step.size() != n))
    throw std::invalid_argument("optimise_with_nlopt: start, bounds and initial step must have the same, non-zero length");
  if (!objective) throw std::invalid_argument("optimise_with_nlopt: no objective");
  if (!(s.xtol_rel > 0) && !(s.ftol_rel > 0) && s.max_evaluations <= 0)
    throw std::invalid_argument("optimise_with_nlopt: no stopping rule (a tolerance or an evaluation budget)");
  const std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)> opt(nlopt_create(nlopt_code(s.algorithm), n), &nlopt_destroy);
  if (!opt) throw std::bad_alloc();

  NloptResult result;
  auto refused = [&](nlopt_result r, const char* what) {
    result.status = status_of(r);
    const char* why = nlopt_get_errmsg(opt.get());
    result.message = status_name(result.status) + ": " + what + (why ? std::string(" (") + why + ")" : "");
    result.x = start;
    result.value = std::numeric_limits<double>::quiet_NaN();
    result.best_value = result.value;
    return result;
  };
  Call call;
  call.objective = &objective;
  call.opt = opt.get();
  call.maximise = s.maximise;
  nlopt_result r = s.maximise ? nlopt_set_max_objective(opt.get(), callback, &call)
                              : nlopt_set_min_objective(opt.get(), callback, &call);
  if (r < 0) return refused(r, "objective");
  if ((r = nlopt_set_lower_bounds(opt.get(), s.lower.data())) < 0) return refused(r, "lower bounds");
  if ((r = nlopt_set_upper_bounds(opt.get(), s.upper.data())) < 0) return refused(r, "upper bounds");
  if (s.max_evaluations > 0 && (r = nlopt_set_maxeval(opt.get(), s.max_evaluations)) < 0) return refused(r, "evaluation budget");
  if (!s.initial_step.empty() && (r = nlopt_set_initial_step(opt.get(), s.initial_step.data())) < 0)
    return refused(r, "initial step");
  if (s.ftol_rel > 0 && (r = nlopt_set_ftol_rel(opt.get(), s.ftol_rel)) < 0) return refused(r, "objective tolerance");
  if (s.xtol_rel > 0 && (r = nlopt_set_xtol_rel(opt.get(), s.xtol_rel)) < 0) return refused(r, "step tolerance");

  double value = 0;
  r = nlopt_optimize(opt.get(), start.data(), &value);
  if (call.error) std::rethrow_exception(call.error);
  result.status = status_of(r);
  const char* why = r < 0 ? nlopt_get_errmsg(opt.get()) : nullptr;
  result.message = status_name(result.status) + (why ? std::string(" (") + why + ")" : "");
  result.x = std::move(start);
  result.value = value;
  result.best_x = std::move(call.best_x);
  result.best_value = call.best_value;
  result.evaluations = call.evaluations;
  return result;
}

}  // namespace liftopt::optimizer
