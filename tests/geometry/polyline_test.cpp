// The drawn lifter section (geometry/profiles/polyline.cpp) against independent references: a fine chord
// flattening of each bulged edge (built here from the bulge's sagitta, not from the library's arc centres) for
// area and centroid, hand-worked face angles, and the brute-force wall distance of reference.hpp for concave and
// arc outlines. A rectangle drawn as a polyline must be the built-in rectangle exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/units.hpp"
#include "geometry/exposed.hpp"
#include "geometry/properties.hpp"
#include "geometry/validity.hpp"
#include "geometry/wall_query.hpp"
#include "reference.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;
using core::Vec2;
using core::Vec3;

constexpr double R = 0.125, L = 0.1, range = 0.0125;

Polyline drawn(std::initializer_list<std::array<double, 3>> mm) {
  Polyline p;
  for (const auto& v : mm) p.vertices.push_back({Vec2(v[0] * 1e-3, v[1] * 1e-3), v[2]});
  return p;
}

// A concave bar: a 24 mm base, a 16 mm high leading post and an 8 mm trailing step with a notch between them
// (re-entrant corners at (-2, 8) and (4, 12) mm), leading face leaning 10 degrees.
Polyline concave_bar() {
  const double lean = 16 * std::tan(core::deg_to_rad(10.0));
  return drawn({{-12, 0, 0}, {12, 0, 0}, {12 - lean, 16, 0}, {4, 16, 0}, {4, 12, 0}, {-2, 8, 0}, {-12, 8, 0}});
}

// A bar with arcs: a 20 mm base, radial sides 10 mm high, a half-circle top (bulge 1) and a shallow outward
// arc on the leading side (bulge 0.15).
Polyline arc_bar() { return drawn({{-10, 0, 0}, {10, 0, 0.15}, {10, 10, 1}, {-10, 10, 0}}); }

// The example, the concave bar, the arc bar, and the arc bar drawn clockwise.
std::vector<Polyline> samples() {
  Polyline cw = arc_bar();
  // Clockwise: the same points backwards; each edge keeps its arc with the bulge negated.
  cw.vertices = {{{-0.010, 0.010}, -1}, {{0.010, 0.010}, -0.15}, {{0.010, 0}, 0}, {{-0.010, 0}, 0}};
  return {Polyline::example(), concave_bar(), arc_bar(), cw};
}

// The section as a fine polygon, each bulged edge a 4000-chord arc through the chord's end points and the point
// at the sagitta s = bulge * c / 2 to the right of the chord's middle (DXF's definition of the bulge).
std::vector<Vec2> flattened(const Polyline& p) {
  std::vector<Vec2> pts;
  const std::size_t n = p.vertices.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = p.vertices[i].p, b = p.vertices[(i + 1) % n].p;
    const double bulge = p.vertices[i].bulge;
    pts.push_back(a);
    if (bulge == 0) continue;
    const double c = (b - a).norm(), s = bulge * c / 2;
    const Vec2 right = Vec2((b - a).y(), -(b - a).x()) / c;
    const Vec2 mid = 0.5 * (a + b) + s * right;
    // Circle through a, mid, b: its centre lies on the chord's bisector at distance (c^2/4 - s^2) / (2 s) from the
    // chord's middle, away from the arc.
    const Vec2 centre = 0.5 * (a + b) - right * ((c * c / 4 - s * s) / (2 * s));
    const double r = (a - centre).norm();
    const double t0 = std::atan2(a.y() - centre.y(), a.x() - centre.x());
    const double th = 4 * std::atan(bulge);  // signed included angle
    EXPECT_NEAR((mid - centre).norm(), r, 1e-15);
    for (int k = 1; k < 4000; ++k) {
      const double t = t0 + th * k / 4000.0;
      pts.push_back(centre + r * Vec2(std::cos(t), std::sin(t)));
    }
  }
  return pts;
}

