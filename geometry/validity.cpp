// The only translation unit that includes CGAL (compile time on 2 cores).
#include "geometry/validity.hpp"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <array>
#include <cmath>
#include <iterator>
#include <sstream>

#include "core/units.hpp"
#include "geometry/exposed.hpp"
#include "geometry/properties.hpp"

namespace liftopt::geometry {
namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = K::Point_2;
using Polygon = CGAL::Polygon_2<K>;
using PolygonWithHoles = CGAL::Polygon_with_holes_2<K>;

std::string num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// Number of chords replacing an arc in the overlap test; the polygon circumscribes the arc (its vertices sit at
// r / cos(delta / 2)), so it contains the true section and the test can only err towards reporting an overlap.
constexpr int arc_segments = 64;

// The lifter section as a polygon in local coordinates; arcs circumscribed.
std::vector<core::Vec2> polygon_points(const Outline& o) {
  std::vector<core::Vec2> pts;
  const std::size_t n = o.edges.size();
  for (std::size_t i = 0; i < n; ++i) {
    pts.push_back(o.edges[i].start);
    if (!o.edges[i].arc_center) continue;
    const auto [c, r, a0, a1] = arc_span(o, i);
    const double d = (a1 - a0) / arc_segments, rc = r / std::cos(d / 2);
    // Tangent-line corners between the end points: the polygon hugs the arc from outside.
    for (int k = 0; k < arc_segments; ++k) {
      const double t = a0 + (k + 0.5) * d;
      pts.push_back(c + rc * core::Vec2(std::cos(t), std::sin(t)));
    }
  }
  return pts;
}

Polygon placed(const std::vector<core::Vec2>& local, double R, double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  Polygon p;
  for (const auto& q : local) {
    const double r = R - q.y();
    p.push_back(Point(r * c - q.x() * s, r * s + q.x() * c));
  }
  if (p.is_clockwise_oriented()) p.reverse_orientation();
  return p;
}

// True when the two placed sections share points strictly inside the shell circle (their buried bases may meet
// in the shell steel without harm).
bool exposed_parts_overlap(const Polygon& a, const Polygon& b, double R) {
  if (!CGAL::do_intersect(a, b)) return false;
  std::vector<PolygonWithHoles> common;
  CGAL::intersection(a, b, std::back_inserter(common));
  const Point origin(0, 0);
  const K::FT R2 = K::FT(R) * K::FT(R);
  for (const auto& pwh : common) {
    const Polygon& outer = pwh.outer_boundary();
    if (outer.bounded_side(origin) != CGAL::ON_UNBOUNDED_SIDE) return true;
    for (auto e = outer.edges_begin(); e != outer.edges_end(); ++e)
      if (CGAL::squared_distance(origin, *e) < R2) return true;
  }
  return false;
}

// The rule a profile problem names ("polyline: [outline_self_intersects] ..."), or degenerate_dimension for the
// built-in profiles' plain dimension problems.
std::string profile_problem_rule(const std::string& problem) {
  const auto open = problem.find(": [");
  if (open == std::string::npos) return "degenerate_dimension";
  const auto close = problem.find(']', open);
  if (close == std::string::npos) return "degenerate_dimension";
  return problem.substr(open + 3, close - open - 3);
}

}  // namespace

