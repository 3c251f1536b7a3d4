#include "optimizer/cokriging.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "optimizer/nlopt_minimise.hpp"

namespace liftopt::optimizer {
namespace {

constexpr double kSqrt5 = 2.23606797749978969640;
constexpr double kLog2Pi = 1.83787706640934548356;
constexpr double kDeltaSignalHeadroom = 100.0;

// Factorises k (jitter added on failure, up to 1e-2 relative); returns the jitter used, or -1. The same ladder as
// GaussianProcess uses, so a level that a single GP could factorise factorises here too.
double factorise(Eigen::MatrixXd& k, Eigen::LLT<Eigen::MatrixXd>& llt, double scale) {
  double jitter = 0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    if (attempt > 0) {
      const double next = scale * std::pow(10.0, attempt - 10);
      k.diagonal().array() += next - jitter;
      jitter = next;
    }
    llt.compute(k);
    if (llt.info() == Eigen::Success) return jitter;
  }
  return -1;
}

// GaussianProcess's standardisation of z: the population standard deviation, 1 when (nearly) constant.
double gp_scale(const Eigen::VectorXd& z) {
  const auto n = z.size();
  if (n < 2) return 1.0;
  const double mean = z.mean();
  const double var = (z.array() - mean).square().sum() / double(n);
  return var > 1e-24 ? std::sqrt(var) : 1.0;
}

// The likelihood for NLopt, keeping the best finite value seen over every start (as GaussianProcess::fit does);
// non-finite values get a hugely negative value and zero gradient so that L-BFGS backs away. Never throws.
struct LevelFitData {
  const AutoregressiveLikelihood* lik;
  double best = -std::numeric_limits<double>::infinity();
  std::vector<double> best_x;

  double operator()(std::span<const double> x, std::span<double> grad) {
    Eigen::Map<const Eigen::VectorXd> theta(x.data(), static_cast<Eigen::Index>(x.size()));
    Eigen::VectorXd g;
    const double f = (*lik)(theta, grad.empty() ? nullptr : &g);
    if (!std::isfinite(f)) {
      for (auto& v : grad) v = 0;
      return -1e30;
    }
    for (std::size_t i = 0; i < grad.size(); ++i) grad[i] = std::isfinite(g[i]) ? g[i] : 0.0;
    if (f > best) {
      best = f;
      best_x.assign(x.begin(), x.end());
    }
    return f;
  }
};

}  // namespace

Eigen::VectorXd noise_variances(const FidelityData& d) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(d.y.size());
  if (d.standard_error.size() == 0) return v;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double se = d.standard_error[i];
    v[i] = std::isfinite(se) ? se * se : 0.0;
  }
  return v;
}

AutoregressiveLikelihood::AutoregressiveLikelihood(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                                                   const Eigen::VectorXd& lower_mean, const Eigen::VectorXd& noise,
                                                   std::optional<double> fixed_rho)
    : x_(x.transpose()), fixed_rho_(fixed_rho) {
  const auto n = y.size();
  Eigen::VectorXd yc = y.array() - (n ? y.mean() : 0.0);
  Eigen::VectorXd mc = lower_mean.array() - (n ? lower_mean.mean() : 0.0);
  // Reference scale: the ordinary-least-squares residual of yc on mc, so that delta_l's signal variance is
  // measured against what the lower level leaves unexplained, not against y_l itself (which may be 100x larger).
  const double mm = mc.squaredNorm();
  const double rho0 = fixed_rho ? *fixed_rho : (mm > 0 ? mc.dot(yc) / mm : 0.0);
  const double resid = n ? std::sqrt((yc - rho0 * mc).squaredNorm() / double(n)) : 0.0;
  const double ys = n ? std::sqrt(yc.squaredNorm() / double(n)) : 0.0;
  s0_ = resid > 1e-6 * ys && resid > 0 ? resid : (ys > 0 ? 1e-6 * ys : 1.0);
  yc_ = yc / s0_;
  mc_ = mc / s0_;
  noise_ = noise / (s0_ * s0_);
}

