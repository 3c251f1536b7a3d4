#include "geometry/profiles/common.hpp"

#include <cmath>
#include <sstream>

namespace liftopt::geometry::profile_detail {

std::string fmt_value(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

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

std::vector<std::string> height_width_problems(std::string_view profile, double height_m, double width_m) {
  std::vector<std::string> p;
  require_positive(p, profile, "height_m", height_m);
  require_positive(p, profile, "width_m", width_m);
  return p;
}

Outline polygon(std::initializer_list<core::Vec2> pts) {
  Outline o;
  for (const auto& q : pts)
    if (o.edges.empty() || (o.edges.back().start - q).norm() > 0) o.edges.push_back({q, std::nullopt});
  while (o.edges.size() > 1 && (o.edges.back().start - o.edges.front().start).norm() == 0) o.edges.pop_back();
  return o;
}

}  // namespace liftopt::geometry::profile_detail
