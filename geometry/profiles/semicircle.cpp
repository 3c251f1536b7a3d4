#include "geometry/profiles/semicircle.hpp"

#include "core/units.hpp"
#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;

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

double Semicircle::area_m2() const { return 0.5 * core::pi * radius_m * radius_m; }

// The chord from a base corner to the top of the arc leans 45 degrees.
FaceAngles Semicircle::face_angles() const { return {core::pi / 4, core::pi / 4}; }

std::vector<ProfileDimension> Semicircle::dimensions() const { return {{"radius_m", radius_m}}; }

}  // namespace liftopt::geometry
