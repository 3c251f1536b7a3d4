#include "objectives/grinding/pbm.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace liftopt::objectives::grinding {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// The linear system dm/dt = K m of the population balance, K dense (lower triangular).
struct System {
  int n = 0;
  std::vector<double> K;  // row-major n x n
  // the root: the fraction finer than a size, linear in m (weights w), minus the fraction sought
  std::vector<double> w;
  double fraction = 0;
};

System system_of(const BreakageKinetics& k) {
  System s;
  s.n = static_cast<int>(k.S_per_s.size());
  s.K.assign(static_cast<std::size_t>(s.n * s.n), 0.0);
  for (int i = 0; i < s.n; ++i) {
    s.K[static_cast<std::size_t>(i * s.n + i)] = -k.S_per_s[static_cast<std::size_t>(i)];
    for (int j = 0; j < i; ++j)
      s.K[static_cast<std::size_t>(i * s.n + j)] = k.b[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] * k.S_per_s[static_cast<std::size_t>(j)];
  }
  return s;
}

int rhs(double, N_Vector y, N_Vector ydot, void* user) {
  const System& s = *static_cast<const System*>(user);
  const double* m = N_VGetArrayPointer(y);
  double* d = N_VGetArrayPointer(ydot);
  for (int i = 0; i < s.n; ++i) {
    double v = 0;
    for (int j = 0; j <= i; ++j) v += s.K[static_cast<std::size_t>(i * s.n + j)] * m[j];
    d[i] = v;
  }
  return 0;
}

int jacobian(double, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  const System& s = *static_cast<const System*>(user);
  for (int i = 0; i < s.n; ++i)
    for (int j = 0; j < s.n; ++j) SM_ELEMENT_D(J, i, j) = s.K[static_cast<std::size_t>(i * s.n + j)];
  return 0;
}

int root(double, N_Vector y, double* g, void* user) {
  const System& s = *static_cast<const System*>(user);
  const double* m = N_VGetArrayPointer(y);
  double p = 0;
  for (int i = 0; i < s.n; ++i) p += s.w[static_cast<std::size_t>(i)] * m[i];
  g[0] = p - s.fraction;
  return 0;
}

void check(int flag, const char* what) {
  if (flag < 0) throw core::RunError(std::string("grinding population balance: ") + what + " failed (CVODE flag " + std::to_string(flag) + ")");
}

/// CVODE on the system, owned RAII (SUNDIALS 6: a context per solver).
class Solver {
 public:
  Solver(System& s, const std::vector<double>& m0) : s_(s) {
    if (SUNContext_Create(nullptr, &ctx_) != 0) throw core::RunError("grinding population balance: SUNContext_Create failed");
    y_ = N_VNew_Serial(s.n, ctx_);
    std::copy(m0.begin(), m0.end(), N_VGetArrayPointer(y_));
    A_ = SUNDenseMatrix(s.n, s.n, ctx_);
    ls_ = SUNLinSol_Dense(y_, A_, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    check(mem_ ? CV_SUCCESS : CV_MEM_FAIL, "CVodeCreate");
    check(CVodeInit(mem_, rhs, 0.0, y_), "CVodeInit");
    // relative 1e-10 of fractions of order 1; an absolute floor far below any reported digit
    check(CVodeSStolerances(mem_, 1e-10, 1e-14), "CVodeSStolerances");
    check(CVodeSetUserData(mem_, &s_), "CVodeSetUserData");
    check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem_, jacobian), "CVodeSetJacFn");
    check(CVodeSetMaxNumSteps(mem_, 100000), "CVodeSetMaxNumSteps");
  }
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;
  ~Solver() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(A_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  void set_root() {
    check(CVodeRootInit(mem_, 1, root), "CVodeRootInit");
    int up = 1;  // the fraction finer only grows in pure breakage
    check(CVodeSetRootDirection(mem_, &up), "CVodeSetRootDirection");
    check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
  }
  /// Advances to tout; true when the root stopped it.
  bool advance(double tout) {
    const int flag = CVode(mem_, tout, y_, &t_, CV_NORMAL);
    check(flag, "CVode");
    return flag == CV_ROOT_RETURN;
  }
  double t() const { return t_; }
  std::vector<double> y() const {
    const double* p = N_VGetArrayPointer(y_);
    return {p, p + s_.n};
  }

 private:
  System& s_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  double t_ = 0;
};

