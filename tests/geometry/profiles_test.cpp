#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "geometry/exposed.hpp"
#include "geometry/properties.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;

std::vector<LifterProfile> sample_profiles() {
  return {Rectangular{0.012, 0.004},        Trapezoidal{0.012, 0.02, 0.008}, Triangular{0.012, 0.02},
          Ladder{0.012, 0.02, 3},           Semicircle{0.01},               TiltedRoof{0.006, 0.006, 0.02},
          Trapezoidal{0.01, 0.02, 0.0},     Ladder{0.01, 0.02, 1},          TiltedRoof{0.0, 0.008, 0.02}};
}

// Height of the profile's top above the base line at u (all six profiles are graphs over their base).
double top_of(const LifterProfile& p, double u) {
  struct V {
    double u;
    double operator()(const Rectangular& x) const { return std::abs(u) <= x.width_m / 2 ? x.height_m : 0; }
    double operator()(const Trapezoidal& x) const {
      const double a = x.width_m / 2, b = x.top_width_m / 2, au = std::abs(u);
      if (au > a) return 0;
      return au <= b ? x.height_m : x.height_m * (a - au) / (a - b);
    }
    double operator()(const Triangular& x) const {
      const double a = x.width_m / 2;
      return std::abs(u) > a ? 0 : x.height_m * (1 - std::abs(u) / a);
    }
    double operator()(const Ladder& x) const {
      if (std::abs(u) > x.width_m / 2) return 0;
      const int k = std::min(x.step_count, 1 + static_cast<int>((u + x.width_m / 2) / (x.width_m / x.step_count)));
      return k * x.height_m / x.step_count;
    }
    double operator()(const Semicircle& x) const {
      return std::abs(u) > x.radius_m ? 0 : std::sqrt(x.radius_m * x.radius_m - u * u);
    }
    double operator()(const TiltedRoof& x) const {
      const double a = x.width_m / 2;
      return std::abs(u) > a ? 0 : x.base_height_m + x.tilted_height_m * (1 - std::abs(u) / a);
    }
    // A drawn section need not be a graph over its base: polyline_test.cpp has its own references.
    double operator()(const Polyline&) const { return std::nan(""); }
  };
  return std::visit(V{u}, p);
}

// Midpoint rule over u of max(0, top(u) - shell(u)) with shell(u) = R - sqrt(R^2 - u^2); 400k cells resolve the
// kinks (step risers, roof ridge) to ~1e-9 relative.
double exposed_area_by_integration(const LifterProfile& p, double R) {
  const double a = profile_width_m(p) / 2;
  const int n = 400000;
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double u = -a + (i + 0.5) * 2 * a / n;
    s += std::max(0.0, top_of(p, u) - (R - std::sqrt(R * R - u * u)));
  }
  return s * 2 * a / n;
}

TEST(Profiles, NamesAreStableAndInVariantOrder) {
  const auto names = profile_names();
  ASSERT_EQ(names.size(), 7u);
  EXPECT_EQ(names[0], "rectangular");
  EXPECT_EQ(names[3], "ladder");
  EXPECT_EQ(names[5], "tilted_roof");
  EXPECT_EQ(names[6], "polyline");
  EXPECT_EQ(profile_name(Semicircle{0.01}), "semicircle");
}

TEST(Profiles, HeightAndWidth) {
  EXPECT_DOUBLE_EQ(profile_height_m(Semicircle{0.01}), 0.01);
  EXPECT_DOUBLE_EQ(profile_width_m(Semicircle{0.01}), 0.02);
  EXPECT_DOUBLE_EQ(profile_height_m(TiltedRoof{0.004, 0.005, 0.02}), 0.009);
  EXPECT_DOUBLE_EQ(profile_width_m(Ladder{0.01, 0.03, 4}), 0.03);
}

// Closed forms: rectangle w h; trapezoid (w + t) h / 2; triangle w h / 2; ladder w h (n + 1) / (2 n); half disc
// pi r^2 / 2; roof w hb + w ht / 2. The outline's own Green-theorem area must agree to rounding.
TEST(Profiles, AreaMatchesClosedFormAndOutline) {
  EXPECT_NEAR(profile_area_m2(Rectangular{0.012, 0.004}), 0.012 * 0.004, 1e-18);
  EXPECT_NEAR(profile_area_m2(Trapezoidal{0.012, 0.02, 0.008}), 0.5 * 0.028 * 0.012, 1e-18);
  EXPECT_NEAR(profile_area_m2(Triangular{0.012, 0.02}), 0.5 * 0.02 * 0.012, 1e-18);
  EXPECT_NEAR(profile_area_m2(Ladder{0.012, 0.02, 3}), 0.02 * 0.012 * 4 / 6.0, 1e-18);
  EXPECT_NEAR(profile_area_m2(Semicircle{0.01}), 0.5 * core::pi * 1e-4, 1e-18);
  EXPECT_NEAR(profile_area_m2(TiltedRoof{0.006, 0.006, 0.02}), 0.02 * 0.006 + 0.5 * 0.02 * 0.006, 1e-18);
  for (const auto& p : sample_profiles())
    EXPECT_NEAR(outline_area_m2(profile_outline(p)), profile_area_m2(p), 1e-15) << profile_name(p);
}

