#pragma once
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// Ladder / stepped (Hi-Lo) bar (seeds 001, 004): step_count equal steps rising towards the leading (+u) face;
/// the leading face is the full height, the trailing side descends in steps.
struct Ladder {
  static constexpr std::string_view name = "ladder";
  static constexpr std::string_view description =
      "stepped (Hi-Lo) bar, step_count equal steps over width_m rising to height_m at the leading face "
      "(seeds 001, 004)";
  double height_m = 0, width_m = 0;
  int step_count = 2;
  static Ladder example() { return {0.012, 0.020, 3}; }
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const { return height_m; }
  double base_width_m() const { return width_m; }
  double area_m2() const;
  FaceAngles face_angles() const;
  std::vector<ProfileDimension> dimensions() const;
};

}  // namespace liftopt::geometry
