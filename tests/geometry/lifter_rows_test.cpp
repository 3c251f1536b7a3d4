// Several lifter rows in one mill (a hi-lo liner): validity of each row and of the rows against each other, the
// properties summed over rows, the wall query against a brute-force reference, and the mesh.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/units.hpp"
#include "geometry/mesh.hpp"
#include "geometry/properties.hpp"
#include "geometry/validity.hpp"
#include "geometry/wall_query.hpp"
#include "reference.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;
using core::Vec3;

constexpr double R = 0.125, w = 0.015;

LifterLayout row(const std::string& name, int count, const LifterProfile& p, double first_deg) {
  LifterLayout l;
  l.name = name;
  l.count = count;
  l.profile = p;
  l.first_lifter_angle_rad = core::deg_to_rad(first_deg);
  l.density_kg_m3 = 1200;
  return l;
}

// The hi-lo lab mill of configs/hilo_lab_mill.toml: 6 high (10 mm) and 6 low (5 mm) rectangular bars, 15 mm
// wide, the low row offset by half the 60 deg spacing.
MillGeometry hilo(double low_first_deg = 30) {
  MillGeometry m;
  m.diameter_m = 2 * R;
  m.length_m = 0.2;
  m.lifter_rows = {row("high", 6, Rectangular{0.010, w}, 0), row("low", 6, Rectangular{0.005, w}, low_first_deg)};
  return m;
}

const Finding* find(const Verdict& v, std::string_view rule) {
  for (const auto& f : v.findings)
    if (f.rule == rule) return &f;
  return nullptr;
}

bool contains(const std::string& s, std::string_view part) { return s.find(part) != std::string::npos; }

TEST(LifterRows, TwoRowsOfDifferentHeightsAreValid) {
  ValidityLimits lim;
  lim.max_ball_diameter_m = 0.025;
  const Verdict v = check_validity(hilo(), lim);
  EXPECT_TRUE(v.valid());
  EXPECT_TRUE(v.findings.empty()) << v.findings.front().rule << ": " << v.findings.front().message;
}

// The properties of the two rows are those of each row alone, summed; the narrowest gap is between a high and a
// low bar: a rectangle of width w meets the shell asin(w / 2R) either side of its centre line, so the bare arc
// between neighbours 30 deg apart is R (pi / 6 - 2 asin(w / 2R)) = 50.44 mm.
TEST(LifterRows, PropertiesSumOverRowsAndReportEachRow) {
  const MillGeometry m = hilo();
  MillGeometry high = m, low = m;
  high.lifter_rows = {m.lifter_rows[0]};
  low.lifter_rows = {m.lifter_rows[1]};
  const MillProperties p = mill_properties(m), ph = mill_properties(high), pl = mill_properties(low);
  ASSERT_EQ(p.rows.size(), 2u);
  EXPECT_EQ(p.rows[0].name, "high");
  EXPECT_EQ(p.rows[1].name, "low");
  EXPECT_EQ(p.rows[0].exposed_area_m2, ph.exposed_area_m2);
  EXPECT_EQ(p.rows[1].exposed_area_m2, pl.exposed_area_m2);
  EXPECT_EQ(p.rows[1].lifter_height_m, 0.005);
  EXPECT_NEAR(p.lifter_area_ratio, ph.lifter_area_ratio + pl.lifter_area_ratio, 1e-15);
  EXPECT_NEAR(core::pi * R * R - p.open_area_m2, 6 * ph.exposed_area_m2 + 6 * pl.exposed_area_m2, 1e-15);
  EXPECT_NEAR(p.total_lifter_mass_kg, ph.total_lifter_mass_kg + pl.total_lifter_mass_kg, 1e-15);
  EXPECT_NEAR(p.gap_at_shell_m, R * (core::pi / 6 - 2 * std::asin(w / (2 * R))), 1e-15);
  EXPECT_NEAR(p.gap_at_shell_m, 0.05044, 1e-5);
  EXPECT_EQ(p.gap_row_before, 0);
  EXPECT_EQ(p.gap_row_after, 1);
}

