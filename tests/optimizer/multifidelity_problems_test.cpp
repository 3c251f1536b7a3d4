#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/error.hpp"
#include "optimizer/multifidelity_problems.hpp"
#include "optimizer/test_problems.hpp"

namespace opt = liftopt::optimizer;

TEST(MultiFidelityProblems, ForresterHighFidelityMinimumIsMinus6Point0207At0Point7572) {
  // Golden-section search on [0.6, 0.9], where f_e has its one minimum.
  double a = 0.6, b = 0.9;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 100; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    (opt::forrester_high(c) < opt::forrester_high(d) ? b : a) = (opt::forrester_high(c) < opt::forrester_high(d) ? d : c);
  }
  const double x = 0.5 * (a + b);
  EXPECT_NEAR(x, 0.7572, 1e-4);
  EXPECT_NEAR(opt::forrester_high(x), -6.0207, 1e-4);
  const auto p = opt::multifidelity_problem("forrester");
  EXPECT_NEAR(p.optimum, opt::forrester_high(x), 1e-9);
  EXPECT_NEAR(p.evaluate(p.optimum_x, 1)[0], p.optimum, 1e-9);
  // By hand: at x = 0.5, (6x - 2)^2 = 1 and sin(12x - 4) = sin 2 = 0.9092974268, so f_c = 0.5 sin 2 + 0 + 5.
  EXPECT_NEAR(opt::forrester_high(0.5), 0.9092974268256817, 1e-14);
  EXPECT_NEAR(p.evaluate({0.5}, 0)[0], 5.4546487134128405, 1e-13);
}

TEST(MultiFidelityProblems, CurrinAtAPointCheckedByHand) {
  // x = (0.5, 0.5): bracket 1 - e^-1 = 0.6321205588; numerator 287.5 + 475 + 1046 + 60 = 1868.5; denominator
  // 12.5 + 125 + 2 + 20 = 159.5; f = 0.6321205588 * 11.714733542 = 7.405123913 (and the low level, the mean of f at
  // (0.55, 0.55), (0.55, 0.45), (0.45, 0.55), (0.45, 0.45), by an independent Python evaluation: 7.442479583).
  EXPECT_NEAR(opt::currin_high(0.5, 0.5), 7.40512391329881, 1e-11);
  EXPECT_NEAR(opt::currin_low(0.5, 0.5), 7.442479583871107, 1e-11);
  // x2 = 0: the bracket is its limit 1 (no division by zero): f(0, 0) = 60 / 20 = 3.
  EXPECT_DOUBLE_EQ(opt::currin_high(0.0, 0.0), 3.0);
  const auto p = opt::multifidelity_problem("currin");
  EXPECT_DOUBLE_EQ(p.evaluate({0.5, 0.5}, 1)[0], -opt::currin_high(0.5, 0.5));  // maximised: -f
  EXPECT_NEAR(p.evaluate(p.optimum_x, 1)[0], p.optimum, 1e-9);
  double best = 1e300;
  for (int i = 0; i <= 400; ++i)
    for (int j = 0; j <= 400; ++j) best = std::min(best, p.evaluate({i / 400.0, j / 400.0}, 1)[0]);
  EXPECT_GE(best, p.optimum - 1e-12);
  EXPECT_LT(best, p.optimum + 1e-3);
}

TEST(MultiFidelityProblems, ParkHasX3SquaredAndItsStableFormMatchesTheDirectOne) {
  // x = 0.5 everywhere, by hand: (x2 + x3^2) x4 / x1^2 = 0.75 * 0.5 / 0.25 = 1.5, (0.5/2)(sqrt 2.5 - 1) = 0.1452847;
  // (x1 + 3 x4) exp(1 + sin 0.5) = 2 * 4.3904228 = 8.7808456; f = 8.9261304. With Emukit's (x2 + x3) it would be
  // 0.25 (sqrt 3 - 1) + 8.7808456 = 8.9638583.
  const std::vector<double> half(4, 0.5);
  EXPECT_NEAR(opt::park_high(half), 8.926130363363933, 1e-11);
  EXPECT_GT(std::abs(opt::park_high(half) - 8.9638583), 0.03);
  // Low level: (1 + sin(0.5)/10) f - 1 + 0.25 + 0.25 + 0.5 = 1.0479426 * 8.9261304 = 9.3540718.
  EXPECT_NEAR(opt::park_low(half), 9.354071849074643, 1e-11);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  for (int i = 0; i < 100; ++i) {
    const std::vector<double> x{u(rng), u(rng), u(rng), u(rng)};
    const double direct = x[0] / 2 * (std::sqrt(1 + (x[1] + x[2] * x[2]) * x[3] / (x[0] * x[0])) - 1) +
                          (x[0] + 3 * x[3]) * std::exp(1 + std::sin(x[2]));
    EXPECT_NEAR(opt::park_high(x), direct, 1e-12 * std::abs(direct));
  }
  const auto p = opt::multifidelity_problem("park");
  EXPECT_NEAR(p.evaluate(p.optimum_x, 1)[0], p.optimum, 1e-12);
  for (int i = 0; i < 20000; ++i) EXPECT_GE(p.evaluate({u(rng), u(rng), u(rng), u(rng)}, 1)[0], p.optimum);
  EXPECT_TRUE(std::isfinite(p.evaluate({0.0, 0.3, 0.3, 0.3}, 1)[0]));  // x1 = 0: the limit, not 0/0
}

