#pragma once
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// Seed 000's "quadratic cubic base with two tilted parts": a rectangular base of base_height_m, topped by a
/// symmetric roof (two tilted faces) rising tilted_height_m to a ridge over the middle.
struct TiltedRoof {
  static constexpr std::string_view name = "tilted_roof";
  static constexpr std::string_view description =
      "rectangular base of base_height_m and width_m under a symmetric roof rising tilted_height_m to a ridge "
      "(seed 000)";
  double base_height_m = 0, tilted_height_m = 0, width_m = 0;
  static TiltedRoof example() { return {0.006, 0.006, 0.020}; }
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const { return base_height_m + tilted_height_m; }
  double base_width_m() const { return width_m; }
  double area_m2() const;
  FaceAngles face_angles() const;
  std::vector<ProfileDimension> dimensions() const;
};

}  // namespace liftopt::geometry
