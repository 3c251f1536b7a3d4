#include "geometry/profiles/triangular.hpp"

#include <cmath>

#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;

std::vector<std::string> Triangular::problems() const { return height_width_problems(name, height_m, width_m); }

Outline Triangular::outline() const {
  const double a = width_m / 2;
  return polygon({{-a, 0}, {a, 0}, {0, height_m}});
}

double Triangular::area_m2() const { return 0.5 * width_m * height_m; }

FaceAngles Triangular::face_angles() const {
  const double a = std::atan2(0.5 * width_m, height_m);
  return {a, a};
}

std::vector<ProfileDimension> Triangular::dimensions() const { return {{"height_m", height_m}, {"width_m", width_m}}; }

}  // namespace liftopt::geometry
