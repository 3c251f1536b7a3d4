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

core::Vec2 outline_centroid_m(const Outline& o) {
  // Green's theorem: A cx = 1/2 closed-integral x^2 dy, A cy = -1/2 closed-integral y^2 dx. A segment a -> b gives
  // (b.y - a.y)(a.x^2 + a.x b.x + b.x^2) / 3 and (b.x - a.x)(a.y^2 + a.y b.y + b.y^2) / 3; an arc x = c.x + r cos t,
  // y = c.y + r sin t gives the integrals of (c.x + r cos t)^2 r cos t and -(c.y + r sin t)^2 r sin t over [a0, a1].
  double x2dy = 0, y2dx = 0;
  const std::size_t n = o.edges.size();
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec2& a = o.edges[i].start;
    const core::Vec2& b = o.edges[(i + 1) % n].start;
    if (!o.edges[i].arc_center) {
      x2dy += (b.y() - a.y()) * (a.x() * a.x() + a.x() * b.x() + b.x() * b.x()) / 3;
      y2dx += (b.x() - a.x()) * (a.y() * a.y() + a.y() * b.y() + b.y() * b.y()) / 3;
      continue;
    }
    const auto [c, r, t0, t1] = arc_span(o, i);
    // Antiderivatives: cos -> sin, cos^2 -> t/2 + sin 2t / 4, cos^3 -> sin - sin^3 / 3 (and the sine ones).
    auto fx = [&, c = c, r = r](double t) {
      const double s = std::sin(t);
      return c.x() * c.x() * r * s + 2 * c.x() * r * r * (t / 2 + std::sin(2 * t) / 4) + r * r * r * (s - s * s * s / 3);
    };
    auto fy = [&, c = c, r = r](double t) {
      const double co = std::cos(t);
      return -(c.y() * c.y() * r * -co + 2 * c.y() * r * r * (t / 2 - std::sin(2 * t) / 4) +
               r * r * r * (-co + co * co * co / 3));
    };
    x2dy += fx(t1) - fx(t0);
    y2dx += fy(t1) - fy(t0);
  }
  const double A = outline_area_m2(o);
  return core::Vec2(0.5 * x2dy / A, -0.5 * y2dx / A);
}

}  // namespace liftopt::geometry
