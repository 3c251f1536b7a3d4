#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/exposed.hpp"
#include "geometry/wall_query.hpp"
#include "reference.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;
using core::Vec2;
using core::Vec3;

constexpr double R = 0.125, L = 0.1, range = 0.0125;

MillGeometry mill_with(const LifterProfile& p, int n, double pitch = std::numeric_limits<double>::infinity()) {
  MillGeometry m;
  m.diameter_m = 2 * R;
  m.length_m = L;
  m.lifter_rows[0].count = n;
  m.lifter_rows[0].profile = p;
  m.lifter_rows[0].first_lifter_angle_rad = 0.3;
  m.lifter_rows[0].helical_pitch_m = pitch;
  return m;
}

std::vector<LifterProfile> all_profiles() {
  return {Rectangular{0.012, 0.01}, Trapezoidal{0.012, 0.02, 0.008}, Triangular{0.012, 0.02},
          Ladder{0.012, 0.02, 3},   Semicircle{0.01},               TiltedRoof{0.006, 0.006, 0.02}};
}

double min_gap(const WallContacts& c) {
  double g = std::numeric_limits<double>::infinity();
  for (const auto& w : c) g = std::min(g, w.gap_m);
  return g;
}

// Mill-frame point from lifter-local (u, v) of lifter j at height z (straight bars).
Vec3 at_local(const MillGeometry& m, int j, const Vec2& q, double z) {
  const double phi = m.lifter_rows[0].first_lifter_angle_rad + 2 * core::pi * j / m.lifter_rows[0].count;
  const double r = m.radius_m() - q.y();
  return {r * std::cos(phi) - q.x() * std::sin(phi), r * std::sin(phi) + q.x() * std::cos(phi), z};
}

// Compares the nearest reported gap with the brute force over all lifters (and all z' for helical bars) at
// random open-mill points within range of a wall. The library's answer is exact (closed form, or Newton to
// 1e-14 m); the reference refines z' by golden section, and at a minimum the distance error is quadratic in
// that, so both agree to rounding; 1e-12 m leaves room for the reference's coarse scan. Points
// are drawn in the outer ring where lifters are, plus a band near a lid.
void compare_with_brute_force(const MillGeometry& m, int points, unsigned seed) {
  const WallQuery q(m);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  int tested = 0;
  for (int i = 0; i < points; ++i) {
    const double r = R - 0.03 * U(rng), t = 2 * core::pi * U(rng);
    const double z = (i % 4 == 0) ? 0.015 * U(rng) : L * U(rng);
    const Vec3 p(r * std::cos(t), r * std::sin(t), z);
    const double ref = reference::brute_force_gap(m, p);
    if (ref <= 1e-9) continue;  // inside a lifter
    WallContacts out;
    q.query(p, range, out);
    const WallContact near = q.nearest(p);
    EXPECT_NEAR(near.gap_m, ref, 1e-12) << "nearest at " << p.transpose();
    if (ref < range) {
      ++tested;
      ASSERT_GT(out.count, 0) << p.transpose();
      EXPECT_NEAR(min_gap(out), ref, 1e-12) << p.transpose();
    }
    for (const auto& w : out) {
      EXPECT_LT(w.gap_m, range);
      EXPECT_NEAR(w.normal.norm(), 1, 1e-12);
      // The point lies on the surface at distance gap along the normal (the query point is outside).
      EXPECT_NEAR((p - w.point_m).norm(), w.gap_m, 1e-12);
      if (w.gap_m > 1e-9) {
        EXPECT_NEAR((p - w.point_m).normalized().dot(w.normal), 1, 1e-9);
      }
    }
  }
  EXPECT_GT(tested, points / 3);
}

TEST(WallQuery, StraightMatchesBruteForceForEveryProfile) {
  unsigned seed = 1;
  for (const auto& p : all_profiles()) {
    SCOPED_TRACE(std::string(profile_name(p)));
    compare_with_brute_force(mill_with(p, 12), 2000, seed++);
  }
}

TEST(WallQuery, HelicalMatchesBruteForceForEveryProfile) {
  unsigned seed = 100;
  for (const auto& p : all_profiles()) {
    SCOPED_TRACE(std::string(profile_name(p)));
    compare_with_brute_force(mill_with(p, 12, 0.5), 500, seed++);
  }
  // Left-handed and tighter twist, and a periodic slice (no lids, z' unclamped).
  compare_with_brute_force(mill_with(Rectangular{0.012, 0.01}, 8, -0.35), 500, 200);
  MillGeometry slice = mill_with(Trapezoidal{0.012, 0.02, 0.008}, 10, 0.4);
  slice.periodic_axial = true;
  compare_with_brute_force(slice, 500, 201);
}

