#include <gtest/gtest.h>

#include <cmath>

#include "optimizer/local_minimise.hpp"

namespace opt = liftopt::optimizer;

// A shifted quadratic bowl with its minimum (0.3, -0.2) inside the box: found to 1e-3 with a modest budget.
TEST(MinimiseBounded, FindsAnInteriorMinimum) {
  int calls = 0;
  const auto f = [&](const std::vector<double>& x) {
    ++calls;
    return (x[0] - 0.3) * (x[0] - 0.3) + 4 * (x[1] + 0.2) * (x[1] + 0.2) + 1.0;
  };
  const opt::LocalMinimum m = opt::minimise_bounded(f, {-1, -1}, {1, 1}, {0.9, 0.9}, 80);
  EXPECT_NEAR(m.x[0], 0.3, 1e-3);
  EXPECT_NEAR(m.x[1], -0.2, 1e-3);
  EXPECT_NEAR(m.value, 1.0, 1e-5);
  EXPECT_LE(m.evaluations, 80);
  EXPECT_EQ(m.evaluations, calls);
}

// In one dimension (COBYLA), a minimum outside the box ends on the bound.
TEST(MinimiseBounded, StopsOnTheBoundInOneDimension) {
  const auto f = [](const std::vector<double>& x) { return (x[0] - 5.0) * (x[0] - 5.0); };
  const opt::LocalMinimum m = opt::minimise_bounded(f, {0.0}, {2.0}, {0.5}, 40);
  EXPECT_NEAR(m.x[0], 2.0, 1e-6);
  EXPECT_NEAR(m.value, 9.0, 1e-5);
}

TEST(MinimiseBounded, PassesOnTheFunctionsError) {
  const auto f = [](const std::vector<double>&) -> double { throw std::runtime_error("DEM run failed"); };
  EXPECT_THROW(opt::minimise_bounded(f, {0.0}, {1.0}, {0.5}, 10), std::runtime_error);
}
