#include "geometry/outline.hpp"

#include <cmath>

#include "core/units.hpp"

namespace liftopt::geometry {

ArcSpan arc_span(const Outline& o, std::size_t i) {
  const core::Vec2& a = o.edges[i].start;
  const core::Vec2& b = o.edges[(i + 1) % o.edges.size()].start;
  ArcSpan s;
  s.center = *o.edges[i].arc_center;
  const core::Vec2& c = s.center;
  s.radius = (a - c).norm();
  s.a0 = std::atan2(a.y() - c.y(), a.x() - c.x());
  s.a1 = std::atan2(b.y() - c.y(), b.x() - c.x());
  while (s.a1 <= s.a0) s.a1 += 2 * core::pi;
  return s;
}

double outline_area_m2(const Outline& o) {
  // Green's theorem, A = 1/2 sum (x dy - y dx); an arc from angle a to b about c contributes
  // 1/2 [ r (c.x (sin b - sin a) - c.y (cos b - cos a)) + r^2 (b - a) ].
  double twice = 0;
  const std::size_t n = o.edges.size();
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec2& a = o.edges[i].start;
    const core::Vec2& b = o.edges[(i + 1) % n].start;
    if (!o.edges[i].arc_center) {
      twice += a.x() * b.y() - a.y() * b.x();
      continue;
    }
    const auto [c, r, a0, a1] = arc_span(o, i);
    twice += r * (c.x() * (std::sin(a1) - std::sin(a0)) - c.y() * (std::cos(a1) - std::cos(a0))) +
             r * r * (a1 - a0);
  }
  return 0.5 * twice;
}

}  // namespace liftopt::geometry
