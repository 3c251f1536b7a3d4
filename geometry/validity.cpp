// The only translation unit that includes CGAL (compile time on 2 cores).
#include "geometry/validity.hpp"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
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

// The angular half-extent of a placed section about its centre line, seen from the mill axis: no two lifters whose
// extents do not meet can overlap (the section lies in the wedge its vertices span; pi when it reaches the axis).
double half_extent_rad(const std::vector<core::Vec2>& local, double R) {
  double h = 0;
  for (const auto& q : local) {
    if (!(R - q.y() > 0)) return core::pi;
    h = std::max(h, std::abs(std::atan2(q.x(), R - q.y())));
  }
  return h;
}

// The angle from a to b, folded into (-pi, pi].
double angle_between(double a, double b) { return std::remainder(b - a, 2 * core::pi); }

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
  bool dims_ok = true;
  if (!(std::isfinite(mill.diameter_m) && mill.diameter_m > 0)) {
    error("mill_dimension", "diameter_m = " + num(mill.diameter_m) + " is out of range (allowed: a finite length > 0 m)");
    dims_ok = false;
  }
  if (!(std::isfinite(mill.length_m) && mill.length_m > 0)) {
    error("mill_dimension", "length_m = " + num(mill.length_m) + " is out of range (allowed: a finite length > 0 m)");
    dims_ok = false;
  }
  auto height_fraction = [&](std::size_t row) {
    return row < lim.row_max_height_fraction.size() ? lim.row_max_height_fraction[row] : lim.max_height_fraction;
  };
  for (std::size_t i = 0; i < mill.lifter_rows.size(); ++i) {
    const double f = height_fraction(i);
    if (!(f > 0 && f <= 1)) {
      error("limits_invalid", "max_height_fraction = " + num(f) + " is out of range (allowed: 0 < f <= 1)");
      dims_ok = false;
      break;
    }
  }
  if (mill.lifter_rows.empty() && !(lim.max_height_fraction > 0 && lim.max_height_fraction <= 1)) {
    error("limits_invalid", "max_height_fraction = " + num(lim.max_height_fraction) + " is out of range (allowed: 0 < f <= 1)");
    dims_ok = false;
  }
  const int total = mill.lifter_count();
  for (const LifterLayout& L : mill.lifter_rows) {
    const std::string key = L.key_prefix();
    if (L.count < 0 || L.count > lim.max_lifter_count) {
      error("count_out_of_range", key + "count = " + std::to_string(L.count) + " is out of range (allowed: 0 to " +
                                      std::to_string(lim.max_lifter_count) + ")");
      dims_ok = false;
    }
    if (!(L.density_kg_m3 >= 0))
      error("density_negative", key + "density_kg_m3 = " + num(L.density_kg_m3) + " is out of range (allowed: >= 0; 0 = unknown)");
    if (!std::isfinite(L.first_lifter_angle_rad)) {
      error("first_angle_invalid", key + "first_lifter_angle_rad = " + num(L.first_lifter_angle_rad) +
                                       " is out of range (allowed: a finite angle)");
      dims_ok = false;
    }
    if (std::isnan(L.helical_pitch_m) || L.helical_pitch_m == 0) {
      error("helical_pitch_invalid", key + "helical_pitch_m = " + num(L.helical_pitch_m) +
                                         " is out of range (allowed: any nonzero length; +inf = straight bars)");
      dims_ok = false;
    }
  }
  if (total > lim.max_lifter_count && dims_ok) {
    error("count_out_of_range", "the rows hold " + std::to_string(total) + " lifters in all (allowed: 0 to " +
                                    std::to_string(lim.max_lifter_count) + ")");
    dims_ok = false;
  }
  const double d_ball = lim.max_ball_diameter_m;
  if (!(std::isfinite(d_ball) && d_ball >= 0)) {
    error("ball_diameter_invalid", "max_ball_diameter_m = " + num(d_ball) + " is out of range (allowed: >= 0; 0 = unknown)");
    dims_ok = false;
  }
  if (total == 0 || !dims_ok) return v;

  bool rows_ok = true;
  for (const LifterLayout& L : mill.lifter_rows) {
    if (L.count == 0) continue;
    const auto problems = profile_problems(L.profile);
    for (const auto& p : problems) error(profile_problem_rule(p), L.key_prefix() + p);
    rows_ok = rows_ok && problems.empty();
  }
  if (!rows_ok) return v;

  const double R = mill.radius_m();
  const bool several = mill.lifter_rows.size() > 1;
  double h_max = 0;
  struct RowShape {
    std::vector<core::Vec2> local;
    double half_extent = 0;
  };
  std::vector<RowShape> shapes(mill.lifter_rows.size());
  for (std::size_t i = 0; i < mill.lifter_rows.size(); ++i) {
    const LifterLayout& L = mill.lifter_rows[i];
    if (L.count == 0) continue;
    // A row of several says which row a finding is about.
    const std::string row = several ? "row '" + L.shown_name() + "': " : "";
    const std::string key = L.key_prefix();
    const double h = profile_height_m(L.profile), frac = height_fraction(i);
    h_max = std::max(h_max, h);
    if (h > frac * R)
      error("lifter_too_tall", row + "lifter height " + num(h) + " m is more than max_height_fraction = " +
                                   num(frac) + " of the shell radius " + num(R) + " m (allowed: <= " +
                                   num(frac * R) + " m)");
    const Outline o = profile_outline(L.profile);
    const ExposedBoundary ex = exposed_boundary(o, R);
    // Every profile has positive height over its base midpoint, where the base touches the shell, so it always
    // shows above the shell (chain_count >= 1); a wide flat ladder can show in several separate pieces.
    if (ex.chain_count != 1)
      error("lifter_exposed_in_pieces", row + std::string(profile_name(L.profile)) + " lifter rises above the shell in " +
                                            std::to_string(ex.chain_count) +
                                            " separate pieces (too wide and flat for the shell radius " + num(R) +
                                            " m; allowed: one piece)");
    if (L.is_helical() && d_ball > 0) {
      // The wall query finds each helical feature's nearest slice by Newton's method on f(s) = D(s)^2 + s^2, which
      // has f'' >= 2 (1 - |D| k^2 R); it is unimodal for every ball (|D| up to its diameter) when k^2 R d < 1.
      const double k = 2 * core::pi / L.helical_pitch_m;
      if (k * k * R * d_ball >= 1)
        warning("helical_pitch_too_short",
                key + "helical_pitch_m = " + num(L.helical_pitch_m) + " m twists so fast that (2 pi / pitch)^2 R d = " +
                    num(k * k * R * d_ball) + " >= 1 for the ball diameter " + num(d_ball) +
                    " m: wall distances may pick a local minimum (allowed: |pitch| > " +
                    num(2 * core::pi * std::sqrt(R * d_ball)) + " m)");
    }
    if (L.is_helical() && mill.periodic_axial) {
      // The DEM wraps z at L; the bars line up across that seam only if the slice holds whole turns.
      const double turns = mill.length_m / L.helical_pitch_m;
      if (std::abs(turns - std::round(turns)) > 1e-9)
        warning("helical_periodic_mismatch",
                row + "a periodic slice of length_m = " + num(mill.length_m) + " m holds " + num(turns) +
                    " turns of helical_pitch_m = " + num(L.helical_pitch_m) +
                    " m: the bars jump by " + num(360 * (turns - std::floor(turns))) +
                    " deg where z wraps (allowed without warning: a whole number of turns)");
    }
    shapes[i].local = polygon_points(o);
    shapes[i].half_extent = half_extent_rad(shapes[i].local, R);
    if (L.count >= 2) {
      // Neighbours are the nearest pair: if they do not meet, no two lifters of the row do.
      const double step = 2 * core::pi / L.count;
      const Polygon a = placed(shapes[i].local, R, L.first_lifter_angle_rad),
                    b = placed(shapes[i].local, R, L.first_lifter_angle_rad + step);
      if (exposed_parts_overlap(a, b, R)) {
        MillGeometry alone = mill;
        alone.lifter_rows = {L};
        const MillProperties mp = mill_properties(alone);
        error("lifters_overlap", row + std::to_string(L.count) + " " + std::string(profile_name(L.profile)) +
                                     " lifters of width " + num(profile_width_m(L.profile)) + " m and height " + num(h) +
                                     " m overlap their neighbours inside the shell of radius " + num(R) +
                                     " m (bare shell between them " + num(mp.gap_at_shell_m) +
                                     " m; allowed: lifters that do not touch)");
      }
    }
  }
  // Rows against each other. Bars of different pitch twist at different rates, so they cross somewhere along
  // the mill however they sit at z = 0: the rows must share one pitch (straight rows all have +inf).
  const LifterLayout* pitch_row = nullptr;
  bool pitch_ok = true;
  for (const LifterLayout& L : mill.lifter_rows) {
    if (L.count == 0) continue;
    if (!pitch_row) {
      pitch_row = &L;
    } else if (L.helical_pitch_m != pitch_row->helical_pitch_m) {
      error("lifter_rows_pitch_mismatch", "rows '" + pitch_row->shown_name() + "' (helical_pitch_m = " +
                                              num(pitch_row->helical_pitch_m) + " m) and '" + L.shown_name() +
                                              "' (helical_pitch_m = " + num(L.helical_pitch_m) +
                                              " m) twist at different rates and would cross along the mill (allowed: "
                                              "one pitch for every row)");
      pitch_ok = false;
    }
  }
  for (std::size_t a = 0; pitch_ok && a < mill.lifter_rows.size(); ++a)
    for (std::size_t b = a + 1; b < mill.lifter_rows.size(); ++b) {
      const LifterLayout &A = mill.lifter_rows[a], &B = mill.lifter_rows[b];
      if (A.count == 0 || B.count == 0) continue;
      const double reach = shapes[a].half_extent + shapes[b].half_extent;
      // Only pairs whose angular extents meet are intersected exactly (a few per lifter, not count^2).
      bool reported = false;
      for (int i = 0; i < A.count && !reported; ++i) {
        const double pa = A.first_lifter_angle_rad + i * (2 * core::pi / A.count);
        for (int j = 0; j < B.count && !reported; ++j) {
          const double pb = B.first_lifter_angle_rad + j * (2 * core::pi / B.count);
          if (std::abs(angle_between(pa, pb)) > reach) continue;
          if (!exposed_parts_overlap(placed(shapes[a].local, R, pa), placed(shapes[b].local, R, pb), R)) continue;
          error("lifter_rows_overlap",
                "lifter " + std::to_string(i + 1) + " of row '" + A.shown_name() + "' (" + std::string(profile_name(A.profile)) +
                    ", at " + num(pa * 180 / core::pi) + " deg) and lifter " + std::to_string(j + 1) + " of row '" +
                    B.shown_name() + "' (" + std::string(profile_name(B.profile)) + ", at " + num(pb * 180 / core::pi) +
                    " deg) overlap inside the shell of radius " + num(R) +
                    " m (allowed: rows whose lifters do not touch; offset the rows by first_lifter_angle_deg)");
          reported = true;
        }
      }
    }
  if (d_ball > 0) {
    const MillProperties mp = mill_properties(mill);
    if (mp.gap_chord_at_shell_m < d_ball) {
      std::string between;
      if (several && mp.gap_row_before >= 0)
        between = " (between rows '" + mill.lifter_rows[mp.gap_row_before].shown_name() + "' and '" +
                  mill.lifter_rows[mp.gap_row_after].shown_name() + "')";
      warning("gap_smaller_than_ball", "the bare shell between neighbouring lifters" + between + " is " +
                                           num(mp.gap_chord_at_shell_m) + " m wide (chord), less than the ball diameter " +
                                           num(d_ball) + " m: balls cannot reach the shell between lifters");
    }
    if (d_ball >= 2 * (R - h_max))
      warning("ball_too_large", "ball diameter " + num(d_ball) + " m does not fit inside the lifter tips' circle of diameter " +
                                    num(2 * (R - h_max)) + " m");
  }
  return v;
}

}  // namespace liftopt::geometry
