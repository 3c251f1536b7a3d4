#pragma once
#include <optional>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "optimizer/gaussian_process.hpp"

/// Recursive autoregressive co-kriging over fidelity levels 0..L-1 (cheapest first), the model of Kennedy &
/// O'Hagan (2000) in the recursive form of Le Gratiet & Garnier (2014, arXiv:1210.0686):
///
///   f_0(x) = delta_0(x),   f_l(x) = rho_l f_{l-1}(x) + delta_l(x)   (l >= 1),
///
/// each delta_l an independent Gaussian process (liftopt's GaussianProcess: ARD Matern-5/2, constant mean,
/// per-observation noise from the standard errors plus a fitted nugget). Level l is fitted on its own data only,
/// against the posterior mean of level l-1 at its inputs, so a fit costs sum_l O(n_l^3) rather than
/// O((sum_l n_l)^3).
///
/// Fitting level l >= 1: the data are z = y_l - rho_l mu_{l-1}(x_l). For fixed kernel hyperparameters the log
/// likelihood is a quadratic in rho_l, so rho_l is profiled out in closed form by generalised least squares (as
/// Le Gratiet & Garnier do): with the centred data yc = y_l - mean(y_l), mc = m - mean(m), m = mu_{l-1}(x_l),
/// rho = (mc' K^-1 yc) / (mc' K^-1 mc). The kernel hyperparameters of delta_l are then found by maximising that
/// profile likelihood with NLopt (multi-start L-BFGS, analytic gradient: by the envelope theorem the gradient of
/// the profile is the fixed-rho gradient at the profiled rho). The constant mean of delta_l is the sample mean of
/// z, as GaussianProcess uses, so the conditioned delta_l is exactly a GaussianProcess on z. A level with fewer
/// than 3 points holds rho_l = 1 (an additive discrepancy): with 2 points the mean and rho fit them exactly, the
/// residual is 0 and the likelihood grows without bound as delta's variance goes to 0, which would make delta
/// certain and the level below look perfectly correlated with it everywhere (measured: a variance of 4e-20 and a
/// correlation of 1.000 on Forrester with 2 full-fidelity points).
///
/// Designs need not be nested. The regressor mu_{l-1}(x_l) is the posterior mean of level l-1 at level l's
/// inputs; its posterior variance there is ignored (it would add rho_l^2 sigma^2_{l-1}(x_l) of noise). With nested
/// designs (x_l a subset of x_{l-1}) and exact data that variance is only the nugget's, and the recursive form is
/// exact (Le Gratiet & Garnier 2014, section 3); with designs that are not nested the level-l fit trusts the
/// lower level's emulator where it has no lower data.
///
/// Prediction at level l (recursive): mean rho_l mu_{l-1}(x) + mu_delta_l(x), variance
/// rho_l^2 sigma^2_{l-1}(x) + sigma^2_delta_l(x); the plug-in variance, without the term for the uncertainty of
/// rho_l and of the means (Le Gratiet's universal co-kriging adds it).
namespace liftopt::optimizer {

/// One level's observations: inputs (rows are points, coordinates in [0, 1]), values and their standard errors
/// (NaN: unknown, adds no known noise; the fitted nugget still covers it, as in the single-fidelity search).
struct FidelityData {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  Eigen::VectorXd standard_error;  ///< empty: all exact
};

/// The noise variances of a level's data (se^2, unknown and empty as 0).
Eigen::VectorXd noise_variances(const FidelityData& d);

/// The profile log likelihood of one level l >= 1 of the recursive model, as a function of the kernel
/// hyperparameters of delta_l, with rho_l profiled out by generalised least squares. Exposed so that its gradient
/// can be checked; CoKriging::fit uses it.
///
/// Units: the outputs are divided by a reference scale s0 (the root mean square of the ordinary-least-squares
/// residual of y on m), so theta = [log l_1..l_D, log(s^2 / s0^2), log(nugget / s0^2)] sits in the same box as a
/// GaussianProcess's standardised hyperparameters whatever the size of delta_l relative to y_l. The value returned
/// is the log density of the data in units of s0 (subtract n log s0 for original units).
class AutoregressiveLikelihood {
 public:
  /// x: the level's inputs (rows), y: its values, lower_mean: mu_{l-1} at those inputs, noise: se^2.
  /// fixed_rho: hold rho at this value instead of profiling it (then s0 is the rms of yc - rho mc).
  AutoregressiveLikelihood(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& lower_mean,
                           const Eigen::VectorXd& noise, std::optional<double> fixed_rho = {});
  /// The profile log likelihood at theta (packed as above), its gradient if asked, and the profiled rho.
  /// Returns -infinity when the covariance cannot be factorised even with jitter.
  double operator()(const Eigen::VectorXd& theta, Eigen::VectorXd* gradient = nullptr, double* rho = nullptr) const;
  /// The reference scale s0.
  double scale() const { return s0_; }
  /// Number of observations.
  int size() const { return static_cast<int>(yc_.size()); }

