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
  // a continuously fed, perfectly mixed mill adds (f - m) / tau: feed in, mill contents out
  std::vector<double> feed;
  double inverse_residence_s = 0;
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
    if (s.inverse_residence_s > 0) v += (s.feed[static_cast<std::size_t>(i)] - m[i]) * s.inverse_residence_s;
    d[i] = v;
  }
  return 0;
}

int jacobian(double, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  const System& s = *static_cast<const System*>(user);
  for (int i = 0; i < s.n; ++i)
    for (int j = 0; j < s.n; ++j) SM_ELEMENT_D(J, i, j) = s.K[static_cast<std::size_t>(i * s.n + j)] - (i == j ? s.inverse_residence_s : 0.0);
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

/// The system's state at each of `times_s` (ascending) from m0 at t = 0.
std::vector<PbmState> integrate(System& s, const std::vector<double>& m0, const std::vector<double>& times_s) {
  Solver solver(s, m0);
  std::vector<PbmState> out;
  for (double t : times_s) {
    if (t > 0) solver.advance(t);
    out.push_back({t, t > 0 ? solver.y() : m0});
  }
  return out;
}

}  // namespace

std::vector<PbmState> solve_batch(const BreakageKinetics& k, const std::vector<double>& m0, const std::vector<double>& times_s) {
  System s = system_of(k);
  return integrate(s, m0, times_s);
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

std::vector<double> solve_continuous_steady(const BreakageKinetics& k, const std::vector<double>& feed, double residence_time_s) {
  // class i in a perfectly mixed mill of hold-up W fed at F (tau = W / F), product = contents:
  //   0 = F f_i - F m_i - S_i m_i W + sum_{j<i} b_ij S_j m_j W   =>   m_i = (f_i + tau sum_{j<i} b_ij S_j m_j) / (1 + tau S_i)
  // solved coarse to fine, since class i is fed only by the coarser ones (Austin, Klimpel & Luckie 1984, ch. 10)
  const std::size_t n = k.S_per_s.size();
  std::vector<double> m(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    double in = feed[i];
    for (std::size_t j = 0; j < i; ++j) in += residence_time_s * k.b[i][j] * k.S_per_s[j] * m[j];
    m[i] = in / (1 + residence_time_s * k.S_per_s[i]);
  }
  return m;
}

std::vector<PbmState> solve_continuous(const BreakageKinetics& k, const std::vector<double>& feed, const std::vector<double>& m0,
                                       double residence_time_s, const std::vector<double>& times_s) {
  System s = system_of(k);
  s.feed = feed;
  s.inverse_residence_s = 1 / residence_time_s;
  return integrate(s, m0, times_s);
}

double residence_time_to_passing(const BreakageKinetics& k, const SizeClasses& c, const std::vector<double>& feed, double x_m,
                                 double fraction, double max_residence_time_s) {
  // The product of a perfectly mixed mill is the batch product averaged over its exponential residence times,
  // so its fraction finer grows with the mean residence time: a bisection on log(tau) finds the one root.
  const auto finer = [&](double tau) { return passing(c, solve_continuous_steady(k, feed, tau), x_m); };
  if (finer(0) >= fraction) return 0;
  if (!(finer(max_residence_time_s) >= fraction)) return nan;
  double lo = max_residence_time_s * 1e-12, hi = max_residence_time_s;
  if (finer(lo) >= fraction) return lo;
  // 200 halvings of a ratio of 1e12 are far below double precision: stop at a relative width of 1e-12
  for (int it = 0; it < 200 && hi / lo > 1 + 1e-12; ++it) {
    const double mid = std::sqrt(lo * hi);
    (finer(mid) >= fraction ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace liftopt::objectives::grinding