// Shoelace area and centroid of a polygon (signed by orientation).
void polygon_area_centroid(const std::vector<Vec2>& pts, double& area, Vec2& centroid) {
  double a2 = 0, cx = 0, cy = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec2& p = pts[i];
    const Vec2& q = pts[(i + 1) % pts.size()];
    const double cr = p.x() * q.y() - q.x() * p.y();
    a2 += cr;
    cx += (p.x() + q.x()) * cr;
    cy += (p.y() + q.y()) * cr;
  }
  area = a2 / 2;
  centroid = Vec2(cx / (3 * a2), cy / (3 * a2));
}

MillGeometry mill_with(const LifterProfile& p, int n) {
  MillGeometry m;
  m.diameter_m = 2 * R;
  m.length_m = L;
  m.lifter_rows[0].count = n;
  m.lifter_rows[0].profile = p;
  m.lifter_rows[0].first_lifter_angle_rad = 0.3;
  return m;
}

Vec3 at_local(const MillGeometry& m, int j, const Vec2& q, double z) {
  const double phi = m.lifter_rows[0].first_lifter_angle_rad + 2 * core::pi * j / m.lifter_rows[0].count;
  const double r = m.radius_m() - q.y();
  return {r * std::cos(phi) - q.x() * std::sin(phi), r * std::sin(phi) + q.x() * std::cos(phi), z};
}

double min_gap(const WallContacts& c) {
  double g = std::numeric_limits<double>::infinity();
  for (const auto& w : c) g = std::min(g, w.gap_m);
  return g;
}

bool has_rule(const std::vector<std::string>& problems, const std::string& rule) {
  for (const auto& p : problems)
    if (p.find("[" + rule + "]") != std::string::npos) return true;
  return false;
}

TEST(Polyline, AreaAndCentroidMatchAFineFlatteningForConcaveAndArcOutlines) {
  for (const Polyline& p : samples()) {
    SCOPED_TRACE(::testing::PrintToString(p.vertices.size()) + " vertices");
    ASSERT_TRUE(p.problems().empty()) << p.problems().front();
    double area = 0;
    Vec2 c;
    polygon_area_centroid(flattened(p), area, c);
    // 4000 chords per arc: the chords cut off r^2 theta delta^2 / 12 (delta = theta / 4000), 1.6e-11 m^2 for the
    // half circle of 10 mm radius, 5e-8 of the area, and move the centroid by about 3e-10 m; the exact closed
    // forms below pin the library to rounding.
    EXPECT_NEAR(p.signed_area_m2(), area, 1e-7 * std::abs(area));
    EXPECT_NEAR(p.area_m2(), std::abs(area), 1e-7 * std::abs(area));
    EXPECT_NEAR(outline_area_m2(p.outline()), std::abs(area), 1e-7 * std::abs(area));
    const Vec2 got = outline_centroid_m(p.outline());
    EXPECT_NEAR(got.x(), c.x(), 1e-9);
    EXPECT_NEAR(got.y(), c.y(), 1e-9);
  }
  // Closed forms: the arc bar is a 20 x 10 mm rectangle, a half disc of radius 10 mm on top and a circular
  // segment of bulge 0.15 on the 10 mm leading side (theta = 4 atan 0.15, r = c (1 + b^2) / (4 b)).
  const double th = 4 * std::atan(0.15), r = 0.010 * (1 + 0.15 * 0.15) / (4 * 0.15);
  EXPECT_NEAR(arc_bar().area_m2(), 0.020 * 0.010 + 0.5 * core::pi * 1e-4 + 0.5 * r * r * (th - std::sin(th)), 1e-18);
  // The half disc's centroid sits 4 r / (3 pi) above its diameter.
  const Polyline dome = drawn({{-10, 0, 0}, {10, 0, 0}, {10, 5, 1}, {-10, 5, 0}});
  const double a_rect = 0.020 * 0.005, a_half = 0.5 * core::pi * 1e-4;
  EXPECT_NEAR(outline_centroid_m(dome.outline()).y(),
              (a_rect * 0.0025 + a_half * (0.005 + 4 * 0.010 / (3 * core::pi))) / (a_rect + a_half), 1e-15);
  EXPECT_NEAR(outline_centroid_m(dome.outline()).x(), 0, 1e-15);
}