double AutoregressiveLikelihood::operator()(const Eigen::VectorXd& theta, Eigen::VectorXd* gradient,
                                            double* rho) const {
  const auto d = x_.rows();
  const auto n = x_.cols();
  const Eigen::ArrayXd inv_l = (-theta.head(d).array()).exp();
  const double s = std::exp(theta[d]);
  const double nugget = std::exp(theta[d + 1]);
  const Eigen::MatrixXd xs = x_.array().colwise() * inv_l;
  const Eigen::VectorXd sq = xs.colwise().squaredNorm().transpose();
  Eigen::MatrixXd r2 = -2.0 * xs.transpose() * xs;
  r2.colwise() += sq;
  r2.rowwise() += sq.transpose();
  r2.diagonal().setZero();
  const Eigen::ArrayXXd r = r2.array().max(0.0).sqrt();
  const Eigen::ArrayXXd ex = (-kSqrt5 * r).exp();
  const Eigen::ArrayXXd c = (1.0 + kSqrt5 * r + 5.0 / 3.0 * r.square()) * ex;
  Eigen::MatrixXd k = s * c.matrix();
  k.diagonal().array() += noise_.array() + nugget;
  Eigen::LLT<Eigen::MatrixXd> llt;
  if (factorise(k, llt, s) < 0) return -std::numeric_limits<double>::infinity();
  // rho by generalised least squares: the maximiser of the likelihood in rho for this kernel.
  const Eigen::VectorXd kinv_m = llt.solve(mc_);
  const double mkm = mc_.dot(kinv_m);
  const double rho_hat = fixed_rho_ ? *fixed_rho_ : (mkm > 1e-300 ? kinv_m.dot(yc_) / mkm : 0.0);
  if (rho) *rho = rho_hat;
  const Eigen::VectorXd resid = yc_ - rho_hat * mc_;
  const Eigen::VectorXd alpha = llt.solve(resid);
  const double log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  const double lml = -0.5 * resid.dot(alpha) - 0.5 * log_det - 0.5 * double(n) * kLog2Pi;
  if (gradient) {
    // Envelope theorem (or rho fixed): d/dtheta of the profile = the partial derivative at fixed rho = rho_hat, i.e.
    // 0.5 tr((alpha alpha^T - K^-1) dK/dtheta) (Rasmussen & Williams 2006, eq. 5.9) with alpha = K^-1 (yc - rho mc).
    Eigen::MatrixXd w = -Eigen::PartialPivLU<Eigen::MatrixXd>(k).inverse();
    w.noalias() += alpha * alpha.transpose();
    gradient->resize(d + 2);
    (*gradient)[d] = 0.5 * s * (w.array() * c).sum();
    (*gradient)[d + 1] = 0.5 * nugget * w.diagonal().sum();
    // dK_ab/dlog l_j = s (5/3)(1 + sqrt5 r) exp(-sqrt5 r) (xs_ja - xs_jb)^2; see GaussianProcess.
    w.array() *= (s * 5.0 / 3.0) * (1.0 + kSqrt5 * r) * ex;
    const Eigen::VectorXd row = w.rowwise().sum();
    const Eigen::MatrixXd mx = xs * w;
    for (Eigen::Index j = 0; j < d; ++j)
      (*gradient)[j] = xs.row(j).array().square().matrix().dot(row) - mx.row(j).dot(xs.row(j));
  }
  return lml;
}

int CoKriging::resolve(int level) const {
  const int l = level < 0 ? top() : level;
  if (l < 0 || l > top())
    throw std::out_of_range("CoKriging: level " + std::to_string(level) + " outside 0.." + std::to_string(top()));
  return l;
}

Eigen::VectorXd CoKriging::lower_mean(int level, const Eigen::MatrixXd& x) const {
  Eigen::VectorXd mean, variance;
  predict(x, mean, variance, level - 1);
  return mean;
}

GaussianProcess CoKriging::condition_level(int l) const {
  const auto lu = static_cast<std::size_t>(l);
  const FidelityData& d = data_[lu];
  const Eigen::VectorXd z = d.y - rho_[lu] * lower_mean(l, d.x);
  // The kernel is in units of s0^2; GaussianProcess wants it relative to z's own standard deviation.
  GpHyperparameters h = hyper_.kernels[lu];
  const double shift = 2.0 * (std::log(scale_[lu]) - std::log(gp_scale(z)));
  h.log_signal_variance += shift;
  h.log_nugget += shift;
  return GaussianProcess(d.x, z, noise_[lu], h);
}

