#pragma once
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// Trapezoidal bar (seeds 001, 003): flat top of top_width_m, both faces leaning inward symmetrically.
struct Trapezoidal {
  static constexpr std::string_view name = "trapezoidal";
  static constexpr std::string_view description =
      "trapezoidal bar, height_m high on a base of width_m with a flat top of top_width_m (seeds 001, 003)";
  double height_m = 0, width_m = 0, top_width_m = 0;
  static Trapezoidal example() { return {0.012, 0.020, 0.008}; }
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const { return height_m; }
  double base_width_m() const { return width_m; }
  double area_m2() const;
  FaceAngles face_angles() const;
  std::vector<ProfileDimension> dimensions() const;
};

}  // namespace liftopt::geometry