TEST(Polyline, BulgedEdgeIsTheExactArc) {
  // Bulge 1 is a half circle on the chord; bulge tan(22.5 deg) a quarter circle; both counter-clockwise.
  const Outline o = arc_bar().outline();
  ASSERT_EQ(o.edges.size(), 4u);
  for (std::size_t i = 0; i < o.edges.size(); ++i) {
    const Vec2 a = o.edges[i].start, b = o.edges[(i + 1) % o.edges.size()].start;
    if ((a - Vec2(0.010, 0.010)).norm() == 0) {
      ASSERT_TRUE(o.edges[i].arc_center);
      EXPECT_NEAR((*o.edges[i].arc_center - Vec2(0, 0.010)).norm(), 0, 1e-18);
      EXPECT_NEAR((b - *o.edges[i].arc_center).norm(), 0.010, 1e-17);
    }
  }
  EXPECT_NEAR(arc_bar().total_height_m(), 0.020, 1e-17);  // the half circle's top
  // The bulge-0.15 arc bulges out by its sagitta 0.15 * 10 mm / 2 = 0.75 mm beyond u = 10 mm.
  EXPECT_NEAR(arc_bar().base_width_m(), 0.020 + 0.00075, 1e-17);
  const Polyline q = drawn({{-10, 0, 0}, {10, 0, 0}, {10, 6, std::tan(core::pi / 8)}, {6, 10, 0}, {-10, 10, 0}});
  const Outline qo = q.outline();
  EXPECT_NEAR((*qo.edges[2].arc_center - Vec2(0.006, 0.006)).norm(), 0, 1e-17);
}

TEST(Polyline, FaceAnglesFollowTheChordsFromBaseCornerToTop) {
  // The example: leading face from (12, 0) to (12 - 14 tan 25, 14) mm, 25 degrees; trailing chord from
  // (-12, 0) to the trailing end of the top, (-7, 14) mm: atan(5 / 14).
  const FaceAngles fa = Polyline::example().face_angles();
  EXPECT_NEAR(fa.leading, core::deg_to_rad(25.0), 1e-14);
  EXPECT_NEAR(fa.trailing, std::atan(5.0 / 14.0), 1e-14);
  // Concave bar: leading 10 degrees; trailing from (-12, 0) to the top's trailing end (4, 16): leans
  // atan(16 / 16) = 45 degrees (the chord crosses the notch, by the definition).
  const FaceAngles cf = concave_bar().face_angles();
  EXPECT_NEAR(cf.leading, core::deg_to_rad(10.0), 1e-14);
  EXPECT_NEAR(cf.trailing, core::pi / 4, 1e-14);
  // A trapezoid drawn as a polyline has the built-in trapezoid's angles; an undercut leading face leans < 0.
  const Trapezoidal t{0.012, 0.02, 0.008};
  const Outline to = t.outline();
  Polyline tp;
  for (const auto& e : to.edges) tp.vertices.push_back({e.start, 0});
  EXPECT_NEAR(tp.face_angles().leading, t.face_angles().leading, 1e-15);
  EXPECT_NEAR(tp.face_angles().trailing, t.face_angles().trailing, 1e-15);
  const Polyline under = drawn({{-10, 0, 0}, {8, 0, 0}, {12, 10, 0}, {-10, 10, 0}});
  EXPECT_NEAR(under.face_angles().leading, -std::atan(0.4), 1e-15);
  EXPECT_NEAR(under.face_angles().trailing, 0, 1e-15);
  // The arc bar: from the base corners (-10, 0) and (10, 0) mm to the half circle's top (0, 20) mm.
  const FaceAngles af = arc_bar().face_angles();
  EXPECT_NEAR(af.leading, std::atan2(0.010, 0.020), 1e-14);
  EXPECT_NEAR(af.trailing, std::atan2(0.010, 0.020), 1e-14);
}