TEST(Profiles, OutlinesAreCcwWithBaseOnTheTangentLine) {
  for (const auto& p : sample_profiles()) {
    const Outline o = profile_outline(p);
    ASSERT_GE(o.edges.size(), 2u);
    const double a = profile_width_m(p) / 2;
    EXPECT_EQ(o.edges[0].start, core::Vec2(-a, 0)) << profile_name(p);
    EXPECT_EQ(o.edges[1].start, core::Vec2(a, 0)) << profile_name(p);
    EXPECT_FALSE(o.edges[0].arc_center.has_value());
    EXPECT_GT(outline_area_m2(o), 0) << profile_name(p);
  }
  const Outline s = profile_outline(Semicircle{0.01});
  ASSERT_EQ(s.edges.size(), 2u);
  ASSERT_TRUE(s.edges[1].arc_center.has_value());
  EXPECT_EQ(*s.edges[1].arc_center, core::Vec2(0, 0));
}

// Exposed = inside the shell circle (radius R, centre (0, R) locally). Rectangle by hand: the buried sliver under
// a base of half width a is 2 a R - a sqrt(R^2 - a^2) - R^2 asin(a / R).
TEST(Profiles, ExposedAreaOfRectangleByHand) {
  const double R = 0.125, w = 0.004, h = 0.012, a = w / 2;
  const double buried = 2 * a * R - a * std::sqrt(R * R - a * a) - R * R * std::asin(a / R);
  const double got = outline_disc_intersection_area_m2(profile_outline(Rectangular{h, w}), {0, R}, R);
  EXPECT_NEAR(got, w * h - buried, 1e-16);
}

TEST(Profiles, ExposedAreaOfEveryProfileMatchesIntegration) {
  for (double R : {0.125, 0.04}) {
    for (const auto& p : sample_profiles()) {
      const double got = outline_disc_intersection_area_m2(profile_outline(p), {0, R}, R);
      EXPECT_NEAR(got, exposed_area_by_integration(p, R), 1e-9 * profile_area_m2(p)) << profile_name(p) << " R " << R;
    }
  }
}

// Every sensible lifter stands above the shell as one chain that starts and ends on the shell circle (the base
// line only touches the circle, so it contributes nothing).
TEST(Profiles, ExposedBoundaryIsOneChainFromShellToShell) {
  const double R = 0.125;
  for (const auto& p : sample_profiles()) {
    const ExposedBoundary ex = exposed_boundary(profile_outline(p), R);
    EXPECT_EQ(ex.chain_count, 1) << profile_name(p);
    ASSERT_FALSE(ex.pieces.empty());
    EXPECT_NEAR((ex.pieces.front().start - core::Vec2(0, R)).norm(), R, 1e-15) << profile_name(p);
    EXPECT_NEAR((ex.pieces.back().end - core::Vec2(0, R)).norm(), R, 1e-15) << profile_name(p);
    EXPECT_GT(ex.pieces.front().start.x(), 0) << profile_name(p);  // leading (+u) side first
    EXPECT_LT(ex.pieces.back().end.x(), 0) << profile_name(p);
    for (const auto& pc : ex.pieces) EXPECT_NE(pc.edge, 0) << profile_name(p);  // the base is buried
  }
}