// 1.5 deg apart the high and low bars (each 6.9 deg wide at the shell) overlap: the rule names both rows, and the
// within-row rule, which finds nothing wrong inside either row, stays silent.
TEST(LifterRows, OverlapBetweenRowsIsCaughtWithTheRuleNamingBothRows) {
  const Verdict v = check_validity(hilo(1.5));
  EXPECT_FALSE(v.valid());
  const Finding* f = find(v, "lifter_rows_overlap");
  ASSERT_NE(f, nullptr);
  EXPECT_TRUE(contains(f->message, "row 'high'")) << f->message;
  EXPECT_TRUE(contains(f->message, "row 'low'")) << f->message;
  EXPECT_FALSE(v.has("lifters_overlap"));
  // Rows of different counts: 4 low bars from 91 deg put the fourth at 361 deg, across the 0/360 seam from the
  // first high bar (the second, at 181 deg, meets the fourth high bar too); the first low bar (91 deg) is clear
  // of every high one, so the check must look beyond lifter 0's neighbours and round the seam.
  MillGeometry m = hilo();
  m.lifter_rows[1].count = 4;
  m.lifter_rows[1].first_lifter_angle_rad = core::deg_to_rad(91);
  const Verdict v4 = check_validity(m);
  ASSERT_TRUE(v4.has("lifter_rows_overlap"));
  const std::string what = find(v4, "lifter_rows_overlap")->message;
  EXPECT_TRUE(contains(what, "lifter 1 of row 'high'")) << what;
  EXPECT_TRUE(contains(what, "lifter 4 of row 'low'")) << what;
  m.lifter_rows[1].first_lifter_angle_rad = core::deg_to_rad(45);
  EXPECT_TRUE(check_validity(m).valid());
}

// 11.5 deg apart the bars do not touch, but the bare shell between a high bar and the next low one is
// R (0.2007 rad - 2 asin(w / 2R)) = 10.1 mm, less than a 16 mm ball: the warning names the two rows.
TEST(LifterRows, GapSmallerThanABallBetweenRowsIsCaught) {
  ValidityLimits lim;
  lim.max_ball_diameter_m = 0.016;
  const Verdict v = check_validity(hilo(11.5), lim);
  EXPECT_TRUE(v.valid());
  const Finding* f = find(v, "gap_smaller_than_ball");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->severity, Severity::warning);
  EXPECT_TRUE(contains(f->message, "between rows 'high' and 'low'")) << f->message;
  EXPECT_NEAR(mill_properties(hilo(11.5)).gap_at_shell_m, R * (core::deg_to_rad(11.5) - 2 * std::asin(w / (2 * R))), 1e-15);
  EXPECT_FALSE(check_validity(hilo(30), lim).has("gap_smaller_than_ball"));
}

// Each row is checked as one row is, and says which row a finding is about.
TEST(LifterRows, EachRowIsCheckedOnItsOwnAndNamed) {
  MillGeometry m = hilo();
  m.lifter_rows[1].profile = Rectangular{-0.005, w};
  const Verdict bad = check_validity(m);
  ASSERT_TRUE(bad.has("degenerate_dimension"));
  EXPECT_TRUE(contains(find(bad, "degenerate_dimension")->message, "lifters.low.")) << find(bad, "degenerate_dimension")->message;

  m = hilo();
  m.lifter_rows[1].profile = Rectangular{0.040, w};  // 40 mm > 0.25 R = 31 mm
  const Verdict tall = check_validity(m);
  ASSERT_TRUE(tall.has("lifter_too_tall"));
  EXPECT_TRUE(contains(find(tall, "lifter_too_tall")->message, "row 'low'"));
  ValidityLimits lim;
  lim.row_max_height_fraction = {0.25, 0.4};  // the low row's own limit lets it be 40 mm
  EXPECT_FALSE(check_validity(m, lim).has("lifter_too_tall"));

  m = hilo();
  m.lifter_rows[0].count = -1;
  const Verdict count = check_validity(m);
  ASSERT_TRUE(count.has("count_out_of_range"));
  EXPECT_TRUE(contains(find(count, "count_out_of_range")->message, "lifters.high.count = -1"));
}

// Bars of different pitch twist at different rates and cross somewhere along the mill.
TEST(LifterRows, RowsOfDifferentPitchAreRefused) {
  MillGeometry m = hilo();
  m.lifter_rows[0].helical_pitch_m = 2.0;
  ASSERT_TRUE(check_validity(m).has("lifter_rows_pitch_mismatch"));
  m.lifter_rows[1].helical_pitch_m = 2.0;
  EXPECT_TRUE(check_validity(m).valid());
}