TEST(Polyline, ClockwiseDrawingIsTheSameSection) {
  const Polyline ccw = arc_bar(), cw = samples()[3];
  EXPECT_FALSE(ccw.clockwise());
  EXPECT_TRUE(cw.clockwise());
  EXPECT_TRUE(cw.problems().empty());
  const Outline a = ccw.outline(), b = cw.outline();
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    EXPECT_NEAR((a.edges[i].start - b.edges[i].start).norm(), 0, 1e-18) << i;
    ASSERT_EQ(a.edges[i].arc_center.has_value(), b.edges[i].arc_center.has_value()) << i;
    if (a.edges[i].arc_center) {
      EXPECT_NEAR((*a.edges[i].arc_center - *b.edges[i].arc_center).norm(), 0, 1e-17) << i;
    }
  }
  EXPECT_NEAR(cw.area_m2(), ccw.area_m2(), 1e-20);
}

// Random open-mill points near the lifters: the nearest wall and the nearest reported contact within range agree
// with the brute force over every lifter's full outline (reference.hpp) to rounding, for concave outlines (the
// notch's re-entrant corners) and arcs, straight bars.
TEST(Polyline, WallQueryMatchesBruteForceOnConcaveAndArcOutlines) {
  unsigned seed = 11;
  for (const Polyline& p : samples()) {
    const MillGeometry m = mill_with(p, 10);
    ASSERT_TRUE(check_validity(m).valid());
    const WallQuery q(m);
    std::mt19937 rng(seed++);
    std::uniform_real_distribution<double> U(0, 1);
    int tested = 0;
    for (int i = 0; i < 3000; ++i) {
      const double r = R - 0.03 * U(rng), t = 2 * core::pi * U(rng);
      const Vec3 pt(r * std::cos(t), r * std::sin(t), 0.02 + 0.06 * U(rng));
      const double ref = reference::brute_force_gap(m, pt);
      if (ref <= 1e-9) continue;
      EXPECT_NEAR(q.nearest(pt).gap_m, ref, 1e-12) << pt.transpose();
      WallContacts out;
      q.query(pt, range, out);
      if (ref < range) {
        ++tested;
        EXPECT_NEAR(min_gap(out), ref, 1e-12) << pt.transpose();
      }
      for (const auto& w : out) EXPECT_NEAR((pt - w.point_m).norm(), w.gap_m, 1e-12);
    }
    EXPECT_GT(tested, 1000);
  }
}

// In the concave bar's notch corner (-2, 8) mm a ball touches the step top and the notch face: two contacts, one
// per face; near the post's convex top corner exactly one, the corner.
TEST(Polyline, ReEntrantCornerOfAConcaveOutlineGivesOneContactPerFace) {
  const MillGeometry m = mill_with(concave_bar(), 10);
  const WallQuery q(m);
  // 2 mm above the step top (y = 8 mm) and 2 mm from the notch face, whose line runs from (-2, 8) to (4, 12) mm.
  const Vec2 a(-0.002, 0.008), b(0.004, 0.012);
  const Vec2 d = (b - a).normalized(), n_out(-d.y(), d.x());  // the face's outward normal points up-left
  // A point whose foot on the notch face is 1 mm along it, 2 mm out; its height above the step is then 8 mm + ...
  const Vec2 lp = a + 0.001 * d + 0.002 * n_out;
  WallContacts out;
  q.query(at_local(m, 2, lp, 0.05), 0.0035, out);
  int lifter = 0;
  for (const auto& w : out)
    if (w.kind == WallKind::lifter) {
      ++lifter;
      EXPECT_EQ(w.index, 2);
    }
  // The notch face at 2 mm and the step top at (lp.y - 8 mm); the convex corner (-12, 8) is far.
  EXPECT_EQ(lifter, lp.y() - 0.008 < 0.0035 ? 2 : 1);
  double notch = 1, step = 1;
  for (const auto& w : out)
    if (w.kind == WallKind::lifter) {
      if (std::abs(w.gap_m - 0.002) < 1e-12) notch = 0;
      if (std::abs(w.gap_m - (lp.y() - 0.008)) < 1e-12) step = 0;
    }
  EXPECT_EQ(notch, 0);
  EXPECT_EQ(step, 0);
  // Off the post's top leading corner: one contact, the corner.
  const double lean = 0.016 * std::tan(core::deg_to_rad(10.0));
  const Vec2 corner(0.012 - lean, 0.016);
  q.query(at_local(m, 2, corner + Vec2(0.002, 0.002), 0.05), 0.004, out);
  ASSERT_EQ(out.count, 1);
  EXPECT_NEAR(out.items[0].gap_m, std::sqrt(8e-6), 1e-15);
}

