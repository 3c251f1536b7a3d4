#include "geometry/profiles/polyline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/units.hpp"
#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;
using core::Vec2;

namespace {

// Two consecutive vertices nearer than this are one point drawn twice (a CAD file closing its loop by repeating
// the first vertex, a typo): 1 nm, far below any drawing's precision and far above rounding at metre scale.
constexpr double repeated_vertex_m = 1e-9;
// Chords per arc in the self-intersection test only (an arc of at most a half circle: 11.25 degrees per chord).
constexpr int test_chords_per_arc = 16;

std::string mm(double x_m) { return fmt_value(x_m * 1e3) + " mm"; }
std::string vertex_text(std::size_t i, const Vec2& p) {
  return "vertex " + std::to_string(i) + " (x = " + mm(p.x()) + ", y = " + mm(p.y()) + ")";
}
std::string problem(std::string_view rule, const std::string& what) {
  return std::string(Polyline::name) + ": [" + std::string(rule) + "] " + what;
}

// The circle of the edge a -> b with bulge b != 0: centre, radius and the signed included angle (> 0 CCW).
struct BulgeArc {
  Vec2 center;
  double radius = 0, included = 0, start_angle = 0;
};
BulgeArc bulge_arc(const Vec2& a, const Vec2& b, double bulge) {
  const Vec2 d = b - a;
  const double c = d.norm();
  const Vec2 left(-d.y() / c, d.x() / c);
  BulgeArc r;
  r.included = 4 * std::atan(bulge);
  // The centre is on the chord's perpendicular bisector at (c/2) cot(theta/2) = c (1 - b^2) / (4 b), on the left
  // of a -> b for a counter-clockwise arc.
  r.center = 0.5 * (a + b) + left * (c * (1 - bulge * bulge) / (4 * bulge));
  r.radius = (a - r.center).norm();
  r.start_angle = std::atan2(a.y() - r.center.y(), a.x() - r.center.x());
  return r;
}

struct Box {
  double u_min = std::numeric_limits<double>::infinity(), u_max = -u_min, v_min = u_min, v_max = -u_min;
  void add(const Vec2& p) {
    u_min = std::min(u_min, p.x()), u_max = std::max(u_max, p.x());
    v_min = std::min(v_min, p.y()), v_max = std::max(v_max, p.y());
  }
};

// Every vertex of the outline and every point where an arc reaches its circle's extreme in u or v: the points
// that can bound the section or sit on its lowest or highest level.
std::vector<Vec2> extreme_candidates(const Outline& o) {
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i < o.edges.size(); ++i) {
    pts.push_back(o.edges[i].start);
    if (!o.edges[i].arc_center) continue;
    const ArcSpan s = arc_span(o, i);
    for (int q = -4; q <= 8; ++q) {
      const double a = q * core::pi / 2;
      if (a > s.a0 && a < s.a1) pts.push_back(s.center + s.radius * Vec2(std::cos(a), std::sin(a)));
    }
  }
  return pts;
}

Box outline_box(const Outline& o) {
  Box b;
  for (const Vec2& p : extreme_candidates(o)) b.add(p);
  return b;
}

}  // namespace

Polyline Polyline::example() {
  // Lab-mill sized (a 0.25-0.4 m mill): base from u = -12 mm to +12 mm, 14 mm high. The leading face (+u) leans
  // 25 degrees: it rises from (12, 0) to (12 - 14 tan 25 deg, 14) = (5.47, 14) mm; the trailing side is nearly
  // radial (from (-12, 0) to (-11, 10) mm, 5.7 degrees), and a quarter circle of 4 mm radius (bulge
  // tan(22.5 deg)) rounds its top corner. Face angles (chords base corner to top): leading 25 degrees, trailing
  // atan(5 / 14) = 19.65 degrees.
  const double t = std::tan(core::deg_to_rad(25.0)), b = std::tan(core::pi / 8);
  Polyline p;
  p.vertices = {{{-0.012, 0.0}, 0},
                {{0.012, 0.0}, 0},
                {{0.012 - 0.014 * t, 0.014}, 0},
                {{-0.007, 0.014}, b},
                {{-0.011, 0.010}, 0}};
  return p;
}