/// Weights w with passing(c, m, x) = sum w_i m_i (x above the pan's upper bound and below the top size).
std::vector<double> passing_weights(const SizeClasses& c, double x) {
  const int n = c.size();
  std::vector<double> w(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i + 1 < n; ++i) {
    const double hi = c.upper_m[static_cast<std::size_t>(i)], lo = c.upper_m[static_cast<std::size_t>(i + 1)];
    if (x >= hi) w[static_cast<std::size_t>(i)] = 1;
    else if (x > lo) w[static_cast<std::size_t>(i)] = std::log(x / lo) / std::log(hi / lo);
  }
  w[static_cast<std::size_t>(n - 1)] = x >= c.upper_m.back() ? 1 : 0;
  return w;
}

}  // namespace

std::vector<PbmState> solve_batch(const BreakageKinetics& k, const std::vector<double>& m0, const std::vector<double>& times_s) {
  System s = system_of(k);
  Solver solver(s, m0);
  std::vector<PbmState> out;
  for (double t : times_s) {
    if (t > 0) solver.advance(t);
    out.push_back({t, t > 0 ? solver.y() : m0});
  }
  return out;
}

double passing(const SizeClasses& c, const std::vector<double>& m, double x) {
  if (x < c.upper_m.back()) return nan;
  if (x >= c.upper_m.front()) return 1.0;
  const std::vector<double> w = passing_weights(c, x);
  double p = 0;
  for (std::size_t i = 0; i < m.size(); ++i) p += w[i] * m[i];
  return p;
}

double size_passing(const SizeClasses& c, const std::vector<double>& m, double fraction) {
  // cumulative passing at the class bounds, coarse to fine: P(x_i) = sum_{j >= i} m_j
  const int n = c.size();
  std::vector<double> P(static_cast<std::size_t>(n), 0.0);
  double acc = 0;
  for (int i = n - 1; i >= 0; --i) acc += m[static_cast<std::size_t>(i)], P[static_cast<std::size_t>(i)] = acc;
  if (P.back() >= fraction) return nan;  // within the pan
  for (int i = 0; i + 1 < n; ++i) {
    const double Phi = P[static_cast<std::size_t>(i)], Plo = P[static_cast<std::size_t>(i + 1)];
    if (Plo < fraction && fraction <= Phi) {
      const double hi = c.upper_m[static_cast<std::size_t>(i)], lo = c.upper_m[static_cast<std::size_t>(i + 1)];
      return lo * std::pow(hi / lo, (fraction - Plo) / (Phi - Plo));
    }
  }
  return c.upper_m.front();
}

double time_to_passing(const BreakageKinetics& k, const SizeClasses& c, const std::vector<double>& m0, double x_m,
                       double fraction, double max_time_s) {
  System s = system_of(k);
  s.w = passing_weights(c, x_m);
  s.fraction = fraction;
  double p0 = 0;
  for (std::size_t i = 0; i < m0.size(); ++i) p0 += s.w[i] * m0[i];
  if (p0 >= fraction) return 0;
  Solver solver(s, m0);
  solver.set_root();
  return solver.advance(max_time_s) ? solver.t() : nan;
}

double production_rate(const BreakageKinetics& k, const SizeClasses& c, const std::vector<double>& m, double x_m) {
  const System s = system_of(k);
  const std::vector<double> w = passing_weights(c, x_m);
  double r = 0;
  for (int i = 0; i < s.n; ++i)
    for (int j = 0; j <= i; ++j) r += w[static_cast<std::size_t>(i)] * s.K[static_cast<std::size_t>(i * s.n + j)] * m[static_cast<std::size_t>(j)];
  return r;
}

}  // namespace liftopt::objectives::grinding