// The rectangle drawn as its four corners, in the built-in's order, is the same outline, so every query gives the
// same contacts (to 1e-12 m; in fact bit for bit) and the same properties.
TEST(Polyline, RectangleDrawnAsAPolylineGivesTheSameWallQuery) {
  const Rectangular rect{0.012, 0.010};
  const Polyline drawn_rect = drawn({{-5, 0, 0}, {5, 0, 0}, {5, 12, 0}, {-5, 12, 0}});
  const MillGeometry a = mill_with(rect, 12), b = mill_with(drawn_rect, 12);
  const WallQuery qa(a), qb(b);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  for (int i = 0; i < 5000; ++i) {
    const double r = R - 0.03 * U(rng), t = 2 * core::pi * U(rng);
    const Vec3 p(r * std::cos(t), r * std::sin(t), L * U(rng));
    WallContacts oa, ob;
    qa.query(p, range, oa);
    qb.query(p, range, ob);
    ASSERT_EQ(oa.count, ob.count) << p.transpose();
    for (int k = 0; k < oa.count; ++k) {
      EXPECT_EQ(oa.items[k].kind, ob.items[k].kind);
      EXPECT_EQ(oa.items[k].feature, ob.items[k].feature);
      EXPECT_NEAR(oa.items[k].gap_m, ob.items[k].gap_m, 1e-12);
      EXPECT_NEAR((oa.items[k].point_m - ob.items[k].point_m).norm(), 0, 1e-12);
      EXPECT_NEAR((oa.items[k].normal - ob.items[k].normal).norm(), 0, 1e-12);
    }
  }
  const MillProperties pa = mill_properties(a), pb = mill_properties(b);
  EXPECT_EQ(pa.exposed_area_m2, pb.exposed_area_m2);
  EXPECT_EQ(pa.lifter_height_m, pb.lifter_height_m);
  EXPECT_EQ(pa.lifter_width_m, pb.lifter_width_m);
  EXPECT_EQ(pa.footprint_angle_rad, pb.footprint_angle_rad);
  EXPECT_EQ(pa.leading_face_angle_rad, pb.leading_face_angle_rad);
}