double Polyline::signed_area_m2() const {
  const std::size_t n = vertices.size();
  double twice = 0, segments = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = vertices[i].p;
    const Vec2& b = vertices[(i + 1) % n].p;
    twice += a.x() * b.y() - a.y() * b.x();
    const double bulge = vertices[i].bulge;
    if (bulge == 0 || !((b - a).norm() > 0)) continue;
    // The circular segment between the chord and the arc, r^2 / 2 (theta - sin theta), on the side the arc turns.
    const BulgeArc arc = bulge_arc(a, b, bulge);
    const double th = std::abs(arc.included);
    segments += std::copysign(0.5 * arc.radius * arc.radius * (th - std::sin(th)), bulge);
  }
  return 0.5 * twice + segments;
}

Outline Polyline::outline() const {
  const std::size_t n = vertices.size();
  // Counter-clockwise: a clockwise drawing runs backwards, each edge with its bulge negated.
  std::vector<PolylineVertex> ccw = vertices;
  if (n >= 3 && clockwise()) {
    for (std::size_t k = 0; k < n; ++k) {
      ccw[k].p = vertices[n - 1 - k].p;
      ccw[k].bulge = -vertices[(2 * n - 2 - k) % n].bulge;
    }
  }
  // Start at the lowest vertex (the leftmost of several), like the built-in profiles' base corner.
  std::size_t start = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (ccw[i].p.y() < ccw[start].p.y() || (ccw[i].p.y() == ccw[start].p.y() && ccw[i].p.x() < ccw[start].p.x()))
      start = i;
  Outline o;
  for (std::size_t k = 0; k < n; ++k) {
    const PolylineVertex& v = ccw[(start + k) % n];
    const Vec2& next = ccw[(start + k + 1) % n].p;
    OutlineEdge e{v.p, std::nullopt};
    if (v.bulge != 0 && (next - v.p).norm() > 0) e.arc_center = bulge_arc(v.p, next, v.bulge).center;
    o.edges.push_back(e);
  }
  return o;
}

double Polyline::total_height_m() const {
  if (vertices.empty()) return 0;
  return outline_box(outline()).v_max;
}

double Polyline::base_width_m() const {
  if (vertices.empty()) return 0;
  const Box b = outline_box(outline());
  return b.u_max - b.u_min;
}

double Polyline::area_m2() const { return std::abs(signed_area_m2()); }

FaceAngles Polyline::face_angles() const {
  if (vertices.size() < 3) return {};
  const Outline o = outline();
  const std::vector<Vec2> pts = extreme_candidates(o);
  const Box box = outline_box(o);
  const double h = box.v_max - box.v_min, tol = 1e-9 * h;
  double base_lead = -std::numeric_limits<double>::infinity(), base_trail = -base_lead;
  double top_lead = base_lead, top_trail = base_trail;
  for (const Vec2& p : pts) {
    if (p.y() <= box.v_min + tol) base_lead = std::max(base_lead, p.x()), base_trail = std::min(base_trail, p.x());
    if (p.y() >= box.v_max - tol) top_lead = std::max(top_lead, p.x()), top_trail = std::min(top_trail, p.x());
  }
  if (!(h > 0)) return {};
  return {std::atan2(base_lead - top_lead, h), std::atan2(top_trail - base_trail, h)};
}

std::vector<ProfileDimension> Polyline::dimensions() const {
  std::vector<ProfileDimension> d;
  d.push_back({"vertex_count", static_cast<double>(vertices.size()), true});
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    char prefix[32];
    std::snprintf(prefix, sizeof prefix, "vertex_%03zu_", i);
    d.push_back({std::string(prefix) + "x_m", vertices[i].p.x()});
    d.push_back({std::string(prefix) + "y_m", vertices[i].p.y()});
    d.push_back({std::string(prefix) + "bulge", vertices[i].bulge});
  }
  return d;
}

