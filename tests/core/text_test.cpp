#include "core/text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <vector>

namespace core = liftopt::core;

namespace {

std::string streamed(double x, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << x;
  return os.str();
}

}  // namespace

// format_general replaces the streams the CSV, VTK and message writers set to a precision: it must write the
// same bytes, including the special values and the switch to scientific notation.
TEST(FormatGeneral, WritesWhatAStreamWithThatPrecisionWrites) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<double> values = {0.0, -0.0, 1.0, -2.5, 0.1 + 0.2, 1.0 / 3, 123456789.0, 1e-5, 0.0001234, 1.5e6,
                                      6.02214076e23, -1.6e-19, 1e-300, 5e-324, 1.7976931348623157e308, nan, -nan, inf, -inf};
  for (int digits : {2, 3, 4, 6, 9, 17})
    for (double x : values) EXPECT_EQ(core::format_general(x, digits), streamed(x, digits)) << x << " with " << digits;
}

// The data-file writers keep 9 digits: every float (the particle frames' Float32 arrays) reads back exactly.
TEST(FormatFull, ReadsBackEveryFloatExactly) {
  for (float f : {0.1f, 1.0f / 3, 3.14159274f, 1e-7f, 6.5e5f, -2.718281828f, std::numeric_limits<float>::min(),
                  std::numeric_limits<float>::max(), std::nextafter(1.0f, 2.0f)})
    EXPECT_EQ(static_cast<float>(std::strtod(core::format_full(f).c_str(), nullptr)), f) << core::format_full(f);
  EXPECT_EQ(core::format_full(0.000141775684), "0.000141775684");
  EXPECT_EQ(core::format_full(1.04767542123), "1.04767542");
}

// --set literals keep 17 digits: a double goes through a design's overrides unchanged.
TEST(NumberLiteral, RoundTripsADouble) {
  for (double x : {0.1, 1.0 / 3, 0.004357812774578618, 12.123089358776209, 1e-300})
    EXPECT_EQ(std::strtod(core::number_literal(x).c_str(), nullptr), x);
}

// The report formatter: 4 significant digits, scientific below 1e-3 and from 1e6, "n/a" for NaN.
TEST(FormatNumber, SwitchesToScientificOutsideReadableRange) {
  EXPECT_EQ(core::format_number(0.6362), "0.6362");
  EXPECT_EQ(core::format_number(1.318e-4), "1.318e-04");
  EXPECT_EQ(core::format_number(2.5e6, 3), "2.50e+06");
  EXPECT_EQ(core::format_number(std::nan("")), "n/a");
  EXPECT_EQ(core::format_estimate(1.048, std::nan("")), "1.048");
  EXPECT_EQ(core::format_estimate(1.048, 0.0312), "1.048 ± 0.031");
}

// A wall time keeps its unit and reads in seconds under a minute, in minutes from one on.
TEST(FormatDuration, SecondsUnderAMinuteMinutesFromOneOn) {
  EXPECT_EQ(core::format_duration(0.00876), "0.00876 s");
  EXPECT_EQ(core::format_duration(0), "0 s");
  EXPECT_EQ(core::format_duration(59.9), "59.9 s");
  EXPECT_EQ(core::format_duration(60), "1 min");
  EXPECT_EQ(core::format_duration(211.2), "3.52 min");
}

// One of a thing is singular, every other count (0 included) plural: "1 run", "0 runs", "2 runs".
TEST(Counted, SingularForExactlyOneOnly) {
  EXPECT_EQ(core::counted(1, "run", "runs"), "1 run");
  EXPECT_EQ(core::counted(0, "run", "runs"), "0 runs");
  EXPECT_EQ(core::counted(2, "space-filling design", "space-filling designs"), "2 space-filling designs");
  EXPECT_EQ(core::counted(-1, "run", "runs"), "-1 runs");
}
