#include <gtest/gtest.h>

#include "core/error.hpp"
#include "optimizer/regression.hpp"

namespace opt = liftopt::optimizer;

// Made-up data, every figure computed by hand:
//   x = (1, 2, 3), y = (2, 4, 7): sum xy = 31, sum x^2 = 14, k = 31/14 = 2.2142857
//   residuals y - k x = (-0.2142857, -0.4285714, 0.3571429), SS_res = 69 - 31^2/14 = 0.3571429
//   mean y = 13/3, SS_tot = 12.666667, R^2 = 1 - 0.3571429/12.666667 = 0.9718045
//   uncentred R^2 = 1 - 0.3571429/69 = 0.9948240; se(k) = sqrt(0.3571429 / 2 / 14) = 0.1129385
//   Pearson r^2 = 5^2 / (2 x 12.666667) = 0.9868421
//   reverse x = c y: SS_res = 14 - 31^2/69 = 0.0724638, SS_tot(x) = 2, R^2 = 0.9637681
TEST(ProportionalFit, MatchesAHandComputation) {
  const opt::ProportionalFit f = opt::fit_proportional({1, 2, 3}, {2, 4, 7});
  EXPECT_EQ(f.points, 3u);
  EXPECT_NEAR(f.coefficient, 31.0 / 14.0, 1e-12);
  EXPECT_NEAR(f.r_squared, 0.9718045, 1e-6);
  EXPECT_NEAR(f.r_squared_uncentred, 0.9948240, 1e-6);
  EXPECT_NEAR(f.coefficient_stderr, 0.1129385, 1e-6);
  EXPECT_NEAR(f.pearson_r_squared, 0.9868421, 1e-6);
  EXPECT_NEAR(f.r_squared_reverse, 0.9637681, 1e-6);
  ASSERT_EQ(f.residuals.size(), 3u);
  EXPECT_NEAR(f.residuals[0], -0.2142857, 1e-6);
  EXPECT_NEAR(f.residuals[2], 0.3571429, 1e-6);
  EXPECT_EQ(f.worst, 1u);
}

// Seed 000 Table 3: measured and PFC3D-predicted net power of the seven laboratory setups. The paper's
// calibration coefficient 0.442 is the through-origin slope of measured on predicted; without setup 6 (the
// largest residual) it is 0.499. The paper's R^2 (0.764, 0.900 without setup 6) is not defined there; the
// reverse-regression R^2 comes nearest (0.774, 0.902), the forward centred R^2 is 0.603 / 0.835.
TEST(ProportionalFit, ReproducesSeed000Table3) {
  const std::vector<double> measured = {5.0, 10.0, 15.0, 17.5, 10.0, 15.0, 25.0};
  const std::vector<double> predicted = {4.846, 15.446, 22.780, 39.323, 14.198, 48.285, 53.392};
  const opt::ProportionalFit all = opt::fit_proportional(predicted, measured);
  EXPECT_NEAR(all.coefficient, 0.442, 5e-4);
  EXPECT_EQ(all.worst, 5u);
  EXPECT_NEAR(all.r_squared_reverse, 0.774, 1e-3);
  EXPECT_NEAR(all.r_squared, 0.603, 1e-3);
  const opt::ProportionalFit without = opt::fit_proportional_without(predicted, measured, all.worst);
  EXPECT_EQ(without.points, 6u);
  EXPECT_NEAR(without.coefficient, 0.499, 5e-4);
  EXPECT_NEAR(without.r_squared_reverse, 0.902, 1e-3);
}

TEST(ProportionalFit, RejectsDataWithoutASlope) {
  EXPECT_THROW(opt::fit_proportional({0, 0}, {1, 2}), liftopt::core::InputError);
  EXPECT_THROW(opt::fit_proportional({1, 2}, {1}), liftopt::core::InputError);
  EXPECT_THROW(opt::fit_proportional_without({1, 2}, {1, 2}, 0), liftopt::core::InputError);
}
