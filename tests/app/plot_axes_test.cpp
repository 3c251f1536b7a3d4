// The axes of liftopt's plots: tick values a reader can use, and a mapping that puts the data inside the frame.
#include "app/plot_axes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace app = liftopt::app;

namespace {

/// The mantissa of a tick step: 1, 2 or 5 for a nice step.
double mantissa(double step) { return step / std::pow(10, std::floor(std::log10(step) + 1e-9)); }

}  // namespace

// Over ranges of every size and sign, the ticks are evenly spaced by 1, 2 or 5 x 10^k, lie inside the range
// (to rounding), number two to seven, and zero is exactly 0 when the range holds it.
TEST(NiceTicks, AreOneTwoOrFiveStepsInsideTheRange) {
  const std::vector<std::pair<double, double>> ranges = {{0, 1},      {-0.06, 1.06}, {0.63, 1.03}, {-3.7, 12.2}, {1e-6, 3e-6},
                                                         {1e4, 9e5},  {-250, -20},   {-1, 1},      {0.9999, 1.0001},
                                                         {0, 0.0912}, {6.02e23, 6.03e23}};
  for (const auto& [lo, hi] : ranges) {
    SCOPED_TRACE(std::to_string(lo) + " .. " + std::to_string(hi));
    const std::vector<double> t = app::nice_ticks(lo, hi);
    ASSERT_GE(t.size(), 2u);
    EXPECT_LE(t.size(), 7u);
    const double step = t[1] - t[0];
    const double m = mantissa(step);
    EXPECT_TRUE(std::abs(m - 1) < 1e-6 || std::abs(m - 2) < 1e-6 || std::abs(m - 5) < 1e-6) << "step " << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_GE(t[i], lo - 1e-9 * (hi - lo));
      EXPECT_LE(t[i], hi + 1e-9 * (hi - lo));
      if (i > 0) {
        EXPECT_NEAR(t[i] - t[i - 1], step, 1e-6 * step);
      }
      if (std::abs(t[i]) < 1e-6 * step) {
        EXPECT_EQ(t[i], 0.0);  // not 5.55e-17, which would print as such
      }
    }
  }
}

// Hand-worked cases: the step is span / 4 rounded to 1, 2 or 5 x 10^k. [0, 1]: 0.25 rounds to 0.2, six ticks;
// [-3.7, 12.2]: 3.975 rounds to 5, ticks 0, 5, 10; [0.63, 1.03]: 0.1 is a step itself.
TEST(NiceTicks, MatchWorkedExamples) {
  const std::vector<double> a = app::nice_ticks(0, 1);
  ASSERT_EQ(a.size(), 6u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], 0.2 * i, 1e-12);
  EXPECT_EQ(app::nice_ticks(-3.7, 12.2), (std::vector<double>{0, 5, 10}));
  const std::vector<double> c = app::nice_ticks(0.63, 1.03);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_NEAR(c.front(), 0.7, 1e-12);
  EXPECT_NEAR(c.back(), 1.0, 1e-12);
}

// An empty or undefined range gives the one value rather than looping or dividing by zero.
TEST(NiceTicks, EmptyRangeGivesOneTick) {
  EXPECT_EQ(app::nice_ticks(2, 2), std::vector<double>{2});
  EXPECT_EQ(app::nice_ticks(3, 1), std::vector<double>{3});
  EXPECT_EQ(app::nice_ticks(0, NAN).size(), 1u);
  EXPECT_EQ(app::nice_ticks(0, INFINITY).size(), 1u);
}

// A log axis ticks whole decades, every second one beyond 8 decades, and writes them as a reader would.
TEST(DecadeTicks, WholeDecadesWrittenOut) {
  EXPECT_EQ(app::decade_ticks(-3.2, 1.1), (std::vector<double>{-3, -2, -1, 0, 1}));
  EXPECT_EQ(app::decade_ticks(-12, 0), (std::vector<double>{-12, -10, -8, -6, -4, -2, 0}));
  EXPECT_EQ(app::decade_ticks(2, 2), (std::vector<double>{2}));
  EXPECT_TRUE(app::decade_ticks(0, NAN).empty());
  EXPECT_EQ(app::decade_text(-3), "0.001");
  EXPECT_EQ(app::decade_text(-1), "0.1");
  EXPECT_EQ(app::decade_text(0), "1");
  EXPECT_EQ(app::decade_text(3), "1000");
  EXPECT_EQ(app::decade_text(4), "1e4");
  EXPECT_EQ(app::decade_text(-7), "1e-7");
}

// Tick labels carry 3 significant digits, so a tick at 0.6000000000000001 reads 0.6.
TEST(TickText, ThreeSignificantDigits) {
  EXPECT_EQ(app::tick_text(0.6000000000000001), "0.6");
  EXPECT_EQ(app::tick_text(1500), "1.5e+03");
  EXPECT_EQ(app::tick_text(0), "0");
}

// Data ranges get 6 % either side; a constant series still gets an axis of non-zero height around its value.
TEST(PaddedRange, PadsAndNeverCollapses) {
  const app::AxisRange r = app::padded_range(1, 2);
  EXPECT_DOUBLE_EQ(r.lo, 0.94);
  EXPECT_DOUBLE_EQ(r.hi, 2.06);
  const app::AxisRange c = app::padded_range(4, 4);
  EXPECT_LT(c.lo, 4);
  EXPECT_GT(c.hi, 4);
  EXPECT_GE(app::nice_ticks(c.lo, c.hi).size(), 2u);
  const app::AxisRange z = app::padded_range(0, 0);
  EXPECT_LT(z.lo, 0);
  EXPECT_GT(z.hi, 0);
}

// The colour bar's top: the fastest speed rounded up to 1, 2, 2.5 or 5 x 10^k.
TEST(NiceCeil, RoundsUpToAOneTwoFiveStep) {
  EXPECT_DOUBLE_EQ(app::nice_ceil(1.7), 2);
  EXPECT_DOUBLE_EQ(app::nice_ceil(2.2), 2.5);
  EXPECT_DOUBLE_EQ(app::nice_ceil(0.031), 0.05);
  EXPECT_DOUBLE_EQ(app::nice_ceil(7), 10);
  EXPECT_DOUBLE_EQ(app::nice_ceil(3), 5);
  EXPECT_DOUBLE_EQ(app::nice_ceil(0), 1);
}

// The mapping puts the range's ends on the frame's edges (y up), on a log axis by the value's exponent.
TEST(Axes, MapTheRangeOntoTheFrame) {
  const app::Axes lin{100, 50, 400, 300, -1, 3, 10, 20};
  EXPECT_DOUBLE_EQ(lin.X(-1), 100);
  EXPECT_DOUBLE_EQ(lin.X(3), 500);
  EXPECT_DOUBLE_EQ(lin.X(1), 300);
  EXPECT_DOUBLE_EQ(lin.Y(10), 350);  // the bottom edge
  EXPECT_DOUBLE_EQ(lin.Y(20), 50);
  const app::Axes log{0, 0, 600, 200, -6, 0, 0, 2, true, true};
  EXPECT_NEAR(log.X(1e-6), 0, 1e-9);
  EXPECT_NEAR(log.X(1e-3), 300, 1e-9);
  EXPECT_NEAR(log.Y(10), 100, 1e-9);
  EXPECT_EQ(log.x_ticks(), (std::vector<double>{-6, -5, -4, -3, -2, -1, 0}));
  EXPECT_EQ(lin.y_ticks(), app::nice_ticks(10, 20));
}