std::pair<int, int> first_self_intersection(const std::vector<core::Vec2>& pts, const std::vector<int>& edge_of) {
  // Exact predicates on the double coordinates: a touch is a touch, however close to a crossing.
  using KI = CGAL::Exact_predicates_inexact_constructions_kernel;
  using P = KI::Point_2;
  using S = KI::Segment_2;
  const std::size_t m = pts.size();
  if (m < 3) return {-1, -1};
  std::vector<S> seg;
  std::vector<std::array<double, 4>> box;  // u_min, u_max, v_min, v_max: most pairs are apart
  for (std::size_t i = 0; i < m; ++i) {
    const core::Vec2 &a = pts[i], &b = pts[(i + 1) % m];
    seg.emplace_back(P(a.x(), a.y()), P(b.x(), b.y()));
    box.push_back({std::min(a.x(), b.x()), std::max(a.x(), b.x()), std::min(a.y(), b.y()), std::max(a.y(), b.y())});
  }
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j) {
      if (box[i][1] < box[j][0] || box[j][1] < box[i][0] || box[i][3] < box[j][2] || box[j][3] < box[i][2]) continue;
      const bool adjacent = j == i + 1 || (i == 0 && j == m - 1);
      if (adjacent) {
        // Neighbours share an end point; they go wrong only by folding back along each other.
        const S& first = j == i + 1 ? seg[i] : seg[j];
        const S& second = j == i + 1 ? seg[j] : seg[i];
        if (CGAL::collinear(first.source(), first.target(), second.target()) &&
            (first.target() - first.source()) * (second.target() - second.source()) < 0)
          return {edge_of[i], edge_of[j]};
        continue;
      }
      if (CGAL::do_intersect(seg[i], seg[j])) return {edge_of[i], edge_of[j]};
    }
  return {-1, -1};
}

