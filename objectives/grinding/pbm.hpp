#pragma once
#include <vector>

#include "objectives/grinding/ore.hpp"

/// The size-discretised population balance of batch grinding (Austin, Klimpel & Luckie 1984, eq. 3.2):
///   dm_i/dt = -S_i m_i + sum_{j<i} b_ij S_j m_j,   i = 0 (coarsest) .. n-1 (the pan, S = 0),
/// solved with SUNDIALS CVODE (BDF, dense Newton with the exact constant Jacobian: the rates of the classes span
/// decades, so the system is stiff).
namespace liftopt::objectives::grinding {

/// First-order breakage kinetics of a set of classes.
struct BreakageKinetics {
  std::vector<double> S_per_s;              ///< specific breakage rate of each class, 1/s
  std::vector<std::vector<double>> b;       ///< b[i][j]: fraction of broken class j that appears in class i (i > j)
};

/// The distribution at one time.
struct PbmState {
  double time_s = 0;
  std::vector<double> mass_fraction;        ///< per class, summing to 1
};

/// Mass fractions at each of `times_s` (ascending, >= 0) from `m0` at t = 0. Relative tolerance 1e-10.
std::vector<PbmState> solve_batch(const BreakageKinetics& k, const std::vector<double>& m0, const std::vector<double>& times_s);

/// Cumulative fraction finer than x_m, log-linear in size between class bounds (1 at and above the top size); NaN
/// below the pan's upper bound x_{n-1}, where the classes do not resolve the distribution.
double passing(const SizeClasses& c, const std::vector<double>& m, double x_m);

/// The size with `fraction` finer (P80: 0.8), log-linear between class bounds; NaN when it lies in the pan.
double size_passing(const SizeClasses& c, const std::vector<double>& m, double fraction);

/// The first time (s) at which the fraction finer than x_m reaches `fraction`, by a CVODE root; NaN when it is not
/// reached by max_time_s.
double time_to_passing(const BreakageKinetics& k, const SizeClasses& c, const std::vector<double>& m0, double x_m,
                       double fraction, double max_time_s);

/// The rate at which mass finer than x_m is made at the distribution m (mass fraction per second): the time
/// derivative of passing(c, m, x_m).
double production_rate(const BreakageKinetics& k, const SizeClasses& c, const std::vector<double>& m, double x_m);

/// A continuously fed mill, perfectly mixed (one fully mixed reactor; Austin, Klimpel & Luckie 1984, ch. 10):
///   dm_i/dt = (f_i - m_i) / tau - S_i m_i + sum_{j<i} b_ij S_j m_j,
/// tau = hold-up / feed rate the mean residence time, f the feed and m the mill contents, which are the product.

/// The steady state (the product of a mill fed at hold-up / tau), solved exactly class by class.
std::vector<double> solve_continuous_steady(const BreakageKinetics& k, const std::vector<double>& feed, double residence_time_s);

/// The approach to it from the contents m0 at t = 0 (CVODE, as solve_batch), at each of `times_s`.
std::vector<PbmState> solve_continuous(const BreakageKinetics& k, const std::vector<double>& feed, const std::vector<double>& m0,
                                       double residence_time_s, const std::vector<double>& times_s);

/// The mean residence time (s) at which the steady product has `fraction` finer than x_m; NaN when not reached
/// by max_residence_time_s.
double residence_time_to_passing(const BreakageKinetics& k, const SizeClasses& c, const std::vector<double>& feed, double x_m,
                                 double fraction, double max_residence_time_s);

}  // namespace liftopt::objectives::grinding
