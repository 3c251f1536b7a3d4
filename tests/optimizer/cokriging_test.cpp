#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "optimizer/cokriging.hpp"
#include "optimizer/multifidelity_problems.hpp"

namespace opt = liftopt::optimizer;

namespace {

Eigen::MatrixXd uniform_inputs(int n, int d, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::MatrixXd x(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) x(i, j) = u(rng);
  return x;
}

// A two-level function with a known linear relation: f_high = 1.8 f_low + a smooth small discrepancy.
double low_2d(const Eigen::VectorXd& x) { return std::sin(6.0 * x[0]) + std::cos(4.0 * x[1]) + x[0] * x[1]; }
double high_2d(const Eigen::VectorXd& x) { return 1.8 * low_2d(x) + 0.3 * (x[0] - 0.5) * (x[0] - 0.5) + 0.1 * x[1]; }

template <class F>
opt::FidelityData sample(const Eigen::MatrixXd& x, F f) {
  opt::FidelityData d;
  d.x = x;
  d.y.resize(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) d.y[i] = f(Eigen::VectorXd(x.row(i).transpose()));
  return d;
}

// Population standard deviation, as GaussianProcess standardises.
double pop_sd(const Eigen::VectorXd& z) { return std::sqrt((z.array() - z.mean()).square().mean()); }

}  // namespace

TEST(CoKriging, RecoversRhoAndBeatsSingleLevelGpOnFewHighPoints) {
  std::mt19937_64 rng(3);
  const Eigen::MatrixXd xl = uniform_inputs(40, 2, rng);
  const Eigen::MatrixXd xh = xl.topRows(8);  // nested
  opt::GpFitOptions o;
  const auto ck = opt::CoKriging::fit({sample(xl, low_2d), sample(xh, high_2d)}, o);
  EXPECT_NEAR(ck.rho(1), 1.8, 0.05 * 1.8);
  const auto gp = opt::GaussianProcess::fit(xh, sample(xh, high_2d).y, Eigen::VectorXd::Zero(8), o);
  const Eigen::MatrixXd xt = uniform_inputs(400, 2, rng);
  double se_ck = 0, se_gp = 0;
  for (Eigen::Index i = 0; i < xt.rows(); ++i) {
    const Eigen::VectorXd x = xt.row(i).transpose();
    se_ck += std::pow(ck.predict(x).mean - high_2d(x), 2);
    se_gp += std::pow(gp.predict(x).mean - high_2d(x), 2);
  }
  const double ratio = std::sqrt(se_ck / se_gp);
  std::cout << "rho " << ck.rho(1) << " (true 1.8); RMSE co-kriging / GP on the 8 high points: " << ratio << "\n";
  // The low level carries the shape; 8 points alone cannot resolve sin(6 x1) + cos(4 x2) in 2-D.
  EXPECT_LT(ratio, 0.3);
}

TEST(CoKriging, OneLevelIsTheGaussianProcessBitForBit) {
  std::mt19937_64 rng(5);
  const Eigen::MatrixXd x = uniform_inputs(15, 2, rng);
  opt::FidelityData d = sample(x, low_2d);
  d.standard_error = Eigen::VectorXd::Constant(15, 0.01);
  d.standard_error[3] = std::nan("");  // unknown: no known noise, as in the search
  Eigen::VectorXd noise = d.standard_error.array().square();
  noise[3] = 0;
  opt::GpFitOptions o;
  o.seed = 11;
  auto ck = opt::CoKriging::fit({d}, o);
  auto gp = opt::GaussianProcess::fit(x, d.y, noise, o);
  const Eigen::MatrixXd xt = uniform_inputs(20, 2, rng);
  auto same = [&] {
    for (Eigen::Index i = 0; i < xt.rows(); ++i) {
      const Eigen::VectorXd xi = xt.row(i).transpose();
      const auto a = ck.predict(xi);
      const auto b = gp.predict(xi);
      EXPECT_EQ(a.mean, b.mean);
      EXPECT_EQ(a.variance, b.variance);
      opt::GpPrediction pa, pb;
      Eigen::VectorXd dma, dva, dmb, dvb;
      ck.predict_gradient(xi, pa, dma, dva);
      gp.predict_gradient(xi, pb, dmb, dvb);
      EXPECT_EQ(dma, dmb);
      EXPECT_EQ(dva, dvb);
    }
    Eigen::VectorXd ma, va, mb, vb;
    ck.predict(xt, ma, va);
    gp.predict(xt, mb, vb);
    EXPECT_EQ(ma, mb);
    EXPECT_EQ(va, vb);
  };
  same();
  const Eigen::VectorXd xf = xt.row(0).transpose();
  ck.add_observation(0, xf, 0.7);
  gp.add_observation(xf, 0.7);
  same();
}