// Many narrow-spaced lifters in a small mill: the angular candidate window must widen beyond the two
// bracketing lifters (a 25 mm range reaches three lifter spacings at this radius).
TEST(WallQuery, CandidateWindowNeverMissesALifter) {
  MillGeometry m = mill_with(Rectangular{0.01, 0.004}, 60);
  m.diameter_m = 0.1;
  const WallQuery q(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const double r = 0.05 - 0.03 * U(rng), t = 2 * core::pi * U(rng);
    const Vec3 p(r * std::cos(t), r * std::sin(t), L * U(rng));
    const double ref = reference::brute_force_gap(m, p);
    if (ref <= 1e-9) continue;
    WallContacts out;
    q.query(p, 0.025, out);
    if (ref < 0.025) {
      EXPECT_NEAR(min_gap(out), ref, 1e-12) << p.transpose();
    }
    // Per lifter: one whose full section is nearer than the shell has its nearest point exposed (a buried point
    // lies beyond the shell circle, at least R - rho away), so it must be reported at exactly that distance.
    const double shell_gap = m.radius_m() - std::hypot(p.x(), p.y());
    for (int j = 0; j < m.lifter_rows[0].count; ++j) {
      const double phi = m.lifter_rows[0].first_lifter_angle_rad + 2 * core::pi * j / m.lifter_rows[0].count;
      const double c = std::cos(phi), s = std::sin(phi);
      const Vec2 lq(-p.x() * s + p.y() * c, m.radius_m() - (p.x() * c + p.y() * s));
      const double d = reference::dist_to_outline_region(profile_outline(m.lifter_rows[0].profile), lq);
      double got = std::numeric_limits<double>::infinity();
      for (const auto& w : out)
        if (w.kind == WallKind::lifter && w.index == j) got = std::min(got, w.gap_m);
      EXPECT_GE(got, d - 1e-12) << "lifter " << j << " at " << p.transpose();
      // A full list keeps the max_wall_contacts nearest features.
      double worst_kept = -std::numeric_limits<double>::infinity();
      for (const auto& w : out) worst_kept = std::max(worst_kept, w.gap_m);
      const bool fits = out.count < max_wall_contacts || d < worst_kept - 1e-12;
      if (d < 0.025 && d < shell_gap && fits) {
        ++checked;
        EXPECT_NEAR(got, d, 1e-12) << "lifter " << j << " at " << p.transpose();
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

// A ball in the re-entrant corner between a rectangular lifter's leading face and the shell touches both:
// the face (gap 3 mm) and the shell (gap ~3 mm), and nothing else, because the corner is concave.
TEST(WallQuery, ConcaveCornerGivesTwoContacts) {
  const MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 12);
  const WallQuery q(m);
  // Local point 3 mm beyond the face u = 5 mm, 4 mm above the base line.
  const Vec3 p = at_local(m, 0, {0.008, 0.004}, 0.05);
  WallContacts out;
  q.query(p, 0.005, out);
  ASSERT_EQ(out.count, 2);
  int shell = 0, lifter = 0;
  for (const auto& w : out) {
    shell += w.kind == WallKind::shell;
    lifter += w.kind == WallKind::lifter;
    if (w.kind == WallKind::lifter) {
      EXPECT_NEAR(w.gap_m, 0.003, 1e-15);
      EXPECT_EQ(w.index, 0);
    }
  }
  EXPECT_EQ(shell, 1);
  EXPECT_EQ(lifter, 1);
  // The ladder's inner step corners are concave too: a point above a low step, beside the next riser,
  // gets the step top and the riser.
  const MillGeometry lm = mill_with(Ladder{0.012, 0.024, 2}, 12);
  const WallQuery lq(lm);
  const Vec3 pl = at_local(lm, 0, {-0.002, 0.008}, 0.05);  // step top v = 6 mm below, riser u = 0 beside
  lq.query(pl, 0.0025, out);
  ASSERT_EQ(out.count, 2);
  EXPECT_NEAR(out.items[0].gap_m, 0.002, 1e-15);
  EXPECT_NEAR(out.items[1].gap_m, 0.002, 1e-15);
  EXPECT_NE(out.items[0].feature, out.items[1].feature);  // same lifter, two faces
}

// Near a convex corner (the top leading corner of a rectangle) a point off both faces' ends gets exactly one
// contact: the corner, at the Euclidean distance, with the normal along the offset.
TEST(WallQuery, ConvexCornerGivesOneContact) {
  const MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 12);
  const WallQuery q(m);
  const Vec3 p = at_local(m, 0, {0.005 + 0.003, 0.012 + 0.004}, 0.05);
  WallContacts out;
  q.query(p, 0.006, out);
  ASSERT_EQ(out.count, 1);
  EXPECT_EQ(out.items[0].kind, WallKind::lifter);
  EXPECT_NEAR(out.items[0].gap_m, 0.005, 1e-15);
  EXPECT_NEAR((out.items[0].point_m - at_local(m, 0, {0.005, 0.012}, 0.05)).norm(), 0, 1e-15);
  // Directly above the top face: exactly one contact, the face.
  q.query(at_local(m, 0, {0.001, 0.015}, 0.05), 0.006, out);
  ASSERT_EQ(out.count, 1);
  EXPECT_NEAR(out.items[0].gap_m, 0.003, 1e-15);
}

// Points exactly on a face, on a convex corner and on the re-entrant corner give gap 0 (to rounding).
TEST(WallQuery, PointsOnTheSurface) {
  const MillGeometry m = mill_with(Trapezoidal{0.012, 0.02, 0.008}, 12);
  const WallQuery q(m);
  const ExposedBoundary ex = exposed_boundary(profile_outline(m.lifter_rows[0].profile), R);
  std::vector<Vec2> pts = {ex.pieces.front().start, ex.pieces.back().end, 0.5 * (ex.pieces[0].start + ex.pieces[0].end)};
  for (const auto& v : ex.vertices) pts.push_back(v.p);
  for (const auto& lp : pts) {
    const WallContact w = q.nearest(at_local(m, 3, lp, 0.02));
    EXPECT_NEAR(w.gap_m, 0, 1e-15) << lp.transpose();
    WallContacts out;
    q.query(at_local(m, 3, lp, 0.02), 1e-3, out);
    EXPECT_GT(out.count, 0);
    EXPECT_NEAR(min_gap(out), 0, 1e-15);
  }
}

// Inside a lifter the gap is negative: only the nearest exposed face is reported, with its outward normal.
TEST(WallQuery, InsideALifterGivesNegativeGap) {
  const MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 12);
  const WallQuery q(m);
  WallContacts out;
  q.query(at_local(m, 5, {0.004, 0.009}, 0.05), 0.005, out);
  int lifter = 0;
  for (const auto& w : out)
    if (w.kind == WallKind::lifter) {
      ++lifter;
      EXPECT_NEAR(w.gap_m, -0.001, 1e-15);  // 1 mm inside the leading face u = 5 mm
      EXPECT_EQ(w.index, 5);
    }
  EXPECT_EQ(lifter, 1);
}

TEST(WallQuery, ShellAndLids) {
  MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 0);
  const WallQuery q(m);
  WallContacts out;
  q.query({0.1, 0.0, 0.004}, 0.03, out);
  ASSERT_EQ(out.count, 2);
  EXPECT_EQ(out.items[0].kind, WallKind::shell);
  EXPECT_NEAR(out.items[0].gap_m, 0.025, 1e-15);
  EXPECT_NEAR((out.items[0].normal - Vec3(-1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_EQ(out.items[1].kind, WallKind::lid);
  EXPECT_EQ(out.items[1].index, 0);
  EXPECT_NEAR(out.items[1].gap_m, 0.004, 1e-15);
  q.query({0.0, 0.0, L - 0.002}, 0.01, out);
  ASSERT_EQ(out.count, 1);
  EXPECT_EQ(out.items[0].index, 1);
  EXPECT_NEAR((out.items[0].normal - Vec3(0, 0, -1)).norm(), 0, 1e-15);
  m.periodic_axial = true;
  const WallQuery qp(m);
  qp.query({0.0, 0.0, 0.001}, 0.01, out);
  EXPECT_EQ(out.count, 0);
  // A NaN point has no contacts (the DEM reports the NaN itself).
  q.query({std::nan(""), 0.0, 0.05}, 0.01, out);
  EXPECT_EQ(out.count, 0);
  // Outside the shell the gap is negative.
  EXPECT_NEAR(q.nearest({0.0, 0.13, 0.05}).gap_m, -0.005, 1e-15);
}

// Helical bars: the lifter angle grows by 2 pi z / pitch. A point beside lifter 0's leading face at z = 0 is
// beside it at every z after rotating by 2 pi z / 0.5, at the same distance (away from the lids).
TEST(WallQuery, HelicalFollowsTheTwist) {
  const MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 6, 0.5);
  const WallQuery q(m);
  const MillGeometry straight = mill_with(Rectangular{0.012, 0.01}, 6);
  const Vec3 base = at_local(straight, 0, {0.008, 0.006}, 0);
  auto twisted = [&](double z) {
    const double a = 2 * core::pi * z / 0.5;
    return Vec3(std::cos(a) * base.x() - std::sin(a) * base.y(), std::sin(a) * base.x() + std::cos(a) * base.y(), z);
  };
  const Vec3 p0 = twisted(0.03), p1 = twisted(0.07);
  const WallContact w0 = q.nearest(p0), w1 = q.nearest(p1);
  EXPECT_NEAR(w0.gap_m, w1.gap_m, 1e-14);
  // The twist slants the face: at radius R - v = 0.119 m it moves along its own normal by k (R - v) = 1.495 per
  // metre of z (k = 2 pi / 0.5 m), so the 3D gap is the in-slice 3 mm over sqrt(1 + 1.495^2) = 1.668 mm; the
  // face's curvature changes that by O(d k^2 R) ~ 1 %, hence the 2 % tolerance.
  const double k = 2 * core::pi / 0.5, sl = k * (R - 0.006);
  EXPECT_NEAR(w0.gap_m, 0.003 / std::sqrt(1 + sl * sl), 0.02 * 0.003 / std::sqrt(1 + sl * sl));
}

// The Voronoi rules hold for helical bars too: beyond the top leading corner one contact (the swept corner),
// in the re-entrant corner at the shell two (face and shell), and inside the bar one negative gap.
TEST(WallQuery, HelicalCornersAndInside) {
  const MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 12, 0.8);
  const MillGeometry straight = mill_with(Rectangular{0.012, 0.01}, 12);
  const WallQuery q(m);
  auto twisted = [&](const Vec2& local, double z) {
    const Vec3 b = at_local(straight, 2, local, 0);
    const double a = 2 * core::pi * z / 0.8;
    return Vec3(std::cos(a) * b.x() - std::sin(a) * b.y(), std::sin(a) * b.x() + std::cos(a) * b.y(), z);
  };
  auto lifter_contacts = [](const WallContacts& out) {
    int n = 0;
    for (const auto& w : out) n += w.kind == WallKind::lifter;
    return n;
  };
  WallContacts out;
  q.query(twisted({0.008, 0.016}, 0.05), 0.006, out);
  EXPECT_EQ(lifter_contacts(out), 1);
  EXPECT_EQ(out.count, 1);
  EXPECT_EQ(out.items[0].feature, 3 + 0);  // three exposed faces, then the corners; (5, 12) mm is the first
  q.query(twisted({0.008, 0.004}, 0.05), 0.005, out);
  EXPECT_EQ(lifter_contacts(out), 1);
  EXPECT_EQ(out.count, 2);
  q.query(twisted({0.0, 0.011}, 0.05), 0.005, out);
  ASSERT_EQ(lifter_contacts(out), 1);
  for (const auto& w : out)
    if (w.kind == WallKind::lifter) {
      // 1 mm below the top face in the slice. The twist slides the (flat, nearly tangential) top face along
      // itself, so the 3D depth equals the in-slice depth up to the chord's tilt, ~(u / R)^2 ~ 1e-9 here.
      EXPECT_NEAR(w.gap_m, -0.001, 1e-8);
      EXPECT_EQ(w.index, 2);
    }
}

TEST(WallQuery, ConstructorRejectsWhatItCannotRepresent) {
  MillGeometry m = mill_with(Rectangular{-0.01, 0.01}, 4);
  try {
    const WallQuery q(m);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    ASSERT_EQ(e.problems().size(), 1u);
    EXPECT_NE(e.problems()[0].find("rectangular.height_m = -0.01"), std::string::npos);
  }
  m = mill_with(Rectangular{0.01, 0.01}, 4, 0.0);
  EXPECT_THROW(WallQuery{m}, core::InputError);
  m = mill_with(Rectangular{0.01, 0.01}, 4);
  m.diameter_m = 0;
  EXPECT_THROW(WallQuery{m}, core::InputError);
}

TEST(WallQuery, QueryNeverOverflowsAndCopiesShareTables) {
  const MillGeometry m = mill_with(Ladder{0.012, 0.02, 6}, 24);
  const WallQuery q(m);
  const WallQuery copy = q;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  WallContacts a, b;
  for (int i = 0; i < 2000; ++i) {
    const double r = R * std::sqrt(U(rng)), t = 2 * core::pi * U(rng);
    const Vec3 p(r * std::cos(t), r * std::sin(t), L * U(rng));
    q.query(p, 0.05, a);
    copy.query(p, 0.05, b);
    ASSERT_LE(a.count, max_wall_contacts);
    ASSERT_EQ(a.count, b.count);
  }
}

}  // namespace