TEST(Polyline, EachBadOutlineHasItsOwnRuleNamingTheVertex) {
  auto first = [](const Polyline& p) { return p.problems().empty() ? std::string() : p.problems().front(); };
  const Polyline two = drawn({{-10, 0, 0}, {10, 0, 0}});
  EXPECT_TRUE(has_rule(two.problems(), "polyline_too_few_vertices")) << first(two);
  EXPECT_NE(first(two).find("2 vertices"), std::string::npos) << first(two);
  const Polyline rep = drawn({{-10, 0, 0}, {10, 0, 0}, {10, 0, 0}, {0, 10, 0}});
  EXPECT_TRUE(has_rule(rep.problems(), "polyline_repeated_vertex")) << first(rep);
  EXPECT_NE(first(rep).find("vertex 2 (x = 10 mm, y = 0 mm) repeats vertex 1"), std::string::npos) << first(rep);
  // A bow tie: edge 1 (vertex 1 to 2) crosses edge 3 (vertex 3 to 0).
  const Polyline bow = drawn({{-10, 0, 0}, {10, 0, 0}, {-10, 10, 0}, {10, 10, 0}});
  EXPECT_TRUE(has_rule(bow.problems(), "outline_self_intersects")) << first(bow);
  EXPECT_NE(first(bow).find("edge 1 (vertex 1 to 2) crosses or touches edge 3 (vertex 3 to 0)"), std::string::npos)
      << first(bow);
  // A spike folding back along itself, and a vertex touching another edge, are not simple either.
  const Polyline fold = drawn({{-10, 0, 0}, {10, 0, 0}, {10, 10, 0}, {10, 5, 0}, {-10, 10, 0}});
  EXPECT_TRUE(has_rule(fold.problems(), "outline_self_intersects")) << first(fold);
  const Polyline touch = drawn({{-10, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 0.0}, {-10, 10, 0}});
  EXPECT_TRUE(has_rule(touch.problems(), "outline_self_intersects")) << first(touch);
  // An arc crossing the opposite edge: the half circle on the right side reaches u = 10 + 5 mm, past the
  // trailing side of the narrow bar drawn around it.
  const Polyline arc_cross = drawn({{-10, 0, 0}, {10, 0, 0}, {10, 10, -1}, {8, 10, 0}, {8, 14, 0}, {20, 14, 0},
                                    {20, 16, 0}, {-10, 16, 0}});
  EXPECT_FALSE(arc_cross.problems().empty());
  const Polyline floating = drawn({{-10, 2, 0}, {10, 2, 0}, {0, 12, 0}});
  EXPECT_TRUE(has_rule(floating.problems(), "polyline_off_shell")) << first(floating);
  EXPECT_NE(first(floating).find("y = 2 mm"), std::string::npos) << first(floating);
  const Polyline buried = drawn({{-10, -5, 0}, {10, -5, 0}, {0, 0, 0}});
  EXPECT_TRUE(has_rule(buried.problems(), "polyline_below_shell")) << first(buried);
  const Polyline steep = drawn({{-10, 0, 0}, {10, 0, 1.5}, {0, 10, 0}});
  EXPECT_TRUE(has_rule(steep.problems(), "polyline_bulge_out_of_range")) << first(steep);
  EXPECT_NE(first(steep).find("bulge 1.5"), std::string::npos) << first(steep);
  const Polyline nan_bulge = drawn({{-10, 0, 0}, {10, 0, std::nan("")}, {0, 10, 0}});
  EXPECT_TRUE(has_rule(nan_bulge.problems(), "polyline_bulge_out_of_range")) << first(nan_bulge);
  const Polyline inward = drawn({{-10, 0, 0}, {10, 0, -0.2}, {0, 10, 0}});
  EXPECT_TRUE(has_rule(inward.problems(), "polyline_arc_into_bar")) << first(inward);
  const Polyline flat = drawn({{-10, 0, 0}, {0, 0, 0}, {10, 0, 0}});
  EXPECT_FALSE(flat.problems().empty());
  // The validity check carries the polyline's own rule names.
  MillGeometry m = mill_with(bow, 8);
  EXPECT_TRUE(check_validity(m).has("outline_self_intersects"));
  EXPECT_FALSE(check_validity(m).valid());
  m.lifter_rows[0].profile = floating;
  EXPECT_TRUE(check_validity(m).has("polyline_off_shell"));
}

// A wide bar of two humps joined below the shell in a small mill rises above the shell in two pieces; validity
// says so (the rule the built-in ladder shares).
TEST(Polyline, TwoHumpsAboveTheShellAreTwoPieces) {
  MillGeometry m = mill_with(drawn({{-40, 0, 0}, {40, 0, 0}, {40, 12, 0}, {30, 12, 0}, {30, 1, 0}, {-30, 1, 0},
                                    {-30, 12, 0}, {-40, 12, 0}}),
                             2);
  m.diameter_m = 0.2;  // shell at u = 30 mm is 4.6 mm above the tangent line: the 1 mm bridge is buried there
  const Verdict v = check_validity(m);
  EXPECT_TRUE(v.has("lifter_exposed_in_pieces"));
}

}  // namespace