TEST(CoKriging, ForresterElevenLowFourHighBeatsGpOnTheFour) {
  // Forrester et al. 2007's example: the cheap function at 11 evenly spaced points, the expensive one at 4 of
  // them (0, 0.4, 0.6, 1).
  Eigen::MatrixXd xl(11, 1), xh(4, 1);
  for (int i = 0; i < 11; ++i) xl(i, 0) = i / 10.0;
  xh << 0.0, 0.4, 0.6, 1.0;
  auto lo = [](const Eigen::VectorXd& x) { return opt::forrester_low(x[0]); };
  auto hi = [](const Eigen::VectorXd& x) { return opt::forrester_high(x[0]); };
  opt::GpFitOptions o;
  const auto ck = opt::CoKriging::fit({sample(xl, lo), sample(xh, hi)}, o);
  const auto gp = opt::GaussianProcess::fit(xh, sample(xh, hi).y, Eigen::VectorXd::Zero(4), o);
  double se_ck = 0, se_gp = 0;
  for (int i = 0; i <= 200; ++i) {
    const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, i / 200.0);
    se_ck += std::pow(ck.predict(x).mean - hi(x), 2);
    se_gp += std::pow(gp.predict(x).mean - hi(x), 2);
  }
  const double rmse_ck = std::sqrt(se_ck / 201), rmse_gp = std::sqrt(se_gp / 201);
  std::cout << "Forrester: rho " << ck.rho(1) << ", RMSE co-kriging " << rmse_ck << ", GP on 4 points " << rmse_gp
            << "\n";
  // f_e = 2 f_c - 20 (x - 0.5) - 10 exactly: rho = 2 and a linear delta, which the Matern GP reproduces well.
  EXPECT_LT(rmse_ck, 0.25 * rmse_gp);
  EXPECT_NEAR(ck.rho(1), 2.0, 0.1);
}

TEST(CoKriging, TwoFullFidelityPointsDoNotCollapseTheDiscrepancyVariance) {
  // With 2 points the mean and a profiled rho fit them exactly (zero residual); rho is held at 1 instead, so delta
  // keeps a variance and the cheap level is not taken for a perfect stand-in of the full one.
  Eigen::MatrixXd xl(6, 1);
  xl << 0.1, 0.8, 0.45, 0.3, 0.6, 0.95;
  auto lo = [](const Eigen::VectorXd& x) { return opt::forrester_low(x[0]); };
  auto hi = [](const Eigen::VectorXd& x) { return opt::forrester_high(x[0]); };
  const auto ck = opt::CoKriging::fit({sample(xl, lo), sample(xl.topRows(2), hi)}, opt::GpFitOptions{});
  EXPECT_EQ(ck.rho(1), 1.0);
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 0.5);
  EXPECT_GT(ck.delta(1).predict(x).variance, 1e-3 * ck.predict(x, 0).variance);
  EXPECT_LT(ck.correlation(x, 0), 0.999);
  // with 3 points rho is profiled again
  const auto ck3 = opt::CoKriging::fit({sample(xl, lo), sample(xl.topRows(3), hi)}, opt::GpFitOptions{});
  EXPECT_NE(ck3.rho(1), 1.0);
}