CoKriging CoKriging::fit(std::vector<FidelityData> levels, const GpFitOptions& o,
                         const CoKrigingHyperparameters* warm_start) {
  if (levels.empty()) throw std::invalid_argument("CoKriging::fit: no levels");
  CoKriging ck;
  const auto nl = levels.size();
  const bool warm = warm_start && warm_start->kernels.size() == nl && warm_start->rho.size() == nl;
  ck.data_ = std::move(levels);
  ck.hyper_.kernels.resize(nl);
  ck.hyper_.rho.assign(nl, 1.0);
  ck.rho_.assign(nl, 1.0);
  ck.scale_.assign(nl, 1.0);
  for (std::size_t l = 0; l < nl; ++l) {
    const FidelityData& d = ck.data_[l];
    if (d.y.size() == 0 || d.x.rows() != d.y.size())
      throw std::invalid_argument("CoKriging::fit: level " + std::to_string(l) + " needs points, one y per row");
    if (d.x.cols() != ck.data_[0].x.cols())
      throw std::invalid_argument("CoKriging::fit: level " + std::to_string(l) + " has another input dimension");
    ck.noise_.push_back(noise_variances(d));
  }
  // Level 0: a plain GaussianProcess, fitted exactly as the single-fidelity search fits one.
  {
    std::optional<GpHyperparameters> w;
    if (warm) w = warm_start->kernels[0];
    ck.delta_.push_back(GaussianProcess::fit(ck.data_[0].x, ck.data_[0].y, ck.noise_[0], o, w));
    ck.hyper_.kernels[0] = ck.delta_[0].hyperparameters();
  }
  const auto dim = static_cast<unsigned>(ck.data_[0].x.cols() + 2);
  const auto dd = static_cast<Eigen::Index>(dim - 2);
  // delta's signal variance may go 100x above the GP's bound (relative to s0^2): a discrepancy that is a trend
  // (Forrester's f_e - 2 f_c is linear) is a Matern GP with a long length scale and a large variance; capped at the
  // GP's bound, Forrester's 4-point example fits rho = 0.94 instead of its likelihood maximum near 2 (measured).
  const HyperparameterBox box = hyperparameter_box(dd, o, kDeltaSignalHeadroom);
  std::mt19937_64 rng(o.seed ^ 0x9e3779b97f4a7c15ULL);
  for (std::size_t l = 1; l < nl; ++l) {
    const int li = static_cast<int>(l);
    const FidelityData& d = ck.data_[l];
    // Fewer than 3 points leave no residual once the mean and rho are fitted: hold rho at 1 (see the header).
    const std::optional<double> fixed_rho = d.y.size() < 3 ? std::optional<double>(1.0) : std::nullopt;
    const AutoregressiveLikelihood lik(d.x, d.y, ck.lower_mean(li, d.x), ck.noise_[l], fixed_rho);
    // Starts as GaussianProcess::fit chooses them: the warm start, the default, then random ones.
    std::vector<std::vector<double>> starts;
    if (warm && warm_start->kernels[l].log_lengthscales.size() == dd) {
      const Eigen::VectorXd t = warm_start->kernels[l].packed();
      starts.push_back(box.clamp(std::vector<double>(t.data(), t.data() + t.size())));
    }
    starts.push_back(box.clamp(default_hyperparameter_start(dd)));
    {
      // A smooth-discrepancy start (length scale 5, variance 100 s0^2): a trend-like delta is a separate local
      // maximum of the likelihood that starts at short length scales do not reach (Forrester's 4-point example:
      // rho 0.94 from them, 2.0 from this one, with the higher likelihood).
      std::vector<double> t(dim, std::log(5.0));
      t[dd] = std::log(100.0);
      t[dd + 1] = std::log(1e-6);
      starts.push_back(box.clamp(t));
    }
    while (static_cast<int>(starts.size()) < std::max(o.starts, 1)) starts.push_back(box.clamp(random_hyperparameter_start(dd, rng)));
    // At least the default and the smooth start, even with starts = 1 (each start costs one level-l fit, cheap).
    starts.resize(static_cast<std::size_t>(std::max(o.starts, 2)));
    LevelFitData fd{&lik, -std::numeric_limits<double>::infinity(), starts.front()};
    const NloptSettings settings = hyperparameter_fit_settings(box, o.max_evaluations);
    for (auto& start : starts) optimise_with_nlopt(std::ref(fd), settings, start);
    const Eigen::Map<const Eigen::VectorXd> best(fd.best_x.data(), dim);
    double rho = 0;
    lik(best, nullptr, &rho);
    ck.rho_[l] = rho;
    ck.hyper_.rho[l] = rho;
    ck.hyper_.kernels[l] = GpHyperparameters::unpack(best);
    ck.scale_[l] = lik.scale();
    ck.delta_.push_back(ck.condition_level(li));
  }
  return ck;
}

