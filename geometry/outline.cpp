#include "geometry/outline.hpp"

#include <cmath>

#include "core/units.hpp"

namespace liftopt::geometry {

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
    const core::Vec2 c = *o.edges[i].arc_center;
    const double r = (a - c).norm();
    const double a0 = std::atan2(a.y() - c.y(), a.x() - c.x());
    double a1 = std::atan2(b.y() - c.y(), b.x() - c.x());
    while (a1 <= a0) a1 += 2 * core::pi;
    twice += r * (c.x() * (std::sin(a1) - std::sin(a0)) - c.y() * (std::cos(a1) - std::cos(a0))) +
             r * r * (a1 - a0);
  }
  return 0.5 * twice;
}

}  // namespace liftopt::geometry