std::vector<std::string> Polyline::problems() const {
  std::vector<std::string> out;
  const std::size_t n = vertices.size();
  if (n < 3) {
    out.push_back(problem("polyline_too_few_vertices", "the outline has " + std::to_string(n) +
                                                           " vertices (allowed: at least 3)"));
    return out;
  }
  if (n > max_vertices)
    out.push_back(problem("polyline_too_many_vertices", "the outline has " + std::to_string(n) +
                                                            " vertices (allowed: at most " +
                                                            std::to_string(max_vertices) + ")"));
  for (std::size_t i = 0; i < n; ++i) {
    const PolylineVertex& v = vertices[i];
    if (!(std::isfinite(v.p.x()) && std::isfinite(v.p.y())))
      out.push_back(problem("polyline_vertex_not_finite", vertex_text(i, v.p) + " is not a finite point"));
    if (!(std::isfinite(v.bulge) && std::abs(v.bulge) <= max_abs_bulge))
      out.push_back(problem("polyline_bulge_out_of_range",
                            "the edge from vertex " + std::to_string(i) + " has bulge " + fmt_value(v.bulge) +
                                " (allowed: -1 <= bulge <= 1, at most a half circle; 0 = straight)"));
  }
  if (!out.empty()) return out;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    if ((vertices[j].p - vertices[i].p).norm() <= repeated_vertex_m)
      out.push_back(problem("polyline_repeated_vertex", vertex_text(j, vertices[j].p) + " repeats " +
                                                            (j == 0 ? "the last vertex " + std::to_string(i)
                                                                    : "vertex " + std::to_string(i)) +
                                                            " (allowed: consecutive vertices apart; the outline "
                                                            "closes itself, do not repeat the first vertex)"));
  }
  if (!out.empty()) return out;
  // Simple: the polygon with every arc flattened into chords, tested with CGAL's exact predicates.
  std::vector<Vec2> pts;
  std::vector<int> edge_of;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = vertices[i].p;
    const Vec2& b = vertices[(i + 1) % n].p;
    pts.push_back(a);
    edge_of.push_back(static_cast<int>(i));
    if (vertices[i].bulge == 0) continue;
    const BulgeArc arc = bulge_arc(a, b, vertices[i].bulge);
    for (int k = 1; k < test_chords_per_arc; ++k) {
      const double t = arc.start_angle + arc.included * k / test_chords_per_arc;
      pts.push_back(arc.center + arc.radius * Vec2(std::cos(t), std::sin(t)));
      edge_of.push_back(static_cast<int>(i));
    }
  }
  const auto [e1, e2] = first_self_intersection(pts, edge_of);
  if (e1 >= 0) {
    auto edge = [&](int e) {
      return "edge " + std::to_string(e) + " (vertex " + std::to_string(e) + " to " +
             std::to_string((static_cast<std::size_t>(e) + 1) % n) + ")";
    };
    out.push_back(problem("outline_self_intersects",
                          (e1 == e2 ? edge(e1) + " crosses itself"
                                    : edge(e1) + " crosses or touches " + edge(e2)) +
                              " (allowed: a simple closed outline whose edges meet only at their shared vertices)"));
  }
  if (!out.empty()) return out;
  const double area = signed_area_m2();
  if (!(std::abs(area) > 0)) {
    out.push_back(problem("polyline_zero_area", "the outline encloses no area (all vertices on one line?)"));
    return out;
  }
  // Arcs must bulge out of the bar: the same turning sense as the outline.
  for (std::size_t i = 0; i < n; ++i)
    if (vertices[i].bulge * area < 0)
      out.push_back(problem("polyline_arc_into_bar",
                            "the edge from vertex " + std::to_string(i) + " to vertex " + std::to_string((i + 1) % n) +
                                " has bulge " + fmt_value(vertices[i].bulge) +
                                ", an arc curving into the bar (allowed: arcs that bulge outward, i.e. bulge of the "
                                "outline's own turning sense: > 0 for a counter-clockwise outline, < 0 for a "
                                "clockwise one; or 0)"));
  if (!out.empty()) return out;
  const Outline o = outline();
  const Box box = outline_box(o);
  if (box.v_min > 0) {
    std::size_t low = 0;
    for (std::size_t i = 1; i < n; ++i)
      if (vertices[i].p.y() < vertices[low].p.y()) low = i;
    out.push_back(problem("polyline_off_shell",
                          "the lowest point is at y = " + mm(box.v_min) + " (" + vertex_text(low, vertices[low].p) +
                              "), above the shell (allowed: the lowest point at y <= 0, where the shell is under the "
                              "lifter's centre line x = 0)"));
  }
  if (!(box.v_max > 0))
    out.push_back(problem("polyline_below_shell", "the highest point is at y = " + mm(box.v_max) +
                                                      ": the bar is buried in the shell (allowed: a top at y > 0)"));
  return out;
}

}  // namespace liftopt::geometry
