// The window estimate of an adaptive run: revolutions' batch means, and finer batches that may only raise the
// standard error.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dem/estimate.hpp"

namespace liftopt::dem {
namespace {

// With no finer batches than revolutions it is the revolutions' batch means, bit for bit.
TEST(WindowEstimate, WithoutFinerBatchesIsTheRevolutionsBatchMeans) {
  const std::vector<double> rev = {10.0, 12.0, 11.0};
  const Estimate a = window_estimate(rev, rev), b = batch_means(rev);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.stderr_, b.stderr_);
  EXPECT_EQ(a.batches, 3);
}

// Revolutions that differ more than their quarters suggest: 9, 11, 9, 11 | 10.5, 11.5, 10.5, 11.5 makes
// revolutions 10 and 11 (standard error 0.5) from quarters of standard error sqrt(7 / 7 / 8) = 0.354 whose lag-1
// correlation is negative (not taken to shrink it): the revolutions' 0.5 is kept, from their 2 batches, and the
// mean is the revolutions'. One revolution's quarters stand alone.
TEST(WindowEstimate, KeepsTheRevolutionsErrorWhenItIsTheLarger) {
  const std::vector<double> sub = {9, 11, 9, 11, 10.5, 11.5, 10.5, 11.5};
  const std::vector<double> rev = {10, 11};
  const Estimate e = window_estimate(rev, sub);
  EXPECT_EQ(e.mean, 10.5);
  EXPECT_NEAR(batch_means(sub).stderr_, std::sqrt(1.0 / 8), 1e-12);
  EXPECT_DOUBLE_EQ(e.stderr_, 0.5);
  EXPECT_EQ(e.batches, 2);
  const Estimate one = window_estimate(std::vector<double>{10}, std::vector<double>{9, 11, 9, 11});
  EXPECT_NEAR(one.stderr_, batch_means(std::vector<double>{9, 11, 9, 11}).stderr_, 1e-12);
  EXPECT_EQ(one.batches, 4);
}

// Finer batches that drift within equal revolutions (positively correlated): 1, 2, 3, 4, 4, 3, 2, 1 gives two
// revolutions of 2.5 (standard error 0) and quarters of standard error 0.4226 with lag-1 autocorrelation
// r = 4.75 / 10 = 0.475, inflated by sqrt((1 + r) / (1 - r)) = 1.676 to 0.7083.
TEST(WindowEstimate, InflatesPositivelyCorrelatedFinerBatches) {
  const std::vector<double> sub = {1, 2, 3, 4, 4, 3, 2, 1};
  const std::vector<double> rev = {2.5, 2.5};
  const Estimate e = window_estimate(rev, sub);
  EXPECT_NEAR(e.stderr_, batch_means(sub).stderr_ * std::sqrt(1.475 / 0.525), 1e-12);
  EXPECT_NEAR(e.stderr_, 0.7083, 1e-4);
  EXPECT_EQ(e.batches, 8);
}

// t(0.8413, dof): 1.8373 for one degree of freedom (the Cauchy quantile tan(pi (0.8413 - 0.5))), falling to 1.
TEST(WindowEstimate, StudentFactorAtOneStandardError) {
  EXPECT_NEAR(student_t_one_sigma(1), std::tan(M_PI * (0.5 * (1 + std::erf(1 / std::sqrt(2.0))) - 0.5)), 1e-4);
  EXPECT_NEAR(student_t_one_sigma(3), 1.1969, 1e-4);
  EXPECT_NEAR(student_t_one_sigma(31), 1.0164, 2e-4);
  EXPECT_GT(student_t_one_sigma(30), student_t_one_sigma(31));
  EXPECT_TRUE(std::isinf(student_t_one_sigma(0)));
}

}  // namespace
}  // namespace liftopt::dem
