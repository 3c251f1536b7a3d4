#pragma once
// Independent brute-force references for the geometry tests: they use the full lifter outlines (not the exposed
// pieces the library clips), plain point-segment / point-arc distances over ALL lifters, and a fine scan over z'
// for helical lifters.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.hpp"
#include "geometry/profiles.hpp"

namespace liftopt::geometry::reference {

inline double dist_point_segment(const core::Vec2& p, const core::Vec2& a, const core::Vec2& b) {
  const core::Vec2 d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * d)).norm();
}

// Unsigned distance from p to the region bounded by the outline (0 inside), local frame.
inline double dist_to_outline_region(const Outline& o, const core::Vec2& p) {
  double best = std::numeric_limits<double>::infinity();
  bool inside = false;
  const std::size_t n = o.edges.size();
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec2 a = o.edges[i].start, b = o.edges[(i + 1) % n].start;
    if (!o.edges[i].arc_center) {
      best = std::min(best, dist_point_segment(p, a, b));
      if ((a.y() > p.y()) != (b.y() > p.y()) && a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()) > p.x())
        inside = !inside;
      continue;
    }
    // Arc (CCW about c from a to b): nearest is the radial projection if its angle is on the arc, else an end.
    const core::Vec2 c = *o.edges[i].arc_center;
    const double r = (a - c).norm();
    const double a0 = std::atan2(a.y() - c.y(), a.x() - c.x());
    double a1 = std::atan2(b.y() - c.y(), b.x() - c.x());
    while (a1 <= a0) a1 += 2 * core::pi;
    double ang = std::atan2(p.y() - c.y(), p.x() - c.x());
    while (ang < a0) ang += 2 * core::pi;
    if (ang <= a1) best = std::min(best, std::abs((p - c).norm() - r));
    best = std::min({best, (p - a).norm(), (p - b).norm()});
    // Crossings of the +u ray with the arc.
    const double dy = p.y() - c.y();
    if (std::abs(dy) < r) {
      const double dx = std::sqrt(r * r - dy * dy);
      for (double sx : {dx, -dx}) {
        if (!(c.x() + sx > p.x())) continue;
        double t = std::atan2(dy, sx);
        while (t < a0) t += 2 * core::pi;
        if (t < a1) inside = !inside;
      }
    }
  }
  return inside ? 0.0 : best;
}

// Distance from an open-mill point to the union of all walls, by brute force over every lifter of every row.
inline double brute_force_gap(const MillGeometry& mill, const core::Vec3& p) {
  const double R = mill.radius_m();
  double best = R - std::hypot(p.x(), p.y());
  if (!mill.periodic_axial) best = std::min({best, p.z(), mill.length_m - p.z()});
  for (const LifterLayout& row : mill.lifter_rows) {
    const int n = row.count;
    if (n <= 0) continue;
    const Outline o = profile_outline(row.profile);
    const double k = row.is_helical() ? 2 * core::pi / row.helical_pitch_m : 0;
    auto slice_dist = [&](int j, double zp) {
      const double phi = row.first_lifter_angle_rad + 2 * core::pi * j / n + k * zp;
      const double c = std::cos(phi), s = std::sin(phi);
      const core::Vec2 q(-p.x() * s + p.y() * c, R - (p.x() * c + p.y() * s));
      return dist_to_outline_region(o, q);
    };
    for (int j = 0; j < n; ++j) {
      if (k == 0) {
        best = std::min(best, slice_dist(j, p.z()));
        continue;
      }
      // Scan z' over [z - best, z + best] (nothing farther can beat best), then refine by golden section.
      const double w = best;
      double lo = p.z() - w, hi = p.z() + w;
      if (!mill.periodic_axial) lo = std::max(lo, 0.0), hi = std::min(hi, mill.length_m);
      if (!(lo < hi)) continue;
      auto f = [&](double zp) { return std::hypot(slice_dist(j, zp), p.z() - zp); };
      const int m = 400;
      int bi = 0;
      double bv = f(lo);
      for (int i = 1; i <= m; ++i) {
        const double v = f(lo + (hi - lo) * i / m);
        if (v < bv) bv = v, bi = i;
      }
      double a = lo + (hi - lo) * std::max(0, bi - 1) / m, b = lo + (hi - lo) * std::min(m, bi + 1) / m;
      const double g = (std::sqrt(5.0) - 1) / 2;
      for (int it = 0; it < 80; ++it) {
        const double x1 = b - g * (b - a), x2 = a + g * (b - a);
        if (f(x1) < f(x2))
          b = x2;
        else
          a = x1;
      }
      best = std::min({best, bv, f(0.5 * (a + b))});
    }
  }
  return best;
}

}  // namespace liftopt::geometry::reference
