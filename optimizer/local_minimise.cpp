#include "optimizer/local_minimise.hpp"

#include <algorithm>
#include <exception>
#include <limits>
#include <nlopt.hpp>

#include "core/error.hpp"

namespace liftopt::optimizer {
namespace {

struct Objective {
  const std::function<double(const std::vector<double>&)>* f = nullptr;
  int calls = 0;
  std::vector<double> best_x;
  double best = std::numeric_limits<double>::infinity();
  std::exception_ptr error;
};

double call(unsigned n, const double* x, double* /*grad: derivative-free*/, void* data) {
  auto* o = static_cast<Objective*>(data);
  std::vector<double> v(x, x + n);
  double y = 0;
  try {
    y = (*o->f)(v);
  } catch (...) {
    o->error = std::current_exception();
    throw nlopt::forced_stop();
  }
  ++o->calls;
  if (y < o->best) o->best = y, o->best_x = v;
  return y;
}

}  // namespace

LocalMinimum minimise_bounded(const std::function<double(const std::vector<double>&)>& f,
                              const std::vector<double>& lower, const std::vector<double>& upper,
                              std::vector<double> start, int max_evaluations) {
  const auto n = static_cast<unsigned>(lower.size());
  if (n == 0 || upper.size() != n || start.size() != n || max_evaluations < 1)
    throw core::InputError("bounded minimisation: need matching, non-empty bounds and start, and a budget of 1 or more");
  std::vector<double> step(n);
  for (unsigned i = 0; i < n; ++i) {
    if (!(lower[i] < upper[i])) throw core::InputError("bounded minimisation: lower bound not below upper bound");
    start[i] = std::clamp(start[i], lower[i], upper[i]);
    step[i] = 0.25 * (upper[i] - lower[i]);
  }
  Objective o;
  o.f = &f;
  nlopt::opt opt(n >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, n);
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  opt.set_min_objective(call, &o);
  opt.set_maxeval(max_evaluations);
  opt.set_initial_step(step);
  opt.set_xtol_rel(1e-4);
  double value = 0;
  try {
    opt.optimize(start, value);
  } catch (const nlopt::forced_stop&) {
  } catch (const nlopt::roundoff_limited&) {
    // the best point so far stands
  }
  if (o.error) std::rethrow_exception(o.error);
  if (o.best_x.empty()) throw core::RunError("bounded minimisation: the function was never evaluated");
  return {o.best_x, o.best, o.calls};
}

}  // namespace liftopt::optimizer
