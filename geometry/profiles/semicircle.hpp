#pragma once
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// Semicircular (hemispherical) bar (seed 001): a half disc of radius_m, so height = radius, width = 2 radius.
struct Semicircle {
  static constexpr std::string_view name = "semicircle";
  static constexpr std::string_view description =
      "semicircular bar, a half disc of radius_m: height radius_m, base width 2 radius_m (seed 001)";
  double radius_m = 0;
  static Semicircle example() { return {0.010}; }
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const { return radius_m; }
  double base_width_m() const { return 2 * radius_m; }
  double area_m2() const;
  FaceAngles face_angles() const;
  std::vector<ProfileDimension> dimensions() const;
};

}  // namespace liftopt::geometry