// 12 rectangular lifters 12 x 4 mm in a 250 mm mill of length 0.1 m, steel 7800 kg/m^3:
// exposed area A per lifter from the hand formula; ratio 12 A / (pi R^2); mass 7800 A 0.1 per lifter.
TEST(Properties, AreaRatioAndMassByHand) {
  MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.1;
  m.lifter_rows[0].count = 12;
  m.lifter_rows[0].profile = Rectangular{0.012, 0.004};
  m.lifter_rows[0].density_kg_m3 = 7800;
  const double R = 0.125, a = 0.002;
  const double A = 0.012 * 0.004 - (2 * a * R - a * std::sqrt(R * R - a * a) - R * R * std::asin(a / R));
  const MillProperties p = mill_properties(m);
  EXPECT_NEAR(p.exposed_area_m2, A, 1e-16);
  EXPECT_NEAR(p.lifter_area_ratio, 12 * A / (core::pi * R * R), 1e-14);
  EXPECT_NEAR(p.mass_per_lifter_kg, 7800 * A * 0.1, 1e-12);
  EXPECT_NEAR(p.total_lifter_mass_kg, 12 * 7800 * A * 0.1, 1e-11);
  EXPECT_NEAR(p.mass_per_length_kg_m, 12 * 7800 * A, 1e-11);
  EXPECT_NEAR(p.open_volume_m3, (core::pi * R * R - 12 * A) * 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(p.leading_face_angle_rad, 0);
  // Exposed faces: the top (w) and the two sides from where they leave the shell, v = R - sqrt(R^2 - a^2), to h.
  EXPECT_NEAR(p.exposed_perimeter_m, 0.004 + 2 * (0.012 - (R - std::sqrt(R * R - a * a))), 1e-15);
  // The faces u = +-a meet the shell at angle asin(a / R) from the centre line.
  EXPECT_NEAR(p.footprint_angle_rad, 2 * std::asin(a / R), 1e-14);
  EXPECT_NEAR(p.gap_at_shell_m, R * (2 * core::pi / 12 - 2 * std::asin(a / R)), 1e-14);
  // Helical bars: every slice is the same section rotated, so area and mass do not change.
  m.lifter_rows[0].helical_pitch_m = 0.7;
  EXPECT_NEAR(mill_properties(m).total_lifter_mass_kg, p.total_lifter_mass_kg, 1e-15);
}

TEST(Properties, FaceAngles) {
  MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.1;
  m.lifter_rows[0].count = 8;
  m.lifter_rows[0].profile = Trapezoidal{0.01, 0.02, 0.01};  // faces lean in by atan(0.005 / 0.01)
  EXPECT_NEAR(mill_properties(m).leading_face_angle_rad, std::atan(0.5), 1e-15);
  EXPECT_NEAR(mill_properties(m).trailing_face_angle_rad, std::atan(0.5), 1e-15);
  m.lifter_rows[0].profile = Ladder{0.01, 0.03, 3};  // vertical leading face; trailing chord over 2/3 of the width
  EXPECT_DOUBLE_EQ(mill_properties(m).leading_face_angle_rad, 0);
  EXPECT_NEAR(mill_properties(m).trailing_face_angle_rad, std::atan(0.02 / 0.01), 1e-15);
}

TEST(ProfileProblems, EachNamesFieldValueAndAllowedRange) {
  auto one = [](const LifterProfile& p) {
    const auto v = profile_problems(p);
    EXPECT_EQ(v.size(), 1u) << profile_name(p);
    return v.empty() ? std::string() : v[0];
  };
  EXPECT_EQ(one(Rectangular{-0.01, 0.01}),
            "rectangular.height_m = -0.01 is out of range (allowed: a finite length > 0 m)");
  EXPECT_NE(one(Rectangular{0.01, 0}).find("rectangular.width_m = 0"), std::string::npos);
  EXPECT_NE(one(Triangular{0.01, std::nan("")}).find("triangular.width_m = nan"), std::string::npos);
  EXPECT_EQ(one(Trapezoidal{0.01, 0.02, 0.03}),
            "trapezoidal.top_width_m = 0.03 is out of range (allowed: 0 <= top_width_m <= width_m = 0.02)");
  EXPECT_NE(one(Trapezoidal{0.01, 0.02, -0.001}).find("top_width_m = -0.001"), std::string::npos);
  EXPECT_EQ(one(Ladder{0.01, 0.02, 0}), "ladder.step_count = 0 is out of range (allowed: an integer from 1 to 100)");
  EXPECT_NE(one(Semicircle{0}).find("semicircle.radius_m = 0"), std::string::npos);
  EXPECT_NE(one(TiltedRoof{-0.001, 0.004, 0.02}).find("tilted_roof.base_height_m = -0.001"), std::string::npos);
  EXPECT_NE(one(TiltedRoof{0.004, -0.002, 0.02}).find("tilted_roof.tilted_height_m = -0.002"), std::string::npos);
  EXPECT_NE(one(TiltedRoof{0, 0, 0.02}).find("base_height_m + tilted_height_m = 0"), std::string::npos);
  for (const auto& p : sample_profiles()) EXPECT_TRUE(profile_problems(p).empty()) << profile_name(p);
}

}  // namespace