TEST(MultiFidelityProblems, Zdt1FullLevelIsZdt1AndTheLowLevelIsItsBiasedCopy) {
  const auto p = opt::multifidelity_problem("zdt1_mf");
  const auto ref = opt::test_problem("zdt1");
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 20; ++i) {
    std::vector<double> x(6);
    for (auto& v : x) v = u(rng);
    const auto hi = p.evaluate(x, 1), lo = p.evaluate(x, 0), z = ref.evaluate(x);
    for (int k = 0; k < 2; ++k) {
      EXPECT_DOUBLE_EQ(hi[k], z[k]);
      EXPECT_NEAR(lo[k], (1 + std::sin(x[0]) / 10) * z[k] - 0.1 * x[1] + 0.05, 1e-14);
    }
  }
}

// Deb, Thiele, Laumanns & Zitzler 2002 with M = 2: at g = 0 (x2..x6 = 1/2) the point is on the unit circle at angle
// x1 pi/2; off it both objectives scale by 1 + g. The cheap level is zdt1_mf's bias applied to it.
TEST(MultiFidelityProblems, Dtlz2FullLevelIsTheTwoObjectiveDtlz2AndTheLowLevelIsItsBiasedCopy) {
  const auto p = opt::multifidelity_problem("dtlz2_mf");
  ASSERT_EQ(p.objectives, 2);
  ASSERT_EQ(p.variables, 6);
  for (double x1 : {0.0, 0.3, 0.5, 1.0}) {
    const auto f = p.evaluate({x1, 0.5, 0.5, 0.5, 0.5, 0.5}, 1);
    EXPECT_NEAR(f[0], std::cos(x1 * std::numbers::pi / 2), 1e-15);
    EXPECT_NEAR(f[1], std::sin(x1 * std::numbers::pi / 2), 1e-15);
  }
  const std::vector<double> x{0.2, 0.9, 0.1, 0.5, 0.7, 0.4};
  const double g = 0.16 + 0.16 + 0 + 0.04 + 0.01;
  const auto hi = p.evaluate(x, 1), lo = p.evaluate(x, 0);
  EXPECT_NEAR(hi[0], (1 + g) * std::cos(0.1 * std::numbers::pi), 1e-14);
  EXPECT_NEAR(hi[1], (1 + g) * std::sin(0.1 * std::numbers::pi), 1e-14);
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(lo[k], (1 + std::sin(0.2) / 10) * hi[k] - 0.1 * 0.9 + 0.05, 1e-14);
  // the true front's hypervolume against (1.1, 1.1): the square less the quarter disc
  EXPECT_NEAR(p.true_hypervolume, 1.21 - std::numbers::pi / 4, 1e-15);
}

TEST(MultiFidelityProblems, UnknownNameNamesTheKnownOnes) {
  try {
    opt::multifidelity_problem("branin");
    FAIL();
  } catch (const liftopt::core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'branin'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("forrester, currin, park, zdt1_mf"), std::string::npos);
  }
  const auto p = opt::multifidelity_problem("currin");
  EXPECT_THROW(p.evaluate({0.5, 0.5}, 2), std::invalid_argument);
  EXPECT_THROW(p.evaluate({0.5}, 0), std::invalid_argument);
  EXPECT_THROW(p.evaluate({0.5, 1.5}, 0), std::invalid_argument);
}
