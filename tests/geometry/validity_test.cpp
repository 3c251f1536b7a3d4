#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "geometry/properties.hpp"
#include "geometry/validity.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;

MillGeometry good_mill() {
  MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.1;
  m.lifter_rows[0].count = 12;
  m.lifter_rows[0].profile = Rectangular{0.012, 0.01};
  m.lifter_rows[0].density_kg_m3 = 7800;
  return m;
}

// The finding with this rule, or fail.
Finding find(const Verdict& v, std::string_view rule) {
  for (const auto& f : v.findings)
    if (f.rule == rule) return f;
  ADD_FAILURE() << "no finding '" << rule << "'";
  return {};
}

bool contains(const std::string& s, std::string_view part) { return s.find(part) != std::string::npos; }

TEST(Validity, GoodMillHasNoFindings) {
  ValidityLimits lim;
  lim.max_ball_diameter_m = 0.02;
  const Verdict v = check_validity(good_mill(), lim);
  EXPECT_TRUE(v.valid());
  EXPECT_TRUE(v.findings.empty()) << v.findings.front().rule << ": " << v.findings.front().message;
  MillGeometry helical = good_mill();
  helical.lifter_rows[0].helical_pitch_m = 2.0;
  helical.lifter_rows[0].profile = Semicircle{0.01};
  EXPECT_TRUE(check_validity(helical, lim).findings.empty());
  EXPECT_TRUE(check_validity(MillGeometry{0.25, 0.1, false, {}}).valid());  // plain shell
}

TEST(Validity, MillDimension) {
  MillGeometry m = good_mill();
  m.diameter_m = -1;
  const Finding f = find(check_validity(m), "mill_dimension");
  EXPECT_EQ(f.severity, Severity::error);
  EXPECT_EQ(f.message, "diameter_m = -1 is out of range (allowed: a finite length > 0 m)");
  m = good_mill();
  m.length_m = 0;
  EXPECT_TRUE(contains(find(check_validity(m), "mill_dimension").message, "length_m = 0"));
}

TEST(Validity, CountOutOfRange) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].count = -2;
  const Finding f = find(check_validity(m), "count_out_of_range");
  EXPECT_EQ(f.message, "lifters.count = -2 is out of range (allowed: 0 to 200)");
  m.lifter_rows[0].count = 500;
  EXPECT_TRUE(contains(find(check_validity(m), "count_out_of_range").message, "500"));
}

TEST(Validity, DegenerateDimensionOnePerProblem) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].profile = Trapezoidal{-0.01, 0.02, 0.03};
  const Verdict v = check_validity(m);
  int n = 0;
  for (const auto& f : v.findings) n += f.rule == "degenerate_dimension";
  EXPECT_EQ(n, 2);  // negative height, and top wider than the base
  EXPECT_TRUE(contains(v.findings[0].message, "lifters.trapezoidal.height_m = -0.01"));
  EXPECT_FALSE(v.valid());
}

TEST(Validity, DensityAngleAndPitch) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].density_kg_m3 = -5;
  EXPECT_TRUE(contains(find(check_validity(m), "density_negative").message, "density_kg_m3 = -5"));
  m = good_mill();
  m.lifter_rows[0].first_lifter_angle_rad = std::nan("");
  EXPECT_TRUE(contains(find(check_validity(m), "first_angle_invalid").message, "nan"));
  m = good_mill();
  m.lifter_rows[0].helical_pitch_m = 0;
  EXPECT_TRUE(contains(find(check_validity(m), "helical_pitch_invalid").message, "helical_pitch_m = 0"));
  m.lifter_rows[0].helical_pitch_m = std::nan("");
  EXPECT_TRUE(check_validity(m).has("helical_pitch_invalid"));
}

// (2 pi / 0.1)^2 * 0.125 * 0.02 = 9.9 >= 1: the Newton search of the wall query is no longer guaranteed
// unimodal; pitch must exceed 2 pi sqrt(R d) = 0.314 m.
TEST(Validity, HelicalPitchTooShortIsAWarning) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].helical_pitch_m = 0.1;
  ValidityLimits lim;
  lim.max_ball_diameter_m = 0.02;
  const Verdict v = check_validity(m, lim);
  const Finding f = find(v, "helical_pitch_too_short");
  EXPECT_EQ(f.severity, Severity::warning);
  EXPECT_TRUE(contains(f.message, "0.314"));
  EXPECT_TRUE(v.valid());
}

// A 25.5 mm periodic slice of a 2 m pitch holds 0.01275 turns: the bars jump by 4.59 deg at the seam.
TEST(Validity, HelicalPeriodicMismatchIsAWarning) {
  MillGeometry m = good_mill();
  m.periodic_axial = true;
  m.length_m = 0.0255;
  m.lifter_rows[0].helical_pitch_m = 2.0;
  const Finding f = find(check_validity(m), "helical_periodic_mismatch");
  EXPECT_EQ(f.severity, Severity::warning);
  EXPECT_TRUE(contains(f.message, "4.59 deg"));
  m.lifter_rows[0].helical_pitch_m = 0.0255 / 2;  // two whole turns
  EXPECT_FALSE(check_validity(m).has("helical_periodic_mismatch"));
}