 private:
  Eigen::MatrixXd x_;        // D x n
  Eigen::VectorXd yc_, mc_;  // centred, in units of s0
  Eigen::VectorXd noise_;    // in units of s0^2
  double s0_ = 1;
  std::optional<double> fixed_rho_;
};

/// The fitted hyperparameters of every level, to warm-start the next fit. Level 0's kernel is a GaussianProcess's
/// (standardised units); level l >= 1's is in the units of AutoregressiveLikelihood, i.e. relative to its s0.
struct CoKrigingHyperparameters {
  std::vector<GpHyperparameters> kernels;
  std::vector<double> rho;  ///< rho[0] is unused (1)
};

class CoKriging {
 public:
  CoKriging() = default;

  /// Fits every level in turn (level 0 by GaussianProcess::fit, exactly; level l >= 1 as described above).
  /// Each level needs at least one point; inputs of all levels have the same dimension. `warm_start`, if it has
  /// the same number of levels, is tried as the first start of each level's fit.
  static CoKriging fit(std::vector<FidelityData> levels, const GpFitOptions& options,
                       const CoKrigingHyperparameters* warm_start = nullptr);

  /// Number of levels.
  int levels() const { return static_cast<int>(delta_.size()); }
  /// The highest level, L-1 (the full fidelity).
  int top() const { return levels() - 1; }
  /// Input dimension.
  int dimension() const { return levels() ? delta_.front().dimension() : 0; }
  /// rho_l of level l >= 1 (1 for level 0).
  double rho(int level) const { return rho_.at(static_cast<std::size_t>(level)); }
  /// The conditioned GP of delta_l (of f_0 for level 0).
  const GaussianProcess& delta(int level) const { return delta_.at(static_cast<std::size_t>(level)); }
  /// The data of level l as given (fantasies included).
  const FidelityData& data(int level) const { return data_.at(static_cast<std::size_t>(level)); }
  /// The hyperparameters in use (for a warm start).
  const CoKrigingHyperparameters& hyperparameters() const { return hyper_; }

  /// Posterior of f_level at x (level -1: the top level).
  GpPrediction predict(const Eigen::VectorXd& x, int level = -1) const;
  /// Posterior means and variances of f_level at the rows of xs.
  void predict(const Eigen::MatrixXd& xs, Eigen::VectorXd& mean, Eigen::VectorXd& variance, int level = -1) const;
  /// Posterior means and variances of every level at the rows of xs (column l: level l), in one pass.
  void predict_levels(const Eigen::MatrixXd& xs, Eigen::MatrixXd& mean, Eigen::MatrixXd& variance) const;
  /// Gradients of the posterior mean and variance of f_level with respect to x (the recursion applied to each
  /// level's GaussianProcess::predict_gradient).
  void predict_gradient(const Eigen::VectorXd& x, GpPrediction& p, Eigen::VectorXd& d_mean,
                        Eigen::VectorXd& d_variance, int level = -1) const;

  /// Posterior correlation of f_level(x) and f_top(x): |rho_{level+1} ... rho_top| sigma_level(x) / sigma_top(x),
  /// since the deltas are independent, in [0, 1] (1 at the top level).
  double correlation(const Eigen::VectorXd& x, int level) const;

  /// Adds an observation at `level` without refitting hyperparameters or rho (kriging believer: y a fantasy,
  /// noise 0). The levels above are conditioned again on their data, since their regressor mu_level changed.
  void add_observation(int level, const Eigen::VectorXd& x, double y, double noise_variance = 0.0);

 private:
  GaussianProcess condition_level(int level) const;
  Eigen::VectorXd lower_mean(int level, const Eigen::MatrixXd& x) const;
  int resolve(int level) const;

  std::vector<FidelityData> data_;
  std::vector<Eigen::VectorXd> noise_;        // per level, se^2 (fantasies included)
  std::vector<GaussianProcess> delta_;
  std::vector<double> rho_;
  std::vector<double> scale_;                 // s0 of each level >= 1 (level 0: unused)
  CoKrigingHyperparameters hyper_;
};

}  // namespace liftopt::optimizer
