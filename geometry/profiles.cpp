#include "geometry/profiles.hpp"

#include "core/units.hpp"

#include <cmath>
#include <sstream>
#include <type_traits>
#include <utility>

namespace liftopt::geometry {
namespace {

std::string fmt_value(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// Messages read `trapezoidal.top_width_m = 0.03 is out of range (allowed: 0 <= top_width_m <= width_m = 0.02)`,
// so the app can prefix the config key and the user sees field, value and the allowed range.
void require_positive(std::vector<std::string>& p, std::string_view profile, std::string_view field, double x) {
  if (!(std::isfinite(x) && x > 0))
    p.push_back(std::string(profile) + "." + std::string(field) + " = " + fmt_value(x) +
                " is out of range (allowed: a finite length > 0 m)");
}

void require_non_negative(std::vector<std::string>& p, std::string_view profile, std::string_view field, double x) {
  if (!(std::isfinite(x) && x >= 0))
    p.push_back(std::string(profile) + "." + std::string(field) + " = " + fmt_value(x) +
                " is out of range (allowed: a finite length >= 0 m)");
}

// Polygon outline from CCW vertices, dropping repeated vertices (a zero top width or tilted height collapses one).
Outline polygon(std::initializer_list<core::Vec2> pts) {
  Outline o;
  for (const auto& q : pts)
    if (o.edges.empty() || (o.edges.back().start - q).norm() > 0) o.edges.push_back({q, std::nullopt});
  while (o.edges.size() > 1 && (o.edges.back().start - o.edges.front().start).norm() == 0) o.edges.pop_back();
  return o;
}

// Height and base width, the two lengths every polygonal profile has.
std::vector<std::string> height_width_problems(std::string_view profile, double height_m, double width_m) {
  std::vector<std::string> p;
  require_positive(p, profile, "height_m", height_m);
  require_positive(p, profile, "width_m", width_m);
  return p;
}

}  // namespace

std::vector<std::string> Rectangular::problems() const {
  std::vector<std::string> p = height_width_problems(name, height_m, width_m);
  return p;
}

Outline Rectangular::outline() const {
  const double a = width_m / 2;
  return polygon({{-a, 0}, {a, 0}, {a, height_m}, {-a, height_m}});
}

std::vector<std::string> Trapezoidal::problems() const {
  std::vector<std::string> p = height_width_problems(name, height_m, width_m);
  if (!(std::isfinite(top_width_m) && top_width_m >= 0 && top_width_m <= width_m))
    p.push_back(std::string(name) + ".top_width_m = " + fmt_value(top_width_m) +
                " is out of range (allowed: 0 <= top_width_m <= width_m = " + fmt_value(width_m) + ")");
  return p;
}

Outline Trapezoidal::outline() const {
  const double a = width_m / 2, b = top_width_m / 2;
  return polygon({{-a, 0}, {a, 0}, {b, height_m}, {-b, height_m}});
}

std::vector<std::string> Triangular::problems() const {
  std::vector<std::string> p = height_width_problems(name, height_m, width_m);
  return p;
}

Outline Triangular::outline() const {
  const double a = width_m / 2;
  return polygon({{-a, 0}, {a, 0}, {0, height_m}});
}

std::vector<std::string> Ladder::problems() const {
  std::vector<std::string> p = height_width_problems(name, height_m, width_m);
  // More than 100 steps is a saw blade, not a liner; it would also make every wall query slow.
  if (step_count < 1 || step_count > 100)
    p.push_back(std::string(name) + ".step_count = " + std::to_string(step_count) +
                " is out of range (allowed: an integer from 1 to 100)");
  return p;
}

Outline Ladder::outline() const {
  // Step k (1..n) spans u in [x_{k-1}, x_k] with its top at k h / n: full height at the leading (+u) face.
  const int n = step_count < 1 ? 1 : step_count;
  const double a = width_m / 2, dx = width_m / n, dy = height_m / n;
  Outline o;
  o.edges.push_back({{-a, 0}, std::nullopt});
  o.edges.push_back({{a, 0}, std::nullopt});
  o.edges.push_back({{a, height_m}, std::nullopt});
  for (int k = n; k >= 2; --k) {
    const double x = -a + (k - 1) * dx;
    o.edges.push_back({{x, k * dy}, std::nullopt});
    o.edges.push_back({{x, (k - 1) * dy}, std::nullopt});
  }
  o.edges.push_back({{-a, dy}, std::nullopt});
  return o;
}

std::vector<std::string> Semicircle::problems() const {
  std::vector<std::string> p;
  require_positive(p, name, "radius_m", radius_m);
  return p;
}

Outline Semicircle::outline() const {
  // The base segment, then the exact CCW half circle about the base midpoint back to the start.
  Outline o;
  o.edges.push_back({{-radius_m, 0}, std::nullopt});
  o.edges.push_back({{radius_m, 0}, core::Vec2(0, 0)});
  return o;
}

std::vector<std::string> TiltedRoof::problems() const {
  std::vector<std::string> p;
  require_non_negative(p, name, "base_height_m", base_height_m);
  require_non_negative(p, name, "tilted_height_m", tilted_height_m);
  require_positive(p, name, "width_m", width_m);
  if (std::isfinite(base_height_m) && std::isfinite(tilted_height_m) && base_height_m >= 0 &&
      tilted_height_m >= 0 && !(base_height_m + tilted_height_m > 0))
    p.push_back(std::string(name) + ": base_height_m + tilted_height_m = " +
                fmt_value(base_height_m + tilted_height_m) + " is out of range (allowed: > 0 m)");
  return p;
}

Outline TiltedRoof::outline() const {
  const double a = width_m / 2, hb = base_height_m;
  return polygon({{-a, 0}, {a, 0}, {a, hb}, {0, hb + tilted_height_m}, {-a, hb}});
}

std::vector<std::string_view> profile_names() {
  std::vector<std::string_view> names;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (names.push_back(std::variant_alternative_t<I, LifterProfile>::name), ...);
  }(std::make_index_sequence<std::variant_size_v<LifterProfile>>{});
  return names;
}

std::string_view profile_name(const LifterProfile& p) {
  return std::visit([](const auto& x) { return std::remove_cvref_t<decltype(x)>::name; }, p);
}

double profile_height_m(const LifterProfile& p) {
  struct V {
    double operator()(const Rectangular& x) const { return x.height_m; }
    double operator()(const Trapezoidal& x) const { return x.height_m; }
    double operator()(const Triangular& x) const { return x.height_m; }
    double operator()(const Ladder& x) const { return x.height_m; }
    double operator()(const Semicircle& x) const { return x.radius_m; }
    double operator()(const TiltedRoof& x) const { return x.base_height_m + x.tilted_height_m; }
  };
  return std::visit(V{}, p);
}

double profile_width_m(const LifterProfile& p) {
  return std::visit(
      [](const auto& x) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(x)>, Semicircle>)
          return 2 * x.radius_m;
        else
          return x.width_m;
      },
      p);
}

double profile_area_m2(const LifterProfile& p) {
  struct V {
    double operator()(const Rectangular& x) const { return x.height_m * x.width_m; }
    double operator()(const Trapezoidal& x) const { return 0.5 * (x.width_m + x.top_width_m) * x.height_m; }
    double operator()(const Triangular& x) const { return 0.5 * x.width_m * x.height_m; }
    // Steps of width w/n and heights h/n, 2h/n, ..., h: w h (n + 1) / (2 n).
    double operator()(const Ladder& x) const {
      const int n = x.step_count < 1 ? 1 : x.step_count;
      return x.width_m * x.height_m * (n + 1) / (2.0 * n);
    }
    double operator()(const Semicircle& x) const { return 0.5 * core::pi * x.radius_m * x.radius_m; }
    double operator()(const TiltedRoof& x) const {
      return x.width_m * x.base_height_m + 0.5 * x.width_m * x.tilted_height_m;
    }
  };
  return std::visit(V{}, p);
}

Outline profile_outline(const LifterProfile& p) {
  return std::visit([](const auto& x) { return x.outline(); }, p);
}

std::vector<std::string> profile_problems(const LifterProfile& p) {
  return std::visit([](const auto& x) { return x.problems(); }, p);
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
