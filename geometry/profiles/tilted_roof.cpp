#include "geometry/profiles/tilted_roof.hpp"

#include <cmath>

#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;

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

double TiltedRoof::area_m2() const { return width_m * base_height_m + 0.5 * width_m * tilted_height_m; }

// The chord from a base corner to the ridge.
FaceAngles TiltedRoof::face_angles() const {
  const double a = std::atan2(0.5 * width_m, base_height_m + tilted_height_m);
  return {a, a};
}

std::vector<ProfileDimension> TiltedRoof::dimensions() const {
  return {{"base_height_m", base_height_m}, {"tilted_height_m", tilted_height_m}, {"width_m", width_m}};
}

}  // namespace liftopt::geometry
