#include "geometry/profiles/trapezoidal.hpp"

#include <cmath>

#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;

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

double Trapezoidal::area_m2() const { return 0.5 * (width_m + top_width_m) * height_m; }

FaceAngles Trapezoidal::face_angles() const {
  const double a = std::atan2(0.5 * (width_m - top_width_m), height_m);
  return {a, a};
}

std::vector<ProfileDimension> Trapezoidal::dimensions() const {
  return {{"height_m", height_m}, {"width_m", width_m}, {"top_width_m", top_width_m}};
}

}  // namespace liftopt::geometry