// The wall query on two rows against the brute force over every lifter of both rows (tests/geometry/reference.hpp),
// straight and helical, with different profiles per row; as the one-row test (wall_query_test.cpp), to 1e-12 m.
// A contact's lifter number is global: the low row's lifters are 6 to 11.
TEST(LifterRows, WallQueryMatchesBruteForceOnTwoRows) {
  for (const double pitch : {std::numeric_limits<double>::infinity(), 0.8}) {
    MillGeometry m = hilo();
    m.lifter_rows[0].profile = Trapezoidal{0.012, 0.02, 0.008};
    m.lifter_rows[1].profile = Semicircle{0.006};
    m.lifter_rows[1].count = 4;  // a different count: each row its own angular window
    m.lifter_rows[1].first_lifter_angle_rad = core::deg_to_rad(45);
    for (auto& r : m.lifter_rows) r.helical_pitch_m = pitch;
    SCOPED_TRACE(pitch);
    ASSERT_TRUE(check_validity(m).valid());
    const WallQuery q(m);
    std::mt19937 rng(pitch > 1 ? 11 : 12);
    std::uniform_real_distribution<double> U(0, 1);
    int tested = 0, low_contacts = 0;
    for (int i = 0; i < 1500; ++i) {
      const double r = R - 0.03 * U(rng), t = 2 * core::pi * U(rng), z = m.length_m * U(rng);
      const Vec3 p(r * std::cos(t), r * std::sin(t), z);
      const double ref = reference::brute_force_gap(m, p);
      if (ref <= 1e-9) continue;  // inside a lifter
      const WallContact near = q.nearest(p);
      EXPECT_NEAR(near.gap_m, ref, 1e-12) << p.transpose();
      WallContacts out;
      q.query(p, 0.0125, out);
      double got = std::numeric_limits<double>::infinity();
      for (const auto& c : out) {
        got = std::min(got, c.gap_m);
        if (c.kind == WallKind::lifter) {
          EXPECT_GE(c.index, 0);
          EXPECT_LT(c.index, 10);
          low_contacts += c.index >= 6;
        }
      }
      if (ref < 0.0125) {
        ++tested;
        EXPECT_NEAR(got, ref, 1e-12) << p.transpose();
      }
    }
    EXPECT_GT(tested, 500);
    EXPECT_GT(low_contacts, 50);
  }
}

// A contact with a low bar carries the low row's number: a point 2 mm above the top of low lifter 3 (centre line
// at 30 + 2 x 60 = 150 deg) touches lifter 6 + 2 = 8 at gap 2 mm.
TEST(LifterRows, ALowBarContactHasTheGlobalNumber) {
  const MillGeometry m = hilo();
  const WallQuery q(m);
  const double phi = core::deg_to_rad(150), r = R - 0.005 - 0.002;
  WallContacts out;
  q.query(Vec3(r * std::cos(phi), r * std::sin(phi), 0.1), 0.003, out);
  int lifters = 0;
  for (const auto& c : out)
    if (c.kind == WallKind::lifter) {
      ++lifters;
      EXPECT_EQ(c.index, 8);
      EXPECT_NEAR(c.gap_m, 0.002, 1e-14);
    }
  EXPECT_EQ(lifters, 1);
}

// The mesh walks both rows in angular order: watertight, enclosing the open volume within the 0.5 % the one-row
// mesh test allows (chords and twisted quads, tests/geometry/mesh_test.cpp). Straight, the low bars take
// 6 A_low L = 88.6 cm3 out of the high-only mill's mesh. The shell's chords lose about 2/3 tol per metre of
// shell, and the low bars split every gap's chords differently, so at the default 0.1 mm the two meshes' losses
// differ by some 3 cm3; at 1 um by 0.03 cm3, under the 1 % (0.9 cm3) asked.
TEST(LifterRows, MeshOfTwoRowsIsWatertight) {
  for (const double pitch : {std::numeric_limits<double>::infinity(), 1.0}) {
    MillGeometry m = hilo();
    for (auto& r : m.lifter_rows) r.helical_pitch_m = pitch;
    const TriangleMesh mesh = mill_mesh(m);
    EXPECT_TRUE(check_mesh(mesh).watertight());
    const double v = enclosed_volume_m3(mesh), open = mill_properties(m).open_volume_m3;
    EXPECT_NEAR(v, open, 0.005 * open);
    if (std::isinf(pitch)) {
      MillGeometry high = m;
      high.lifter_rows = {m.lifter_rows[0]};
      const double low_volume = 6 * mill_properties(m).rows[1].exposed_area_m2 * m.length_m;
      MeshOptions fine;
      fine.chord_tolerance_m = 1e-6;
      EXPECT_NEAR(enclosed_volume_m3(mill_mesh(high, fine)) - enclosed_volume_m3(mill_mesh(m, fine)), low_volume,
                  0.01 * low_volume);
    }
  }
}

}  // namespace
