#pragma once
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// Isosceles triangle (seed 001): apex at height_m above the middle of the base.
struct Triangular {
  static constexpr std::string_view name = "triangular";
  static constexpr std::string_view description =
      "isosceles triangle, apex height_m above the middle of a base of width_m (seed 001)";
  double height_m = 0, width_m = 0;
  static Triangular example() { return {0.012, 0.020}; }
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const { return height_m; }
  double base_width_m() const { return width_m; }
  double area_m2() const;
  FaceAngles face_angles() const;
  std::vector<ProfileDimension> dimensions() const;
};

}  // namespace liftopt::geometry
