#include "geometry/profiles/rectangular.hpp"

#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;

std::vector<std::string> Rectangular::problems() const { return height_width_problems(name, height_m, width_m); }

Outline Rectangular::outline() const {
  const double a = width_m / 2;
  return polygon({{-a, 0}, {a, 0}, {a, height_m}, {-a, height_m}});
}

double Rectangular::area_m2() const { return height_m * width_m; }

FaceAngles Rectangular::face_angles() const { return {0, 0}; }

std::vector<ProfileDimension> Rectangular::dimensions() const { return {{"height_m", height_m}, {"width_m", width_m}}; }

}  // namespace liftopt::geometry
