#pragma once
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// Rectangular bar, seeds 000 and 001.
struct Rectangular {
  static constexpr std::string_view name = "rectangular";
  static constexpr std::string_view description = "rectangular bar, height_m by width_m (seeds 000, 001)";
  double height_m = 0, width_m = 0;
  static Rectangular example() { return {0.012, 0.010}; }
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const { return height_m; }
  double base_width_m() const { return width_m; }
  double area_m2() const;
  FaceAngles face_angles() const;
  std::vector<ProfileDimension> dimensions() const;
};

}  // namespace liftopt::geometry