// 0.25 of R = 0.125 m allows 31.25 mm; 40 mm is too tall.
TEST(Validity, LifterTooTall) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].profile = Rectangular{0.04, 0.01};
  const Finding f = find(check_validity(m), "lifter_too_tall");
  EXPECT_EQ(f.severity, Severity::error);
  EXPECT_TRUE(contains(f.message, "lifter height 0.04 m"));
  EXPECT_TRUE(contains(f.message, "<= 0.03125 m"));
  ValidityLimits lim;
  lim.max_height_fraction = 0.5;
  EXPECT_FALSE(check_validity(m, lim).has("lifter_too_tall"));
}

// A wide, flat ladder (4 steps of 50 mm, tops 3/6/9/12 mm): the shell, R - sqrt(R^2 - u^2), climbs past the
// 9 mm step at u = 46.6 mm, before its riser at u = 50 mm, so the top step shows as a second piece.
TEST(Validity, LifterExposedInPieces) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].count = 3;
  m.lifter_rows[0].profile = Ladder{0.012, 0.2, 4};
  const Finding f = find(check_validity(m), "lifter_exposed_in_pieces");
  EXPECT_TRUE(contains(f.message, "in 2 separate pieces"));
}

// 24 lifters 40 mm wide on a 785 mm circumference: 24 * 40 = 960 mm > 785 mm, so neighbours overlap. With 12
// they leave 25 mm of bare shell and are fine.
TEST(Validity, LiftersOverlap) {
  MillGeometry m = good_mill();
  m.lifter_rows[0].count = 24;
  m.lifter_rows[0].profile = Rectangular{0.012, 0.04};
  const Finding f = find(check_validity(m), "lifters_overlap");
  EXPECT_EQ(f.severity, Severity::error);
  EXPECT_TRUE(contains(f.message, "24 rectangular lifters of width 0.04 m"));
  m.lifter_rows[0].count = 12;
  EXPECT_FALSE(check_validity(m).has("lifters_overlap"));
  // 24 triangles 34 mm wide: their bases, on tangent lines, cross under the shell (neighbouring tangents meet
  // 16.5 mm from each centre line), but the faces leave the shell 0.13 rad apart, inside the 0.2618 rad spacing:
  // the bars stand 0.4 mm apart on the shell and only their buried slivers overlap, which is allowed.
  m.lifter_rows[0].count = 24;
  m.lifter_rows[0].profile = Triangular{0.02, 0.034};
  EXPECT_FALSE(check_validity(m).has("lifters_overlap"));
  EXPECT_NEAR(mill_properties(m).gap_at_shell_m, 0.0004, 0.0001);
  m.lifter_rows[0].profile = Triangular{0.02, 0.036};  // 2 mm wider: the faces now cross above the shell
  EXPECT_TRUE(check_validity(m).has("lifters_overlap"));
  EXPECT_LT(mill_properties(m).gap_at_shell_m, 0);
  // Semicircles are checked through a circumscribed polygon. The shell is 785.4 mm round: 40 half discs 19.8 mm
  // wide get 19.6 mm each and overlap...
  m.lifter_rows[0].count = 40;
  m.lifter_rows[0].profile = Semicircle{0.0099};
  EXPECT_TRUE(check_validity(m).has("lifters_overlap"));
  // ...30 get 26.2 mm each and do not.
  m.lifter_rows[0].count = 30;
  EXPECT_FALSE(check_validity(m).has("lifters_overlap"));
}

TEST(Validity, BallRules) {
  MillGeometry m = good_mill();
  ValidityLimits lim;
  lim.max_ball_diameter_m = -0.01;
  EXPECT_TRUE(check_validity(m, lim).has("ball_diameter_invalid"));
  // 12 lifters 10 mm wide leave 2 R sin((2 pi / 12 - 0.08) / 2) = 55.3 mm of shell between them.
  lim.max_ball_diameter_m = 0.06;
  const Finding f = find(check_validity(m, lim), "gap_smaller_than_ball");
  EXPECT_EQ(f.severity, Severity::warning);
  EXPECT_TRUE(contains(f.message, "less than the ball diameter 0.06 m"));
  lim.max_ball_diameter_m = 0.05;
  EXPECT_FALSE(check_validity(m, lim).has("gap_smaller_than_ball"));
  lim.max_ball_diameter_m = 0.23;
  EXPECT_TRUE(check_validity(m, lim).has("ball_too_large"));
}

TEST(Validity, LimitsInvalid) {
  ValidityLimits lim;
  lim.max_height_fraction = 0;
  EXPECT_TRUE(contains(find(check_validity(good_mill(), lim), "limits_invalid").message, "max_height_fraction = 0"));
}

}  // namespace
