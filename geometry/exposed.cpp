#include "geometry/exposed.hpp"

#include <algorithm>
#include <cmath>

#include "core/units.hpp"

namespace liftopt::geometry {
namespace {

using core::Vec2;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

struct Interval {
  double lo, hi;
};

// One outline edge resolved into segment or arc form.
struct Edge {
  bool is_arc;
  Vec2 a, b;
  Vec2 c;            // arc centre
  double r = 0;      // arc radius
  double a0 = 0, a1 = 0;  // arc angles, a0 < a1 <= a0 + 2 pi
};

Edge edge_of(const Outline& o, std::size_t i) {
  const std::size_t n = o.edges.size();
  Edge e{};
  e.a = o.edges[i].start;
  e.b = o.edges[(i + 1) % n].start;
  e.is_arc = o.edges[i].arc_center.has_value();
  if (e.is_arc) {
    e.c = *o.edges[i].arc_center;
    e.r = (e.a - e.c).norm();
    e.a0 = std::atan2(e.a.y() - e.c.y(), e.a.x() - e.c.x());
    e.a1 = std::atan2(e.b.y() - e.c.y(), e.b.x() - e.c.x());
    while (e.a1 <= e.a0) e.a1 += 2 * core::pi;
  }
  return e;
}

Vec2 arc_point(const Edge& e, double a) { return e.c + e.r * Vec2(std::cos(a), std::sin(a)); }

// Parameter interval (t in [0, 1] along a -> b) of the segment strictly inside the disc; empty if lo >= hi.
Interval segment_inside(const Vec2& a, const Vec2& b, const Vec2& C, double R) {
  // Through the perpendicular distance of C from the line, so a tangent line (the lifter base) gives exactly
  // one touching point and no exposed length.
  const double len = (b - a).norm();
  if (!(len > 0)) return {1, 0};
  const Vec2 u = (b - a) / len, f = C - a;
  const double foot = f.dot(u), dperp = std::abs(cross(u, f));
  if (dperp >= R) return {1, 0};
  const double half = std::sqrt((R - dperp) * (R + dperp));
  return {std::max(0.0, (foot - half) / len), std::min(1.0, (foot + half) / len)};
}

// Angle intervals (within [a0, a1]) of the arc strictly inside the disc: up to two.
int arc_inside(const Edge& e, const Vec2& C, double R, Interval out[2]) {
  const Vec2 d = e.c - C;
  const double dl = d.norm();
  // |c + r e(a) - C|^2 < R^2  <=>  cos(a - ad) < K.
  if (dl == 0) {
    if (e.r < R) {
      out[0] = {e.a0, e.a1};
      return 1;
    }
    return 0;
  }
  const double K = (R * R - dl * dl - e.r * e.r) / (2 * e.r * dl);
  if (K >= 1) {
    out[0] = {e.a0, e.a1};
    return 1;
  }
  if (K <= -1) return 0;
  const double ad = std::atan2(d.y(), d.x()), w = std::acos(K);
  double lo = ad + w, hi = ad + 2 * core::pi - w;
  while (hi > e.a0) lo -= 2 * core::pi, hi -= 2 * core::pi;
  int n = 0;
  for (int m = 0; m < 4 && n < 2; ++m, lo += 2 * core::pi, hi += 2 * core::pi) {
    const double l = std::max(lo, e.a0), h = std::min(hi, e.a1);
    if (l < h) out[n++] = {l, h};
  }
  return n;
}

Vec2 tangent_at_start(const Edge& e) {
  return e.is_arc ? Vec2(-std::sin(e.a0), std::cos(e.a0)) : Vec2((e.b - e.a).normalized());
}
Vec2 tangent_at_end(const Edge& e) {
  return e.is_arc ? Vec2(-std::sin(e.a1), std::cos(e.a1)) : Vec2((e.b - e.a).normalized());
}

void grow_box(ExposedBoundary& x, const Vec2& p, bool& first) {
  if (first) {
    x.u_min = x.u_max = p.x();
    x.v_min = x.v_max = p.y();
    first = false;
    return;
  }
  x.u_min = std::min(x.u_min, p.x());
  x.u_max = std::max(x.u_max, p.x());
  x.v_min = std::min(x.v_min, p.y());
  x.v_max = std::max(x.v_max, p.y());
}

}  // namespace

ExposedBoundary exposed_boundary(const Outline& outline, double R) {
  ExposedBoundary x;
  const Vec2 C(0, R);
  const std::size_t n = outline.edges.size();
  bool first = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Edge e = edge_of(outline, i);
    if (!e.is_arc) {
      const Interval t = segment_inside(e.a, e.b, C, R);
      // The base line is tangent to the shell circle: rounding may leave a zero-length "exposed" touch point.
      if (!((t.hi - t.lo) * (e.b - e.a).norm() > 1e-12 * R)) continue;
      ExposedPiece p;
      p.is_arc = false;
      p.edge = static_cast<int>(i);
      const double len = (e.b - e.a).norm();
      p.origin = e.a;
      p.dir = (e.b - e.a) / len;
      p.normal = Vec2(p.dir.y(), -p.dir.x());
      p.t0 = t.lo * len;
      p.t1 = t.hi * len;
      p.start = e.a + p.t0 * p.dir;
      p.end = e.a + p.t1 * p.dir;
      p.starts_on_shell = t.lo > 0;
      p.ends_on_shell = t.hi < 1;
      grow_box(x, p.start, first);
      grow_box(x, p.end, first);
      x.pieces.push_back(p);
    } else {
      Interval iv[2];
      const int m = arc_inside(e, C, R, iv);
      for (int k = 0; k < m; ++k) {
        if (!((iv[k].hi - iv[k].lo) * e.r > 1e-12 * R)) continue;
        ExposedPiece p;
        p.is_arc = true;
        p.edge = static_cast<int>(i);
        p.center = e.c;
        p.radius = e.r;
        p.a0 = iv[k].lo;
        p.a1 = iv[k].hi;
        p.start = arc_point(e, p.a0);
        p.end = arc_point(e, p.a1);
        p.starts_on_shell = p.a0 > e.a0;
        p.ends_on_shell = p.a1 < e.a1;
        grow_box(x, p.start, first);
        grow_box(x, p.end, first);
        for (int q = -4; q <= 8; ++q) {  // axis-extreme points of the circle inside the piece
          const double a = q * core::pi / 2;
          if (a > p.a0 && a < p.a1) grow_box(x, arc_point(e, a), first);
        }
        x.pieces.push_back(p);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 p = outline.edges[i].start;
    if (!((p - C).norm() < R)) continue;
    const Edge in = edge_of(outline, (i + n - 1) % n), out = edge_of(outline, i);
    ExposedVertex v;
    v.p = p;
    v.t_in = tangent_at_end(in);
    v.t_out = tangent_at_start(out);
    v.convex = cross(v.t_in, v.t_out) > 0;
    x.vertices.push_back(v);
  }
  // Start the list at a piece that enters the disc, so each chain is contiguous.
  auto it = std::find_if(x.pieces.begin(), x.pieces.end(), [](const ExposedPiece& p) { return p.starts_on_shell; });
  if (it != x.pieces.end()) std::rotate(x.pieces.begin(), it, x.pieces.end());
  x.chain_count = static_cast<int>(
      std::count_if(x.pieces.begin(), x.pieces.end(), [](const ExposedPiece& p) { return p.starts_on_shell; }));
  return x;
}

bool outline_contains(const Outline& outline, const Vec2& q) {
  bool inside = false;
  const std::size_t n = outline.edges.size();
  // Hot in the wall query: walk edges as (i, i + 1) without an integer modulo per edge.
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = outline.edges[i].start;
    const Vec2& b = outline.edges[i + 1 < n ? i + 1 : 0].start;
    if (!outline.edges[i].arc_center) {
      if ((a.y() > q.y()) != (b.y() > q.y())) {
        const double x = a.x() + (q.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
        if (x > q.x()) inside = !inside;
      }
      continue;
    }
    const Edge e = edge_of(outline, i);
    const double dy = q.y() - e.c.y();
    if (std::abs(dy) >= e.r) continue;
    const double dx = std::sqrt(e.r * e.r - dy * dy);
    for (const double sx : {dx, -dx}) {
      if (!(e.c.x() + sx > q.x())) continue;
      double ang = std::atan2(dy, sx);
      while (ang < e.a0) ang += 2 * core::pi;
      if (ang < e.a1) inside = !inside;
    }
  }
  return inside;
}

double outline_disc_intersection_area_m2(const Outline& outline, const Vec2& C, double R) {
  // area(P ∩ D) = ∮_∂P 1/2 min(|X - C|, R)^2 dθ_C: inside the disc the Green integrand 1/2 (X - C) × dX, outside
  // it the sector 1/2 R^2 dθ swept about C.
  auto sector = [&](const Vec2& p, const Vec2& q) {
    const Vec2 a = p - C, b = q - C;
    return 0.5 * R * R * std::atan2(cross(a, b), a.dot(b));
  };
  double area = 0;
  const std::size_t n = outline.edges.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Edge e = edge_of(outline, i);
    if (!e.is_arc) {
      const Interval t = segment_inside(e.a, e.b, C, R);
      const Vec2 d = e.b - e.a;
      if (!(t.lo < t.hi)) {
        area += sector(e.a, e.b);
        continue;
      }
      const Vec2 p0 = e.a + t.lo * d, p1 = e.a + t.hi * d;
      area += sector(e.a, p0) + 0.5 * cross(p0 - C, p1 - C) + sector(p1, e.b);
      continue;
    }
    Interval iv[2];
    const int m = arc_inside(e, C, R, iv);
    // Green integral of an inside sub-arc [lo, hi] relative to C.
    auto green = [&](double lo, double hi) {
      const Vec2 d = e.c - C;
      return 0.5 * (e.r * (d.x() * (std::sin(hi) - std::sin(lo)) - d.y() * (std::cos(hi) - std::cos(lo))) +
                    e.r * e.r * (hi - lo));
    };
    // Outside sub-arcs: swept angle about C, in pieces of at most pi/4 so atan2 never wraps.
    auto outside = [&](double lo, double hi) {
      if (!(hi > lo)) return 0.0;
      const int k = 1 + static_cast<int>((hi - lo) / (core::pi / 4));
      double s = 0;
      for (int j = 0; j < k; ++j)
        s += sector(arc_point(e, lo + (hi - lo) * j / k), arc_point(e, lo + (hi - lo) * (j + 1) / k));
      return s;
    };
    double at = e.a0;
    for (int k = 0; k < m; ++k) {
      area += outside(at, iv[k].lo) + green(iv[k].lo, iv[k].hi);
      at = iv[k].hi;
    }
    area += outside(at, e.a1);
  }
  return area;
}

}  // namespace liftopt::geometry