GpPrediction CoKriging::predict(const Eigen::VectorXd& x, int level) const {
  const int l = resolve(level);
  GpPrediction p = delta_[0].predict(x);
  for (int k = 1; k <= l; ++k) {
    const double rho = rho_[static_cast<std::size_t>(k)];
    const GpPrediction q = delta_[static_cast<std::size_t>(k)].predict(x);
    p = {rho * p.mean + q.mean, rho * rho * p.variance + q.variance};
  }
  return p;
}

void CoKriging::predict(const Eigen::MatrixXd& xs, Eigen::VectorXd& mean, Eigen::VectorXd& variance,
                        int level) const {
  const int l = resolve(level);
  delta_[0].predict(xs, mean, variance);
  Eigen::VectorXd m, v;
  for (int k = 1; k <= l; ++k) {
    const double rho = rho_[static_cast<std::size_t>(k)];
    delta_[static_cast<std::size_t>(k)].predict(xs, m, v);
    mean = rho * mean + m;
    variance = rho * rho * variance + v;
  }
}

void CoKriging::predict_levels(const Eigen::MatrixXd& xs, Eigen::MatrixXd& mean, Eigen::MatrixXd& variance) const {
  const auto nl = static_cast<Eigen::Index>(levels());
  mean.resize(xs.rows(), nl);
  variance.resize(xs.rows(), nl);
  Eigen::VectorXd m, v;
  for (Eigen::Index k = 0; k < nl; ++k) {
    delta_[static_cast<std::size_t>(k)].predict(xs, m, v);
    if (k == 0) {
      mean.col(0) = m;
      variance.col(0) = v;
    } else {
      const double rho = rho_[static_cast<std::size_t>(k)];
      mean.col(k) = rho * mean.col(k - 1) + m;
      variance.col(k) = rho * rho * variance.col(k - 1) + v;
    }
  }
}

void CoKriging::predict_gradient(const Eigen::VectorXd& x, GpPrediction& p, Eigen::VectorXd& d_mean,
                                 Eigen::VectorXd& d_variance, int level) const {
  const int l = resolve(level);
  delta_[0].predict_gradient(x, p, d_mean, d_variance);
  GpPrediction q;
  Eigen::VectorXd dm, dv;
  for (int k = 1; k <= l; ++k) {
    const double rho = rho_[static_cast<std::size_t>(k)];
    delta_[static_cast<std::size_t>(k)].predict_gradient(x, q, dm, dv);
    p = {rho * p.mean + q.mean, rho * rho * p.variance + q.variance};
    d_mean = rho * d_mean + dm;
    d_variance = rho * rho * d_variance + dv;
  }
}

double CoKriging::correlation(const Eigen::VectorXd& x, int level) const {
  const int l = resolve(level);
  if (l == top()) return 1.0;
  double rho_product = 1.0;
  for (int k = l + 1; k <= top(); ++k) rho_product *= rho_[static_cast<std::size_t>(k)];
  const double v_l = predict(x, l).variance;
  const double v_top = predict(x, top()).variance;
  if (!(v_top > 0)) return 1.0;
  return std::min(1.0, std::abs(rho_product) * std::sqrt(v_l / v_top));
}

void CoKriging::add_observation(int level, const Eigen::VectorXd& x, double y, double noise_variance) {
  const int l = resolve(level);
  const auto lu = static_cast<std::size_t>(l);
  const double z = l == 0 ? y : y - rho_[lu] * predict(x, l - 1).mean;
  FidelityData& d = data_[lu];
  const auto n = d.x.rows();
  d.x.conservativeResize(n + 1, Eigen::NoChange);
  d.x.row(n) = x.transpose();
  d.y.conservativeResize(n + 1);
  d.y[n] = y;
  if (d.standard_error.size() > 0 || noise_variance > 0) {
    if (d.standard_error.size() == 0) d.standard_error = Eigen::VectorXd::Zero(n);
    d.standard_error.conservativeResize(n + 1);
    d.standard_error[n] = std::sqrt(noise_variance);
  }
  noise_[lu].conservativeResize(n + 1);
  noise_[lu][n] = noise_variance;
  delta_[lu].add_observation(x, z, noise_variance);
  // The levels above regress on mu_l, which has just changed at (and near) x.
  for (int k = l + 1; k <= top(); ++k) delta_[static_cast<std::size_t>(k)] = condition_level(k);
}

}  // namespace liftopt::optimizer