Verdict check_validity(const MillGeometry& mill, const ValidityLimits& lim) {
  Verdict v;
  auto error = [&](std::string rule, std::string msg) {
    v.findings.push_back({Severity::error, std::move(rule), std::move(msg)});
  };
  auto warning = [&](std::string rule, std::string msg) {
    v.findings.push_back({Severity::warning, std::move(rule), std::move(msg)});
  };
  const auto& L = mill.lifters;
  bool dims_ok = true;
  if (!(std::isfinite(mill.diameter_m) && mill.diameter_m > 0)) {
    error("mill_dimension", "diameter_m = " + num(mill.diameter_m) + " is out of range (allowed: a finite length > 0 m)");
    dims_ok = false;
  }
  if (!(std::isfinite(mill.length_m) && mill.length_m > 0)) {
    error("mill_dimension", "length_m = " + num(mill.length_m) + " is out of range (allowed: a finite length > 0 m)");
    dims_ok = false;
  }
  if (!(lim.max_height_fraction > 0 && lim.max_height_fraction <= 1)) {
    error("limits_invalid", "max_height_fraction = " + num(lim.max_height_fraction) + " is out of range (allowed: 0 < f <= 1)");
    dims_ok = false;
  }
  if (L.count < 0 || L.count > lim.max_lifter_count) {
    error("count_out_of_range", "lifters.count = " + std::to_string(L.count) + " is out of range (allowed: 0 to " +
                                    std::to_string(lim.max_lifter_count) + ")");
    dims_ok = false;
  }
  if (!(L.density_kg_m3 >= 0))
    error("density_negative", "lifters.density_kg_m3 = " + num(L.density_kg_m3) + " is out of range (allowed: >= 0; 0 = unknown)");
  if (!std::isfinite(L.first_lifter_angle_rad)) {
    error("first_angle_invalid", "lifters.first_lifter_angle_rad = " + num(L.first_lifter_angle_rad) +
                                     " is out of range (allowed: a finite angle)");
    dims_ok = false;
  }
  if (std::isnan(L.helical_pitch_m) || L.helical_pitch_m == 0) {
    error("helical_pitch_invalid", "lifters.helical_pitch_m = " + num(L.helical_pitch_m) +
                                       " is out of range (allowed: any nonzero length; +inf = straight bars)");
    dims_ok = false;
  }
  const double d_ball = lim.max_ball_diameter_m;
  if (!(std::isfinite(d_ball) && d_ball >= 0)) {
    error("ball_diameter_invalid", "max_ball_diameter_m = " + num(d_ball) + " is out of range (allowed: >= 0; 0 = unknown)");
    dims_ok = false;
  }
  if (L.count == 0 || !dims_ok) return v;

  const auto problems = profile_problems(L.profile);
  for (const auto& p : problems) error(profile_problem_rule(p), "lifters." + p);
  if (!problems.empty()) return v;

  const double R = mill.radius_m(), h = profile_height_m(L.profile);
  if (h > lim.max_height_fraction * R)
    error("lifter_too_tall", "lifter height " + num(h) + " m is more than max_height_fraction = " +
                                 num(lim.max_height_fraction) + " of the shell radius " + num(R) + " m (allowed: <= " +
                                 num(lim.max_height_fraction * R) + " m)");
  const Outline o = profile_outline(L.profile);
  const ExposedBoundary ex = exposed_boundary(o, R);
  // Every profile has positive height over its base midpoint, where the base touches the shell, so it always
  // shows above the shell (chain_count >= 1); a wide flat ladder can show in several separate pieces.
  if (ex.chain_count != 1)
    error("lifter_exposed_in_pieces", std::string(profile_name(L.profile)) + " lifter rises above the shell in " +
                                          std::to_string(ex.chain_count) +
                                          " separate pieces (too wide and flat for the shell radius " + num(R) +
                                          " m; allowed: one piece)");
  if (L.is_helical() && d_ball > 0) {
    // The wall query finds each helical feature's nearest slice by Newton's method on f(s) = D(s)^2 + s^2, which
    // has f'' >= 2 (1 - |D| k^2 R); it is unimodal for every ball (|D| up to its diameter) when k^2 R d < 1.
    const double k = 2 * core::pi / L.helical_pitch_m;
    if (k * k * R * d_ball >= 1)
      warning("helical_pitch_too_short",
              "lifters.helical_pitch_m = " + num(L.helical_pitch_m) + " m twists so fast that (2 pi / pitch)^2 R d = " +
                  num(k * k * R * d_ball) + " >= 1 for the ball diameter " + num(d_ball) +
                  " m: wall distances may pick a local minimum (allowed: |pitch| > " +
                  num(2 * core::pi * std::sqrt(R * d_ball)) + " m)");
  }
  if (L.is_helical() && mill.periodic_axial) {
    // The DEM wraps z at L; the bars line up across that seam only if the slice holds whole turns.
    const double turns = mill.length_m / L.helical_pitch_m;
    if (std::abs(turns - std::round(turns)) > 1e-9)
      warning("helical_periodic_mismatch",
              "a periodic slice of length_m = " + num(mill.length_m) + " m holds " + num(turns) +
                  " turns of helical_pitch_m = " + num(L.helical_pitch_m) +
                  " m: the bars jump by " + num(360 * (turns - std::floor(turns))) +
                  " deg where z wraps (allowed without warning: a whole number of turns)");
  }
  if (L.count >= 2) {
    // Neighbours are the nearest pair: if they do not meet, no two lifters do.
    const auto local = polygon_points(o);
    const double step = 2 * core::pi / L.count;
    const Polygon a = placed(local, R, L.first_lifter_angle_rad), b = placed(local, R, L.first_lifter_angle_rad + step);
    if (exposed_parts_overlap(a, b, R)) {
      const MillProperties mp = mill_properties(mill);
      error("lifters_overlap", std::to_string(L.count) + " " + std::string(profile_name(L.profile)) +
                                   " lifters of width " + num(profile_width_m(L.profile)) + " m and height " + num(h) +
                                   " m overlap their neighbours inside the shell of radius " + num(R) +
                                   " m (bare shell between them " + num(mp.gap_at_shell_m) +
                                   " m; allowed: lifters that do not touch)");
    }
  }
  if (d_ball > 0) {
    const MillProperties mp = mill_properties(mill);
    if (L.count >= 1 && mp.gap_chord_at_shell_m < d_ball)
      warning("gap_smaller_than_ball", "the bare shell between neighbouring lifters is " +
                                           num(mp.gap_chord_at_shell_m) + " m wide (chord), less than the ball diameter " +
                                           num(d_ball) + " m: balls cannot reach the shell between lifters");
    if (d_ball >= 2 * (R - h))
      warning("ball_too_large", "ball diameter " + num(d_ball) + " m does not fit inside the lifter tips' circle of diameter " +
                                    num(2 * (R - h)) + " m");
  }
  return v;
}

}  // namespace liftopt::geometry