TEST(CoKriging, ProfileLikelihoodGradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(7);
  const Eigen::MatrixXd x = uniform_inputs(12, 2, rng);
  Eigen::VectorXd y(12), m(12);
  for (int i = 0; i < 12; ++i) {
    const Eigen::VectorXd xi = x.row(i).transpose();
    y[i] = high_2d(xi);
    m[i] = low_2d(xi) + 0.05 * std::sin(20 * xi[0]);  // an imperfect lower-level mean
  }
  const opt::AutoregressiveLikelihood lik(x, y, m, Eigen::VectorXd::Constant(12, 1e-4));
  Eigen::VectorXd theta(4);
  theta << std::log(0.4), std::log(0.7), std::log(1.3), std::log(1e-3);
  Eigen::VectorXd g;
  lik(theta, &g);
  for (int j = 0; j < 4; ++j) {
    const double h = 1e-5;
    Eigen::VectorXd tp = theta, tm = theta;
    tp[j] += h;
    tm[j] -= h;
    const double fd = (lik(tp) - lik(tm)) / (2 * h);
    EXPECT_NEAR(g[j], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << j;
  }
}

TEST(CoKriging, ProfiledRhoMaximisesTheGaussianProcessLikelihoodOfTheResidual) {
  // The profile likelihood at theta equals GaussianProcess's own log marginal likelihood of z = y - rho m at the
  // same kernel (converted to z's standardisation, with the Jacobian n log s), and rho_hat is its maximiser.
  std::mt19937_64 rng(9);
  const Eigen::MatrixXd x = uniform_inputs(14, 2, rng);
  Eigen::VectorXd y(14), m(14);
  for (int i = 0; i < 14; ++i) {
    const Eigen::VectorXd xi = x.row(i).transpose();
    y[i] = high_2d(xi);
    m[i] = low_2d(xi);
  }
  const Eigen::VectorXd noise = Eigen::VectorXd::Constant(14, 1e-3);
  const opt::AutoregressiveLikelihood lik(x, y, m, noise);
  Eigen::VectorXd theta(4);
  theta << std::log(0.5), std::log(0.3), std::log(0.8), std::log(1e-4);
  double rho = 0;
  const double profile = lik(theta, nullptr, &rho) - 14 * std::log(lik.scale());
  auto gp_lml = [&](double r) {
    const Eigen::VectorXd z = y - r * m;
    const double s = pop_sd(z);
    Eigen::VectorXd t = theta;
    t[2] += 2 * (std::log(lik.scale()) - std::log(s));
    t[3] += 2 * (std::log(lik.scale()) - std::log(s));
    const opt::GaussianProcess gp(x, z, noise, opt::GpHyperparameters::unpack(t));
    return gp.log_marginal_likelihood(t) - 14 * std::log(s);
  };
  EXPECT_NEAR(profile, gp_lml(rho), 1e-8 * std::abs(profile));
  EXPECT_GT(gp_lml(rho), gp_lml(rho + 0.02));
  EXPECT_GT(gp_lml(rho), gp_lml(rho - 0.02));
}

TEST(CoKriging, PredictionGradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(13);
  const Eigen::MatrixXd xl = uniform_inputs(25, 2, rng);
  const auto ck = opt::CoKriging::fit({sample(xl, low_2d), sample(xl.topRows(7), high_2d)}, opt::GpFitOptions{});
  const Eigen::Vector2d x(0.37, 0.61);
  opt::GpPrediction p;
  Eigen::VectorXd dm, dv;
  ck.predict_gradient(x, p, dm, dv);
  EXPECT_NEAR(p.mean, ck.predict(x).mean, 1e-12 * std::max(1.0, std::abs(p.mean)));
  EXPECT_NEAR(p.variance, ck.predict(x).variance, 1e-12);
  for (int j = 0; j < 2; ++j) {
    const double h = 1e-6;
    Eigen::VectorXd xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    EXPECT_NEAR(dm[j], (ck.predict(xp).mean - ck.predict(xm).mean) / (2 * h), 1e-5 * std::max(1.0, std::abs(dm[j])));
    EXPECT_NEAR(dv[j], (ck.predict(xp).variance - ck.predict(xm).variance) / (2 * h),
                1e-5 * std::max(1e-3, std::abs(dv[j])));
  }
}

TEST(CoKriging, RecursivePredictionIsRhoTimesTheLowerLevelPlusDelta) {
  std::mt19937_64 rng(17);
  const Eigen::MatrixXd xl = uniform_inputs(20, 2, rng);
  const auto ck = opt::CoKriging::fit({sample(xl, low_2d), sample(xl.topRows(6), high_2d)}, opt::GpFitOptions{});
  const Eigen::Vector2d x(0.2, 0.9);
  const auto p0 = ck.predict(x, 0), p1 = ck.predict(x, 1), d1 = ck.delta(1).predict(x);
  EXPECT_DOUBLE_EQ(p1.mean, ck.rho(1) * p0.mean + d1.mean);
  EXPECT_DOUBLE_EQ(p1.variance, ck.rho(1) * ck.rho(1) * p0.variance + d1.variance);
  EXPECT_DOUBLE_EQ(ck.correlation(x, 0), std::abs(ck.rho(1)) * std::sqrt(p0.variance / p1.variance));
  EXPECT_EQ(ck.correlation(x, 1), 1.0);
  Eigen::MatrixXd mean, var;
  ck.predict_levels(x.transpose(), mean, var);
  EXPECT_NEAR(mean(0, 1), p1.mean, 1e-12 * std::abs(p1.mean));  // matrix and vector paths round differently
  EXPECT_NEAR(var(0, 0), p0.variance, 1e-12 * p0.variance);
}

TEST(CoKriging, ABelievedLowObservationShrinksTheFullLevelsVariance) {
  std::mt19937_64 rng(19);
  const Eigen::MatrixXd xl = uniform_inputs(10, 2, rng);
  auto ck = opt::CoKriging::fit({sample(xl, low_2d), sample(xl.topRows(5), high_2d)}, opt::GpFitOptions{});
  const Eigen::Vector2d x(0.95, 0.05);
  const auto before = ck.predict(x);
  const double v0 = ck.predict(x, 0).variance;
  ck.add_observation(0, x, ck.predict(x, 0).mean);
  EXPECT_LT(ck.predict(x, 0).variance, 1e-2 * v0);
  // Only the inherited part rho^2 sigma_0^2 goes; delta's own variance stays.
  EXPECT_LT(ck.predict(x).variance, before.variance);
  EXPECT_NEAR(ck.predict(x).variance, ck.delta(1).predict(x).variance, 1e-2 * before.variance);
  EXPECT_EQ(ck.data(0).y.size(), 11);
  ck.add_observation(1, x, ck.predict(x).mean);
  EXPECT_LT(ck.predict(x).variance, 1e-2 * before.variance);
}

TEST(CoKriging, BadLevelsAreProgrammerErrors) {
  opt::FidelityData empty;
  empty.x.resize(0, 2);
  EXPECT_THROW(opt::CoKriging::fit({}, opt::GpFitOptions{}), std::invalid_argument);
  EXPECT_THROW(opt::CoKriging::fit({empty}, opt::GpFitOptions{}), std::invalid_argument);
  std::mt19937_64 rng(1);
  const auto ck = opt::CoKriging::fit({sample(uniform_inputs(5, 2, rng), low_2d)}, opt::GpFitOptions{});
  EXPECT_THROW(ck.predict(Eigen::Vector2d(0.5, 0.5), 1), std::out_of_range);
}
