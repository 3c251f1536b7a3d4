#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "optimizer/acquisition.hpp"

namespace opt = liftopt::optimizer;

namespace {

// Monte-Carlo EHVI: mean of the improvement HV(P + y) - HV(P) over y ~ N(mean, sd^2). The improvement of one
// sample is computed on the boxes (checked against the independent hypervolume code in
// ZeroVarianceIsTheHypervolumeImprovement), which is cheap enough for 10^6 samples (standard error ~0.1-0.3 %).
double monte_carlo_ehvi(const std::vector<opt::Point>& front, const opt::Point& ref, const std::vector<double>& mean,
                        const std::vector<double>& sd, int samples, std::uint64_t seed, double* standard_error) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const auto boxes = opt::non_dominated_boxes(front, ref);
  double sum = 0, sum2 = 0;
  std::vector<double> y(mean.size());
  for (int s = 0; s < samples; ++s) {
    for (std::size_t k = 0; k < mean.size(); ++k) y[k] = mean[k] + sd[k] * g(rng);
    const double i = opt::hypervolume_improvement(boxes, y);
    sum += i;
    sum2 += i * i;
  }
  const double m = sum / samples;
  *standard_error = std::sqrt(std::max(sum2 / samples - m * m, 0.0) / samples);
  return m;
}

}  // namespace

TEST(Ehvi, MatchesMonteCarlo2D) {
  // Front on 1 - sqrt(f1) at 6 points, reference (1.1, 1.1); candidates straddle the front; 10^6 samples give a
  // standard error below 0.5 % of the estimate, so 2 % is at least a 4-sigma band (checked).
  std::vector<opt::Point> front;
  for (int i = 0; i < 6; ++i) {
    const double a = 0.05 + 0.18 * i;
    front.push_back({a, 1 - std::sqrt(a)});
  }
  const opt::Point ref{1.1, 1.1};
  const auto boxes = opt::non_dominated_boxes(front, ref);
  struct Case {
    std::vector<double> mean, sd;
  };
  for (const auto& c : {Case{{0.3, 0.3}, {0.1, 0.1}}, Case{{0.6, 0.3}, {0.05, 0.2}}, Case{{0.7, 0.6}, {0.3, 0.3}},
                        Case{{0.1, 0.6}, {0.02, 0.05}}}) {
    const double exact = opt::expected_hypervolume_improvement(boxes, c.mean, c.sd);
    double se = 0;
    const double mc = monte_carlo_ehvi(front, ref, c.mean, c.sd, 1000000, 17, &se);
    EXPECT_LT(4 * se, 0.02 * mc);  // the band is wide enough to mean something, narrow enough to be a test
    EXPECT_NEAR(exact, mc, 0.02 * mc) << "mean " << c.mean[0] << "," << c.mean[1];
  }
}

TEST(Ehvi, MatchesMonteCarlo3D) {
  // 8 points on the unit sphere's positive octant against (1.1, 1.1, 1.1); 10^6 samples, 2 % band (>= 4 sigma).
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0, 1);
  std::vector<opt::Point> front;
  for (int i = 0; i < 8; ++i) {
    opt::Point p{std::abs(g(rng)), std::abs(g(rng)), std::abs(g(rng))};
    const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (auto& v : p) v /= n;
    front.push_back(p);
  }
  const opt::Point ref{1.1, 1.1, 1.1};
  const auto boxes = opt::non_dominated_boxes(front, ref);
  for (const auto& mean : {std::vector<double>{0.5, 0.5, 0.5}, std::vector<double>{0.2, 0.9, 0.4},
                           std::vector<double>{0.7, 0.6, 0.7}}) {
    const std::vector<double> sd{0.25, 0.2, 0.3};
    const double exact = opt::expected_hypervolume_improvement(boxes, mean, sd);
    double se = 0;
    const double mc = monte_carlo_ehvi(front, ref, mean, sd, 1000000, 23, &se);
    EXPECT_LT(4 * se, 0.02 * mc) << "se " << se;
    EXPECT_NEAR(exact, mc, 0.02 * mc) << mean[0] << "," << mean[1] << "," << mean[2];
  }
}

TEST(Ehvi, ZeroVarianceIsTheHypervolumeImprovement) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t d : {2u, 3u}) {
    std::vector<opt::Point> front(10, opt::Point(d));
    for (auto& p : front)
      for (auto& v : p) v = u(rng);
    const opt::Point ref(d, 1.0);
    const auto boxes = opt::non_dominated_boxes(front, ref);
    for (int t = 0; t < 20; ++t) {
      std::vector<double> y(d);
      for (auto& v : y) v = u(rng);
      auto with = front;
      with.push_back(y);
      const double hvi = opt::hypervolume(with, ref) - opt::hypervolume(front, ref);
      EXPECT_NEAR(opt::hypervolume_improvement(boxes, y), hvi, 1e-12);
      EXPECT_NEAR(opt::expected_hypervolume_improvement(boxes, y, std::vector<double>(d, 0.0)), hvi, 1e-12);
    }
  }
}

TEST(ExpectedImprovement, ClosedFormAndTail) {
  // best = mean: EI = sd * phi(0) = sd / sqrt(2 pi)
  EXPECT_NEAR(opt::expected_improvement(1.0, 1.0, 2.0), 2.0 / std::sqrt(2 * M_PI), 1e-14);
  // far tail: stays positive and decreasing (no cancellation to 0 or negative values)
  double prev = opt::expected_improvement(0.0, 7.0, 1.0);
  for (double m = 8.0; m < 30.0; m += 1.0) {
    const double v = opt::expected_improvement(0.0, m, 1.0);
    EXPECT_GT(v, 0.0);
    EXPECT_LT(v, prev);
    prev = v;
  }
  // continuity across the switch to the asymptotic series at beta = -8
  EXPECT_NEAR(opt::expected_shortfall(-8.0 + 1e-9, 0, 1) / opt::expected_shortfall(-8.0 - 1e-9, 0, 1), 1.0, 1e-3);
}

TEST(Parego, AugmentedChebyshev) {
  EXPECT_DOUBLE_EQ(opt::augmented_chebyshev({0.2, 0.8}, {0.5, 0.5}, 0.05), 0.4 + 0.05 * 0.5);
}
